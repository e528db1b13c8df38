//! The impacts of a run: each passage of a wheel flat under its wheel, with the contact
//! force's peak and minimum and the time without contact around it (`summary.json`
//! `impacts`, the impact zoom figure).
//!
//! A flat meets the rail whenever its wheel's centre is at a strike point x_k = x_f + k 2πR
//! (`irregularity.flat.position_m` = x_f, where the flat's centre is at the bottom). Every
//! output sample of a flat wheel belongs to the impact of the nearest strike point, so the
//! impacts' windows tile the track: each is one wheel circumference long, centred on its
//! strike point, and the per-impact contact-loss times add up to the wheel's total.

use std::f64::consts::TAU;

use serde::Serialize;

use crate::irregularity::FlatKind;
use crate::scenario::Scenario;
use crate::vehicle::wheel_name;
use crate::SimError;

/// One passage of a flat (a `summary.json` `impacts` entry).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Impact {
    /// The wheel (1-based, as in `history.csv`).
    pub wheel: usize,
    /// Its name, e.g. "wheelset 1 right".
    pub wheel_name: String,
    /// Track x of the wheel centre where the flat's centre faces the rail (m).
    pub strike_x_m: f64,
    /// Largest contact force within the impact's window (N).
    pub peak_contact_force_n: f64,
    /// Wheel centre x at the peak (m).
    pub peak_x_m: f64,
    /// Smallest contact force within the window (N).
    pub min_contact_force_n: f64,
    /// Time without contact within the window (s), summed over the output samples.
    pub loss_of_contact_s: f64,
}

/// Collects the [`Impact`]s of a run from its output samples.
#[derive(Clone, Debug)]
pub struct ImpactTracker {
    /// x_f (m).
    position_m: f64,
    /// 2πR (m): the spacing of the strike points.
    circumference_m: f64,
    /// The wheels with the flat (0-based).
    wheels: Vec<usize>,
    /// Per tracked wheel, its current impact (index into `impacts`) and that impact's k.
    current: Vec<Option<(usize, i64)>>,
    /// The impacts so far, with the first and last wheel x sampled in each window.
    impacts: Vec<(Impact, f64, f64)>,
}

impl ImpactTracker {
    /// The tracker of `scenario` on a vehicle of `wheel_count` wheels: no wheels tracked
    /// without a flat.
    pub fn new(scenario: &Scenario, wheel_count: usize) -> Result<Self, SimError> {
        let flat = &scenario.irregularity.flat;
        let wheels = match flat.kind {
            FlatKind::None => Vec::new(),
            _ => flat
                .wheels
                .resolve(wheel_count, "irregularity.flat.wheels")?,
        };
        Ok(ImpactTracker {
            position_m: flat.position_m,
            circumference_m: TAU * scenario.irregularity.wheel_radius_m,
            current: vec![None; wheels.len()],
            wheels,
            impacts: Vec::new(),
        })
    }

    /// The wheels with the flat (0-based).
    pub fn wheels(&self) -> &[usize] {
        &self.wheels
    }

    /// Record one output sample: wheel centres `wheel_x` (m), contact forces `contact_n`
    /// (N), sample interval `dt` (s).
    pub fn sample(&mut self, wheel_x: &[f64], contact_n: &[f64], dt: f64) {
        for (slot, &w) in self.wheels.iter().enumerate() {
            let (x, f) = (wheel_x[w], contact_n[w]);
            let k = ((x - self.position_m) / self.circumference_m).round() as i64;
            let index = match self.current[slot] {
                Some((i, current_k)) if current_k == k => i,
                _ => {
                    self.impacts.push((
                        Impact {
                            wheel: w + 1,
                            wheel_name: wheel_name(w),
                            strike_x_m: self.position_m + k as f64 * self.circumference_m,
                            peak_contact_force_n: f64::NEG_INFINITY,
                            peak_x_m: x,
                            min_contact_force_n: f64::INFINITY,
                            loss_of_contact_s: 0.0,
                        },
                        x,
                        x,
                    ));
                    self.current[slot] = Some((self.impacts.len() - 1, k));
                    self.impacts.len() - 1
                }
            };
            let (impact, _, last_x) = &mut self.impacts[index];
            *last_x = x;
            if f > impact.peak_contact_force_n {
                impact.peak_contact_force_n = f;
                impact.peak_x_m = x;
            }
            impact.min_contact_force_n = impact.min_contact_force_n.min(f);
            if f <= 0.0 {
                impact.loss_of_contact_s += dt;
            }
        }
    }

    /// The impacts whose strike point the wheel passed during the run, by wheel, then in
    /// the order of the run (windows the run only touched, without reaching or leaving their
    /// strike point, are left out).
    pub fn impacts(&self) -> Vec<Impact> {
        let mut out: Vec<Impact> = self
            .impacts
            .iter()
            .filter(|(i, first, last)| *first <= i.strike_x_m && i.strike_x_m <= *last)
            .map(|(i, _, _)| i.clone())
            .collect();
        // Stable: one wheel's impacts stay in the order they happened.
        out.sort_by_key(|i| i.wheel);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irregularity::WheelSelection;

    fn scenario_with_flat(wheels: WheelSelection) -> Scenario {
        let mut s = Scenario::benchmark();
        s.irregularity.flat.kind = FlatKind::Rounded;
        s.irregularity.flat.position_m = 10.0;
        s.irregularity.flat.wheels = wheels;
        s
    }

    /// A synthetic force history: each strike of wheel 1 gives a 10 ms loss of contact then
    /// a peak; the tracker finds each strike, its peak and its loss time, and the windows
    /// tile the run (per-impact losses add up to the total).
    #[test]
    fn each_passage_is_one_impact_with_its_own_peak_and_loss() {
        let s = scenario_with_flat(WheelSelection::First);
        let mut t = ImpactTracker::new(&s, 2).unwrap();
        assert_eq!(t.wheels(), &[0]);
        let c = TAU * 0.5;
        let (v, dt) = (5.0, 1e-4);
        let (mut total_loss, mut steps) = (0.0, 0);
        let mut x = 7.5;
        while x < 10.0 + 2.0 * c + 1.0 {
            let d = (x - 10.0 + 0.5 * c).rem_euclid(c) - 0.5 * c; // distance to the nearest strike
            let k = ((x - 10.0) / c).round();
            let f = if (-0.05..0.0).contains(&d) {
                0.0
            } else {
                1e5 + (1.0e5 + 1e4 * k) * (-(d - 0.01).powi(2) / 1e-4).exp()
            };
            if f <= 0.0 {
                total_loss += dt;
            }
            t.sample(&[x, x], &[f, 1e5], dt);
            x += v * dt;
            steps += 1;
        }
        assert!(steps > 1000);
        let impacts = t.impacts();
        // Strikes at 10, 10 + c and 10 + 2c; the window of 10 - c was entered after its strike.
        assert_eq!(impacts.len(), 3, "{impacts:?}");
        for (k, i) in impacts.iter().enumerate() {
            assert_eq!(i.wheel, 1);
            assert_eq!(i.wheel_name, "wheelset 1 right");
            assert!((i.strike_x_m - (10.0 + k as f64 * c)).abs() < 1e-12);
            let expected = 2e5 + 1e4 * k as f64;
            assert!(
                (i.peak_contact_force_n - expected).abs() < 1e-3 * expected,
                "impact {k}: peak {} against {expected}",
                i.peak_contact_force_n
            );
            assert!((i.peak_x_m - (i.strike_x_m + 0.01)).abs() < 2.0 * v * dt);
            assert_eq!(i.min_contact_force_n, 0.0);
            // 0.05 m at 5 m/s is 10 ms, to one sample.
            assert!((i.loss_of_contact_s - 1e-2).abs() <= 1.01 * dt, "{i:?}");
        }
        let sum: f64 = impacts.iter().map(|i| i.loss_of_contact_s).sum();
        assert!(
            (sum - total_loss).abs() < 1e-12,
            "{sum} against {total_loss}"
        );
    }

    #[test]
    fn no_flat_means_no_impacts_and_every_wheel_can_be_tracked() {
        let mut s = Scenario::benchmark();
        s.irregularity.flat.kind = FlatKind::None;
        let mut t = ImpactTracker::new(&s, 2).unwrap();
        t.sample(&[16.25, 16.25], &[0.0, 0.0], 1e-4);
        assert!(t.impacts().is_empty());
        let s = scenario_with_flat(WheelSelection::All);
        assert_eq!(
            ImpactTracker::new(&s, 8).unwrap().wheels(),
            &[0, 1, 2, 3, 4, 5, 6, 7]
        );
    }
}
