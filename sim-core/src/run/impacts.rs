//! The impacts of a run: each passage of a wheel flat under its wheel, with the contact
//! force's peak and minimum and the time without contact around it (`summary.json`
//! `impacts`, the impact zoom figure).
//!
//! A flat meets the rail whenever its wheel's centre is at a strike point x_k = x_f + k 2πR
//! (`irregularity.flat.position_m` = x_f, where the flat's centre is at the bottom). Every
//! output sample of a flat wheel belongs to the impact of the nearest strike point, so the
//! impacts' windows tile the track: each is one wheel circumference long, centred on its
//! strike point, and the per-impact contact-loss times add up to the wheel's total.
//!
//! Each impact also carries the design quantities of [`crate::track::bending`] over its window: the
//! largest railpad force over every rail seat of the wheel's rail and its sleeper, the
//! largest ballast force under that sleeper, the extremes of the rail bending moment under the
//! wheel and of that sleeper's moments at the wheel's rail seat and at its centre (sagging
//! positive, so the max is the sagging peak and the min the hogging one). A sleeper's
//! quantities are sampled while it is one of the [`crate::track::bending::NEAR_SLEEPERS`] around
//! the wheel; one never sampled there (not expected: the peak railpad force is next to the wheel)
//! reports null.

use std::f64::consts::TAU;

use serde::Serialize;

use crate::run::scenario::Scenario;
use crate::run::Forces;
use crate::track::bending::NEAR_SLEEPERS;
use crate::vehicle::wheel_name;
use crate::SimError;
use tables::FlatKind;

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
    /// Largest railpad force within the window over every rail seat of the wheel's rail (N,
    /// compression +).
    pub peak_rail_seat_force_n: f64,
    /// The sleeper of that rail seat (1-based).
    pub peak_rail_seat_sleeper: usize,
    /// Largest ballast force under that sleeper within the window (N, compression +; the
    /// linear Winkler law's force, k_w ∫u + c_w ∫u̇).
    pub peak_ballast_force_n: f64,
    /// Largest rail bending moment at the wheel's contact point (N m, sagging +).
    pub max_rail_bending_moment_nm: f64,
    /// Smallest (most hogging) rail bending moment there (N m).
    pub min_rail_bending_moment_nm: f64,
    /// Largest bending moment of that sleeper at the wheel's rail seat (N m, sagging +).
    pub max_sleeper_seat_moment_nm: f64,
    /// Smallest (most hogging) one there (N m).
    pub min_sleeper_seat_moment_nm: f64,
    /// Largest bending moment of that sleeper at its centre (N m, sagging +).
    pub max_sleeper_centre_moment_nm: f64,
    /// Smallest (most hogging) one there (N m): the centre's design value.
    pub min_sleeper_centre_moment_nm: f64,
}

/// The wheels with the flat of `scenario` on a vehicle of `wheel_count` wheels (0-based; none
/// without a flat).
pub fn flat_wheels(scenario: &Scenario, wheel_count: usize) -> Result<Vec<usize>, SimError> {
    let flat = &scenario.irregularity.flat;
    match flat.kind {
        FlatKind::None => Ok(Vec::new()),
        _ => flat.wheels.resolve(wheel_count, "irregularity.flat.wheels"),
    }
}

/// One sleeper's extremes within an impact's window: ballast max, seat moment max and min,
/// centre moment max and min.
type SleeperExtremes = [f64; 5];

const NO_EXTREMES: SleeperExtremes = [
    f64::NEG_INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
];

/// An impact being collected: the impact, the first and last wheel x sampled in its window,
/// and its sleepers' extremes.
#[derive(Clone, Debug)]
struct OpenImpact {
    impact: Impact,
    first_x: f64,
    last_x: f64,
    sleepers: Vec<SleeperExtremes>,
}

impl OpenImpact {
    fn new(w: usize, strike_x_m: f64, x: f64, sleepers: usize) -> Self {
        OpenImpact {
            impact: Impact {
                wheel: w + 1,
                wheel_name: wheel_name(w),
                strike_x_m,
                peak_contact_force_n: f64::NEG_INFINITY,
                peak_x_m: x,
                min_contact_force_n: f64::INFINITY,
                loss_of_contact_s: 0.0,
                peak_rail_seat_force_n: f64::NEG_INFINITY,
                peak_rail_seat_sleeper: 0,
                peak_ballast_force_n: f64::NAN,
                max_rail_bending_moment_nm: f64::NEG_INFINITY,
                min_rail_bending_moment_nm: f64::INFINITY,
                max_sleeper_seat_moment_nm: f64::NAN,
                min_sleeper_seat_moment_nm: f64::NAN,
                max_sleeper_centre_moment_nm: f64::NAN,
                min_sleeper_centre_moment_nm: f64::NAN,
            },
            first_x: x,
            last_x: x,
            sleepers: vec![NO_EXTREMES; sleepers],
        }
    }

    /// The impact with its peak sleeper's extremes (NaN, i.e. null, if never sampled).
    fn finished(&self) -> Impact {
        let mut i = self.impact.clone();
        let e = i
            .peak_rail_seat_sleeper
            .checked_sub(1)
            .and_then(|s| self.sleepers.get(s))
            .filter(|e| e[0] > f64::NEG_INFINITY)
            .copied()
            .unwrap_or([f64::NAN; 5]);
        i.peak_ballast_force_n = e[0];
        i.max_sleeper_seat_moment_nm = e[1];
        i.min_sleeper_seat_moment_nm = e[2];
        i.max_sleeper_centre_moment_nm = e[3];
        i.min_sleeper_centre_moment_nm = e[4];
        i
    }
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
    /// The impacts so far.
    impacts: Vec<OpenImpact>,
    /// Sleepers on the track.
    sleepers: usize,
    /// Strike points before this are not impacts (`irregularity.flat.strikes_from_m`).
    strikes_from_m: f64,
}

impl ImpactTracker {
    /// The tracker of `scenario` on a vehicle of `wheel_count` wheels: no wheels tracked
    /// without a flat.
    pub fn new(scenario: &Scenario, wheel_count: usize) -> Result<Self, SimError> {
        let wheels = flat_wheels(scenario, wheel_count)?;
        Ok(ImpactTracker {
            sleepers: scenario.track.sleepers,
            position_m: scenario.irregularity.flat.position_m,
            strikes_from_m: scenario
                .irregularity
                .flat
                .strikes_from_m
                .unwrap_or(f64::NEG_INFINITY),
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

    /// Record one output sample: wheel centres `wheel_x` (m), the sample's forces (contact,
    /// railpad and, when sampled, the flat wheels' [`Forces::design`] in the order of
    /// [`Self::wheels`]), sample interval `dt` (s).
    pub fn sample(&mut self, wheel_x: &[f64], forces: &Forces, dt: f64) {
        for (slot, &w) in self.wheels.iter().enumerate() {
            let (x, f) = (wheel_x[w], forces.contact_n[w]);
            let k = ((x - self.position_m) / self.circumference_m).round() as i64;
            let index = match self.current[slot] {
                Some((i, current_k)) if current_k == k => i,
                _ => {
                    let strike = self.position_m + k as f64 * self.circumference_m;
                    self.impacts
                        .push(OpenImpact::new(w, strike, x, self.sleepers));
                    self.current[slot] = Some((self.impacts.len() - 1, k));
                    self.impacts.len() - 1
                }
            };
            let open = &mut self.impacts[index];
            open.last_x = x;
            let impact = &mut open.impact;
            if f > impact.peak_contact_force_n {
                impact.peak_contact_force_n = f;
                impact.peak_x_m = x;
            }
            impact.min_contact_force_n = impact.min_contact_force_n.min(f);
            if f <= 0.0 {
                impact.loss_of_contact_s += dt;
            }
            let Some(d) = forces.design.get(slot) else {
                continue;
            };
            let n_s = self.sleepers;
            let pads = &forces.railpad_n[d.rail * n_s..(d.rail + 1) * n_s];
            for (s, &p) in pads.iter().enumerate() {
                if p > impact.peak_rail_seat_force_n {
                    impact.peak_rail_seat_force_n = p;
                    impact.peak_rail_seat_sleeper = s + 1;
                }
            }
            impact.max_rail_bending_moment_nm =
                impact.max_rail_bending_moment_nm.max(d.rail_moment_nm);
            impact.min_rail_bending_moment_nm =
                impact.min_rail_bending_moment_nm.min(d.rail_moment_nm);
            for k in 0..NEAR_SLEEPERS {
                let v = &d.sleepers[k];
                let e = &mut open.sleepers[d.first_sleeper + k];
                let seat = v.seat_moment_nm[d.rail];
                e[0] = e[0].max(v.ballast_n);
                e[1] = e[1].max(seat);
                e[2] = e[2].min(seat);
                e[3] = e[3].max(v.centre_moment_nm);
                e[4] = e[4].min(v.centre_moment_nm);
            }
        }
    }

    /// The impacts whose strike point the wheel passed during the run, by wheel, then in
    /// the order of the run (windows the run only touched, without reaching or leaving their
    /// strike point, are left out, and so are strike points before
    /// `irregularity.flat.strikes_from_m`, where the wheel is round).
    pub fn impacts(&self) -> Vec<Impact> {
        let mut out: Vec<Impact> = self
            .impacts
            .iter()
            .filter(|o| o.first_x <= o.impact.strike_x_m && o.impact.strike_x_m <= o.last_x)
            .filter(|o| o.impact.strike_x_m >= self.strikes_from_m)
            .map(OpenImpact::finished)
            .collect();
        // Stable: one wheel's impacts stay in the order they happened.
        out.sort_by_key(|i| i.wheel);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::irregularity::WheelSelection;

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
            let forces = Forces {
                contact_n: vec![f, 1e5],
                ..Forces::default()
            };
            t.sample(&[x, x], &forces, dt);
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

    /// Strike points before `strikes_from_m`, where the wheel is round, are not impacts.
    #[test]
    fn strikes_before_strikes_from_m_are_not_impacts() {
        let mut s = scenario_with_flat(WheelSelection::First);
        let c = TAU * 0.5;
        s.irregularity.flat.strikes_from_m = Some(10.0 + 0.5 * c);
        let mut t = ImpactTracker::new(&s, 2).unwrap();
        let forces = Forces {
            contact_n: vec![1e5, 1e5],
            ..Forces::default()
        };
        let mut x = 9.0;
        while x < 10.0 + 2.0 * c + 0.5 {
            t.sample(&[x, x], &forces, 1e-4);
            x += 5e-4;
        }
        let strikes: Vec<f64> = t.impacts().iter().map(|i| i.strike_x_m).collect();
        assert_eq!(strikes, vec![10.0 + c, 10.0 + 2.0 * c]);
    }

    #[test]
    fn no_flat_means_no_impacts_and_every_wheel_can_be_tracked() {
        let mut s = Scenario::benchmark();
        s.irregularity.flat.kind = FlatKind::None;
        let mut t = ImpactTracker::new(&s, 2).unwrap();
        let forces = Forces {
            contact_n: vec![0.0, 0.0],
            ..Forces::default()
        };
        t.sample(&[16.25, 16.25], &forces, 1e-4);
        assert!(t.impacts().is_empty());
        let s = scenario_with_flat(WheelSelection::All);
        assert_eq!(
            ImpactTracker::new(&s, 8).unwrap().wheels(),
            &[0, 1, 2, 3, 4, 5, 6, 7]
        );
    }
}
