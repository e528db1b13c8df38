//! The classical fixed-step 4th-order Runge–Kutta method (Kutta 1901; Hairer–Nørsett–Wanner
//! I §II.1), stepping exactly onto the output grid.

use super::{
    first_non_finite, non_finite_start, Failure, IntegrationError, Method, Observer, OdeSystem,
    Outcome, Rk4Settings, Stats, TimeSpan,
};

/// Workspace of one RK4 integration.
pub(crate) struct Rk4Work {
    pub y: Vec<f64>,
    y_new: Vec<f64>,
    tmp: Vec<f64>,
    pub k: [Vec<f64>; 4],
}

impl Rk4Work {
    pub(crate) fn new(y0: &[f64]) -> Self {
        let n = y0.len();
        Rk4Work {
            y: y0.to_vec(),
            y_new: vec![0.0; n],
            tmp: vec![0.0; n],
            k: std::array::from_fn(|_| vec![0.0; n]),
        }
    }

    /// One step of size h from (t, y) into y_new; k[0] = f(t, y) must be set. 3 evaluations.
    pub(crate) fn step<S: OdeSystem + ?Sized>(&mut self, system: &mut S, t: f64, h: f64) {
        let Rk4Work { y, y_new, tmp, k } = self;
        let [k1, k2, k3, k4] = k;
        let n = y.len();
        let half = 0.5 * h;
        for ((o, yi), ki) in tmp.iter_mut().zip(&*y).zip(&*k1) {
            *o = yi + half * ki;
        }
        system.rhs(t + half, tmp, k2);
        for ((o, yi), ki) in tmp.iter_mut().zip(&*y).zip(&*k2) {
            *o = yi + half * ki;
        }
        system.rhs(t + half, tmp, k3);
        for ((o, yi), ki) in tmp.iter_mut().zip(&*y).zip(&*k3) {
            *o = yi + h * ki;
        }
        system.rhs(t + h, tmp, k4);
        let sixth = h / 6.0;
        let (y, y_new) = (&y[..n], &mut y_new[..n]);
        let (k1, k2, k3, k4) = (&k1[..n], &k2[..n], &k3[..n], &k4[..n]);
        for j in 0..n {
            y_new[j] = y[j] + sixth * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
        }
    }

    pub(crate) fn advance(&mut self) {
        std::mem::swap(&mut self.y, &mut self.y_new);
    }
}

/// The RK4 run loop: `m` equal steps per output interval, `m` the smallest whole number with
/// `interval / m ≤ step_s`; a last partial interval up to `t1` gets its own equal steps.
pub(crate) fn run<S, O>(
    system: &mut S,
    settings: &Rk4Settings,
    max_steps: u64,
    span: &TimeSpan,
    y0: &[f64],
    observer: &mut O,
) -> Result<Outcome, Box<IntegrationError>>
where
    S: OdeSystem + ?Sized,
    O: Observer<S> + ?Sized,
{
    let (t0, t1) = (span.t0, span.t1);
    let mut stats = Stats::default();
    let mut w = Rk4Work::new(y0);

    system.rhs(t0, &w.y, &mut w.k[0]);
    stats.rhs_evals += 1;
    if let Some(i) = first_non_finite(&w.k[0]) {
        return Err(Box::new(non_finite_start(
            system,
            i,
            Method::Rk4,
            t0,
            y0,
            stats,
        )));
    }
    stats.samples = 1;
    if observer.observe(system, t0, &w.y).is_break() {
        return Ok(Outcome {
            t: t0,
            y: w.y,
            stopped_early: true,
            stats,
        });
    }

    let steps_for = |len: f64| ((len / settings.step_s) - 1e-9).ceil().max(1.0) as u64;
    let n_samples = span.sample_count();
    let t_last_sample = span.sample_time(n_samples - 1);
    let mut have_k1 = true;
    // Segments: one per output interval, then the rest up to t1 (if any), not sampled.
    let n_segments = n_samples - 1 + u64::from(t1 - t_last_sample > 1e-9 * span.output_interval_s);
    for seg in 1..=n_segments {
        let sampled = seg < n_samples;
        let ta = span.sample_time(seg - 1);
        let tb = if sampled { span.sample_time(seg) } else { t1 };
        let m = steps_for(tb - ta);
        let h = (tb - ta) / m as f64;
        for j in 0..m {
            let t = ta + j as f64 * h;
            if stats.accepted_steps >= max_steps {
                return Err(Box::new(IntegrationError {
                    failure: Failure::TooManySteps {
                        max_steps,
                        step_s: h,
                    },
                    method: Method::Rk4,
                    t,
                    y: w.y,
                    stats,
                }));
            }
            if !have_k1 {
                system.rhs(t, &w.y, &mut w.k[0]);
                stats.rhs_evals += 1;
            }
            w.step(system, t, h);
            stats.rhs_evals += 3;
            if let Some(i) = first_non_finite(&w.y_new) {
                return Err(Box::new(IntegrationError {
                    failure: Failure::NonFiniteState {
                        component: i,
                        name: system.state_name(i),
                        step_s: h,
                    },
                    method: Method::Rk4,
                    t,
                    y: w.y,
                    stats,
                }));
            }
            stats.accept(h);
            w.advance();
            have_k1 = false;
        }
        if sampled {
            stats.samples += 1;
            if observer.observe(system, tb, &w.y).is_break() {
                return Ok(Outcome {
                    t: tb,
                    y: w.y,
                    stopped_early: true,
                    stats,
                });
            }
        }
    }

    Ok(Outcome {
        t: t1,
        y: w.y,
        stopped_early: false,
        stats,
    })
}
