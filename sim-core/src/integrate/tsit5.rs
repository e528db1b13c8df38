//! The adaptive Tsitouras 5(4) pair with FSAL, PI step control and dense output.
//!
//! Coefficients: Tsitouras (2011), Table 1 (the first column `a_i1 = c_i − Σ_{j>1} a_ij` is
//! computed so that every row sums to its node to the last bit); the continuous extension
//! `b_i(θ)` is the one given with the pair (as in the Julia OrdinaryDiffEq implementation).

use super::{
    first_non_finite, non_finite_start, Failure, IntegrationError, Method, Observer, OdeSystem,
    Outcome, Stats, StepLimits, TimeSpan, Tsit5Settings,
};

// Nodes.
pub(crate) const C2: f64 = 0.161;
pub(crate) const C3: f64 = 0.327;
pub(crate) const C4: f64 = 0.9;
pub(crate) const C5: f64 = 0.980_025_540_904_509_7;

// Stage coefficients a_ij (j ≥ 2); the first column follows from the row-sum condition.
pub(crate) const A32: f64 = 0.335_480_655_492_357;
pub(crate) const A42: f64 = -6.359_448_489_975_075;
pub(crate) const A43: f64 = 4.362_295_432_869_581_5;
pub(crate) const A52: f64 = -11.748_883_564_062_828;
pub(crate) const A53: f64 = 7.495_539_342_889_836_5;
pub(crate) const A54: f64 = -0.092_495_066_361_755_25;
pub(crate) const A62: f64 = -12.920_969_317_847_11;
pub(crate) const A63: f64 = 8.159_367_898_576_159;
pub(crate) const A64: f64 = -0.071_584_973_281_401;
pub(crate) const A65: f64 = -0.028_269_050_394_068_383;
pub(crate) const A21: f64 = C2;
pub(crate) const A31: f64 = C3 - A32;
pub(crate) const A41: f64 = C4 - A42 - A43;
pub(crate) const A51: f64 = C5 - A52 - A53 - A54;
pub(crate) const A61: f64 = 1.0 - A62 - A63 - A64 - A65;

// 5th-order weights (also the last stage row: FSAL).
pub(crate) const B2: f64 = 0.01;
pub(crate) const B3: f64 = 0.479_889_650_414_499_6;
pub(crate) const B4: f64 = 1.379_008_574_103_742;
pub(crate) const B5: f64 = -3.290_069_515_436_081;
pub(crate) const B6: f64 = 2.324_710_524_099_774;
pub(crate) const B1: f64 = 1.0 - B2 - B3 - B4 - B5 - B6;

// Error weights b_i − b̂_i.
pub(crate) const E1: f64 = -0.001_780_011_052_225_777;
pub(crate) const E2: f64 = -0.000_816_434_459_656_746_9;
pub(crate) const E3: f64 = 0.007_880_878_010_261_995;
pub(crate) const E4: f64 = -0.144_711_007_173_262_9;
pub(crate) const E5: f64 = 0.582_357_165_452_555_2;
pub(crate) const E6: f64 = -0.458_082_105_929_186_97;
pub(crate) const E7: f64 = 1.0 / 66.0;

/// Dense-output weights b_i(θ) = Σ_{p=1..4} R[i][p−1] θ^p.
pub(crate) const R: [[f64; 4]; 7] = [
    [
        1.0,
        -2.763_706_197_274_826,
        2.913_255_461_821_912_6,
        -1.053_088_497_729_021_6,
    ],
    [0.0, 0.131_7, -0.223_4, 0.101_7],
    [
        0.0,
        3.930_296_236_894_751_6,
        -5.941_033_872_131_505,
        2.490_627_285_651_253,
    ],
    [
        0.0,
        -12.411_077_166_933_676,
        30.338_188_630_282_32,
        -16.548_102_889_244_902,
    ],
    [
        0.0,
        37.509_313_416_511_04,
        -88.178_904_894_766_4,
        47.379_521_962_819_28,
    ],
    [
        0.0,
        -27.896_526_289_197_286,
        65.091_894_674_793_66,
        -34.870_657_861_496_61,
    ],
    [0.0, 1.5, -4.0, 2.5],
];

/// The dense-output weights at θ ∈ [0, 1].
pub(crate) fn dense_weights(theta: f64) -> [f64; 7] {
    let mut w = [0.0; 7];
    for (wi, r) in w.iter_mut().zip(R.iter()) {
        *wi = theta * (r[0] + theta * (r[1] + theta * (r[2] + theta * r[3])));
    }
    w
}

// PI controller of DOPRI5 (Hairer–Nørsett–Wanner I §II.4, "stabilized step size control"
// with β = 0.04): h_new = h · 0.9 · err^(−0.17) · err_prev^(0.04). On the benchmark it takes
// ~18 % fewer evaluations at the same accuracy than the exponents 0.7/5, 0.4/5, which hold the
// error at ~0.17 of the tolerance in steady state (0.9^(1/0.06)); here it is 0.9^(1/0.13) ≈ 0.45.
const SAFETY: f64 = 0.9;
const BETA1: f64 = 0.17;
const BETA2: f64 = 0.04;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// Shrink factor after a non-finite error estimate.
const FAC_NON_FINITE: f64 = 0.25;

/// `out = y + h Σ a_m k_m` over the given stages ([`crate::numeric::kernels::lincomb`]: AVX2 + FMA
/// where the CPU has them).
#[inline(always)]
fn combine<const S: usize>(out: &mut [f64], y: &[f64], h: f64, a: [f64; S], k: [&[f64]; S]) {
    crate::numeric::kernels::lincomb(out, Some(y), h, a, k);
}

/// Workspace of one Tsit5 integration: the state, the stages and the scratch vectors.
pub(crate) struct Tsit5Work {
    /// State at the start of the step.
    pub y: Vec<f64>,
    /// State at the end of the step (5th order).
    pub y_new: Vec<f64>,
    tmp: Vec<f64>,
    /// Stage derivatives; k[0] = f(t, y) (FSAL), k[6] = f(t + h, y_new).
    pub k: [Vec<f64>; 7],
    atol: Vec<f64>,
    /// The model's regime at (t, y), see [`OdeSystem::regime`].
    pub regime: u64,
}

/// The result of one attempted step.
pub(crate) struct Attempt {
    /// Weighted RMS norm of the error estimate (NaN if non-finite).
    pub err: f64,
    /// Whether a stage saw a regime other than the one at the start of the step.
    pub switched: bool,
    /// The regime at the end of the step.
    pub r_end: u64,
}

impl Tsit5Work {
    pub(crate) fn new<S: OdeSystem + ?Sized>(system: &S, y0: &[f64], atol: f64) -> Self {
        let n = y0.len();
        let mut w = vec![1.0; n];
        system.atol_weights(&mut w);
        Tsit5Work {
            y: y0.to_vec(),
            y_new: vec![0.0; n],
            tmp: vec![0.0; n],
            k: std::array::from_fn(|_| vec![0.0; n]),
            atol: w.into_iter().map(|wi| atol * wi).collect(),
            regime: 0,
        }
    }

    /// One attempted step of size h from (t, y) with k[0] = f(t, y) already set: fills y_new
    /// and k[1..7] and returns the weighted RMS norm of the error estimate and the regimes the
    /// stages saw (6 evaluations).
    pub(crate) fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        system: &mut S,
        t: f64,
        h: f64,
        rtol: f64,
    ) -> Attempt {
        let Tsit5Work {
            y,
            y_new,
            tmp,
            k,
            atol,
            regime,
        } = self;
        let [k1, k2, k3, k4, k5, k6, k7] = k;
        let r0 = *regime;
        let mut switched = false;
        combine(tmp, y, h, [A21], [&k1[..]]);
        system.rhs(t + C2 * h, tmp, k2);
        switched |= system.regime() != r0;
        combine(tmp, y, h, [A31, A32], [&k1[..], &k2[..]]);
        system.rhs(t + C3 * h, tmp, k3);
        switched |= system.regime() != r0;
        combine(tmp, y, h, [A41, A42, A43], [&k1[..], &k2[..], &k3[..]]);
        system.rhs(t + C4 * h, tmp, k4);
        switched |= system.regime() != r0;
        combine(
            tmp,
            y,
            h,
            [A51, A52, A53, A54],
            [&k1[..], &k2[..], &k3[..], &k4[..]],
        );
        system.rhs(t + C5 * h, tmp, k5);
        switched |= system.regime() != r0;
        combine(
            tmp,
            y,
            h,
            [A61, A62, A63, A64, A65],
            [&k1[..], &k2[..], &k3[..], &k4[..], &k5[..]],
        );
        system.rhs(t + h, tmp, k6);
        switched |= system.regime() != r0;
        combine(
            y_new,
            y,
            h,
            [B1, B2, B3, B4, B5, B6],
            [&k1[..], &k2[..], &k3[..], &k4[..], &k5[..], &k6[..]],
        );
        system.rhs(t + h, y_new, k7);
        let r_end = system.regime();
        switched |= r_end != r0;

        // Weighted RMS norm of e = h Σ E_i k_i.
        let n = y.len();
        let ks = [
            &k1[..],
            &k2[..],
            &k3[..],
            &k4[..],
            &k5[..],
            &k6[..],
            &k7[..],
        ];
        let weights = [E1, E2, E3, E4, E5, E6, E7];
        let sum = crate::numeric::kernels::error_sum(h, weights, ks, y, y_new, atol, rtol);
        Attempt {
            err: (sum / n.max(1) as f64).sqrt(),
            switched,
            r_end,
        }
    }

    /// The dense-output state at t + θh of the last attempted step, into `out`.
    pub(crate) fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]) {
        let w = dense_weights(theta);
        let [k1, k2, k3, k4, k5, k6, k7] = &self.k;
        combine(
            out,
            &self.y,
            h,
            w,
            [k1, k2, k3, k4, k5, k6, k7].map(|v| v.as_slice()),
        );
    }

    /// Makes the end of the last attempted step the new start (FSAL: k[0] ← k[6]).
    pub(crate) fn advance(&mut self, r_end: u64) {
        self.regime = r_end;
        std::mem::swap(&mut self.y, &mut self.y_new);
        let (first, rest) = self.k.split_at_mut(6);
        std::mem::swap(&mut first[0], &mut rest[0]);
    }

    /// Weighted RMS norm of v with the scale of state `y`.
    fn norm(&self, v: &[f64], rtol: f64) -> f64 {
        let n = v.len();
        let s: f64 = v
            .iter()
            .zip(&self.y)
            .zip(&self.atol)
            .map(|((vi, yi), ai)| {
                let r = vi / (ai + rtol * yi.abs());
                r * r
            })
            .sum();
        (s / n.max(1) as f64).sqrt()
    }

    /// Starting step, Hairer–Wanner I §II.4 (one extra evaluation), bounded by `h_max`.
    fn initial_step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &mut S,
        t0: f64,
        h_max: f64,
        rtol: f64,
    ) -> f64 {
        let d0 = self.norm(&self.y, rtol);
        let d1 = self.norm(&self.k[0], rtol);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        }
        .min(h_max);
        for ((t, y), f) in self.tmp.iter_mut().zip(&self.y).zip(&self.k[0]) {
            *t = y + h0 * f;
        }
        system.rhs(t0 + h0, &self.tmp, &mut self.y_new);
        for (d, f0) in self.y_new.iter_mut().zip(&self.k[0]) {
            *d -= f0;
        }
        let d2 = self.norm(&self.y_new, rtol) / h0;
        let h1 = if !d2.is_finite() {
            h0 * 1e-2
        } else if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(0.2)
        };
        (100.0 * h0).min(h1).min(h_max)
    }
}

/// The Tsit5 run loop.
pub(crate) fn run<S, O>(
    system: &mut S,
    settings: &Tsit5Settings,
    limits: StepLimits,
    span: &TimeSpan,
    y0: &[f64],
    observer: &mut O,
) -> Result<Outcome, Box<IntegrationError>>
where
    S: OdeSystem + ?Sized,
    O: Observer<S> + ?Sized,
{
    let rtol = settings.rtol;
    let (t0, t1) = (span.t0, span.t1);
    let mut stats = Stats::default();
    let mut w = Tsit5Work::new(system, y0, settings.atol);
    let fail = |failure, t: f64, y: &[f64], stats: Stats| IntegrationError {
        failure,
        method: Method::Tsit5,
        t,
        y: y.to_vec(),
        stats,
    };

    system.rhs(t0, &w.y, &mut w.k[0]);
    stats.rhs_evals += 1;
    w.regime = system.regime();
    if let Some(i) = first_non_finite(&w.k[0]) {
        return Err(Box::new(non_finite_start(
            system,
            i,
            Method::Tsit5,
            t0,
            y0,
            stats,
        )));
    }

    // Output sample 0 is the initial state.
    let n_samples = span.sample_count();
    stats.samples = 1;
    if observer.observe(system, t0, &w.y).is_break() {
        return Ok(Outcome {
            t: t0,
            y: w.y,
            stopped_early: true,
            stats,
        });
    }
    let mut next_sample = 1u64;

    let h_max = settings.max_step_s.min(t1 - t0);
    let mut h = if limits.initial_step_s > 0.0 {
        limits.initial_step_s.min(h_max)
    } else {
        stats.rhs_evals += 1;
        w.initial_step(system, t0, h_max, rtol)
    };
    let mut t = t0;
    let mut err_prev = 1e-4_f64;
    let mut rejected_last = false;
    let mut non_finite_last = false;
    let mut out = vec![0.0; y0.len()];
    let switch_step = if limits.switch_step_s > 0.0 {
        limits.switch_step_s
    } else {
        f64::INFINITY
    };

    while t < t1 {
        // The step: bounded above, stretched or cut to land on t1 exactly.
        h = h.min(settings.max_step_s);
        let last = t + 1.01 * h >= t1;
        if last {
            h = t1 - t;
        }
        let h_floor = limits.min_step_s.max(8.0 * f64::EPSILON * t.abs());
        if h < h_floor && !last {
            let failure = if non_finite_last {
                Failure::NonFiniteRhs { step_s: h }
            } else {
                Failure::StepTooSmall {
                    step_s: h,
                    min_step_s: h_floor,
                }
            };
            return Err(Box::new(fail(failure, t, &w.y, stats)));
        }
        if stats.accepted_steps + stats.rejected_steps >= limits.max_steps {
            return Err(Box::new(fail(
                Failure::TooManySteps {
                    max_steps: limits.max_steps,
                    step_s: h,
                },
                t,
                &w.y,
                stats,
            )));
        }

        let Attempt {
            mut err,
            switched,
            r_end,
        } = w.attempt(system, t, h, rtol);
        stats.rhs_evals += 6;
        if err <= 1.0 && first_non_finite(&w.y_new).is_some() {
            err = f64::NAN;
        }
        if switched && h > switch_step {
            // A law changed branch inside the step: halve until the step is short enough.
            stats.rejected_steps += 1;
            h = (0.5 * h).max(switch_step);
            rejected_last = true;
            non_finite_last = false;
            continue;
        }

        if err <= 1.0 {
            // Accepted. Samples inside (t, t + h] from the dense output.
            let t_new = if last { t1 } else { t + h };
            while next_sample < n_samples {
                let ts = span.sample_time(next_sample);
                if ts > t_new {
                    break;
                }
                let y_s: &[f64] = if ts == t_new {
                    &w.y_new
                } else {
                    w.interpolate((ts - t) / h, h, &mut out);
                    &out
                };
                stats.samples += 1;
                next_sample += 1;
                if observer.observe(system, ts, y_s).is_break() {
                    stats.accept(h);
                    return Ok(Outcome {
                        t: ts,
                        y: y_s.to_vec(),
                        stopped_early: true,
                        stats,
                    });
                }
            }
            stats.accept(h);
            if switched {
                stats.regime_changes += 1;
            }
            w.advance(r_end);
            t = t_new;

            let mut fac = SAFETY * err.max(1e-10).powf(-BETA1) * err_prev.powf(BETA2);
            fac = fac.clamp(FAC_MIN, FAC_MAX);
            if rejected_last {
                fac = fac.min(1.0);
            }
            err_prev = err.max(1e-4);
            h *= fac;
            rejected_last = false;
            non_finite_last = false;
        } else {
            stats.rejected_steps += 1;
            let fac = if err.is_finite() {
                non_finite_last = false;
                (SAFETY * err.powf(-0.2)).max(FAC_MIN)
            } else {
                non_finite_last = true;
                FAC_NON_FINITE
            };
            h *= fac;
            rejected_last = true;
        }
    }

    Ok(Outcome {
        t,
        y: w.y,
        stopped_early: false,
        stats,
    })
}
