//! The track layout and its settings: rails, sleepers, railpads and ballast (section 2.1 of the
//! paper, Table 1).
//!
//! The sleepers s = 1..N_s sit at x = b_s = overhang + (s − 1) D_s along the rail, and the rail
//! is L_r = (N_s − 1) D_s + 2 overhang long. The rails are at y = ∓ `rail_seat_m` (rail 1, the
//! right rail, at y < 0; y points to the left of the direction of travel), which is also where
//! the railpads sit on the sleepers (y = ±d_r from the sleeper's centre) and where the wheels
//! touch the rails. Defaults: the paper's benchmark, 51 sleepers at 0.65 m, no overhang (the
//! first and last sleepers at the rail ends, L_r = 32.5 m), rail seats at ±0.75 m.

use serde::{Deserialize, Serialize};

use crate::ballast::BallastSettings;
use crate::beam::BeamSection;
use crate::railpad::RailpadSettings;
use crate::sleeper_modes::SleeperModes;
use crate::SimError;

/// Track settings (scenario table `[track]`, with `[track.rail]`, `[track.sleeper]`,
/// `[track.railpad]` and `[track.ballast]`). Every field has a documented default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackSettings {
    /// Number of sleepers N_s [default: 51].
    pub sleepers: usize,
    /// Sleeper spacing D_s (m) [default: 0.65].
    pub sleeper_spacing_m: f64,
    /// Rail beyond the first and the last sleeper (m) [default: 0].
    pub overhang_m: f64,
    /// Distance d_r of each rail (and rail seat) from the track centre line (m) [default: 0.75].
    pub rail_seat_m: f64,
    /// Rail section and material [default: Table 1].
    pub rail: BeamSection,
    /// Elastic rail modes N_mr per rail, besides the two rigid-body modes [default: 90].
    pub rail_modes: usize,
    /// Add the static flexibility of the rail modes left out at each contact point, in series
    /// with the contact spring ([`crate::residual_flexibility`]) [default: true; false gives
    /// the paper's plain modal rail, which is a few per cent too stiff under a wheel].
    pub rail_static_correction: bool,
    /// Modal damping ratio ζ of every rail mode [default: 0: Table 1 gives none; the pads and
    /// the ballast dissipate].
    pub rail_damping_ratio: f64,
    /// Sleeper section and material [default: Table 1].
    pub sleeper: BeamSection,
    /// Sleeper length L_s (m) [default: 2.36].
    pub sleeper_length_m: f64,
    /// Elastic sleeper modes N_ms per sleeper, besides the two rigid-body modes [default: 5,
    /// up to about 2.3 kHz; see [`crate::sleeper_modes`]].
    pub sleeper_modes: usize,
    /// Railpads [default: linear, Table 1].
    pub railpad: RailpadSettings,
    /// Ballast [default: linear Winkler, Table 1].
    pub ballast: BallastSettings,
}

impl Default for TrackSettings {
    fn default() -> Self {
        TrackSettings {
            sleepers: 51,
            sleeper_spacing_m: 0.65,
            overhang_m: 0.0,
            rail_seat_m: 0.75,
            rail: BeamSection::paper_rail(),
            rail_modes: crate::rail_modes::DEFAULT_RAIL_ELASTIC_MODES,
            rail_static_correction: true,
            rail_damping_ratio: 0.0,
            sleeper: BeamSection::paper_sleeper(),
            sleeper_length_m: 2.36,
            sleeper_modes: crate::sleeper_modes::DEFAULT_SLEEPER_ELASTIC_MODES,
            railpad: RailpadSettings::default(),
            ballast: BallastSettings::default(),
        }
    }
}

impl TrackSettings {
    /// Rail length L_r = (N_s − 1) D_s + 2 overhang (m).
    pub fn rail_length_m(&self) -> f64 {
        (self.sleepers as f64 - 1.0) * self.sleeper_spacing_m + 2.0 * self.overhang_m
    }

    /// Position b_s of sleeper `s` (0-based) along the rail (m).
    pub fn sleeper_x_m(&self, s: usize) -> f64 {
        self.overhang_m + s as f64 * self.sleeper_spacing_m
    }

    /// Positions b_s of every sleeper (the rail seats' x) (m).
    pub fn sleeper_positions_m(&self) -> Vec<f64> {
        (0..self.sleepers).map(|s| self.sleeper_x_m(s)).collect()
    }

    /// The sleeper modes of these settings: free-free Euler beams on the ballast's Winkler
    /// foundation with `sleeper_modes` elastic modes ([`SleeperModes::new`]).
    pub fn sleeper_mode_set(&self) -> Result<SleeperModes, SimError> {
        SleeperModes::new(
            &self.sleeper,
            self.sleeper_length_m,
            self.ballast.stiffness_n_per_m2,
            self.ballast.damping_n_s_per_m2,
            self.sleeper_modes,
        )
    }

    /// Lateral position y of rail `r` (0 = right, 1 = left) (m).
    pub fn rail_y_m(&self, r: usize) -> f64 {
        if r == 0 {
            -self.rail_seat_m
        } else {
            self.rail_seat_m
        }
    }

    /// Check every field before any work; messages name the key and the allowed range.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(2..=2000).contains(&self.sleepers) {
            return Err(SimError::invalid(
                "track.sleepers",
                format!("{}; allowed 2 to 2000", self.sleepers),
            ));
        }
        let d = self.sleeper_spacing_m;
        if !(d > 0.05 && d < 5.0) {
            return Err(SimError::invalid(
                "track.sleeper_spacing_m",
                format!("{d}; allowed 0.05 to 5 m (Table 1: 0.65)"),
            ));
        }
        let o = self.overhang_m;
        if !(0.0..=100.0).contains(&o) {
            return Err(SimError::invalid(
                "track.overhang_m",
                format!("{o}; allowed 0 to 100 m"),
            ));
        }
        self.rail.validate("track.rail")?;
        self.sleeper.validate("track.sleeper")?;
        let l = self.sleeper_length_m;
        if !(l > 0.0 && l < 10.0) {
            return Err(SimError::invalid(
                "track.sleeper_length_m",
                format!("{l}; allowed 0 to 10 m (Table 1: 2.36)"),
            ));
        }
        let a = self.rail_seat_m;
        if !(a > 0.0 && a < 0.5 * l) {
            return Err(SimError::invalid(
                "track.rail_seat_m",
                format!(
                    "{a}; the rail seats must lie on the sleeper: 0 < d_r < sleeper_length_m/2 = {}",
                    0.5 * l
                ),
            ));
        }
        if !(1..=400).contains(&self.rail_modes) {
            return Err(SimError::invalid(
                "track.rail_modes (--rail-modes)",
                format!("{}; allowed 1 to 400", self.rail_modes),
            ));
        }
        if self.sleeper_modes > 40 {
            return Err(SimError::invalid(
                "track.sleeper_modes (--sleeper-modes)",
                format!("{}; allowed 0 to 40", self.sleeper_modes),
            ));
        }
        let z = self.rail_damping_ratio;
        if !(0.0..1.0).contains(&z) {
            return Err(SimError::invalid(
                "track.rail_damping_ratio",
                format!("{z}; allowed 0 <= zeta < 1"),
            ));
        }
        self.railpad.validate()?;
        self.ballast.validate()?;
        self.ballast.validate_sleepers(self.sleepers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_papers_32_5_m_track() {
        let t = TrackSettings::default();
        t.validate().unwrap();
        assert!((t.rail_length_m() - 32.5).abs() < 1e-12);
        assert_eq!(t.sleeper_x_m(0), 0.0);
        assert!((t.sleeper_x_m(50) - 32.5).abs() < 1e-12);
        assert_eq!(t.rail_y_m(0), -0.75);
    }

    #[test]
    fn rail_seats_off_the_sleeper_are_refused_with_the_range() {
        let t = TrackSettings {
            rail_seat_m: 1.3,
            ..TrackSettings::default()
        };
        let e = t.validate().unwrap_err().to_string();
        assert!(e.contains("track.rail_seat_m") && e.contains("1.18"), "{e}");
    }
}
