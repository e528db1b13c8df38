//! The track: its layout and settings (this module), and its components in the modules below
//! (section 2.1 of the paper, Table 1).
//!
//! - [`beam`]: beam cross-sections and materials (Table 1);
//! - [`rail_modes`]: the rail's modes, an analytic free-free Timoshenko beam;
//! - [`sleeper_modes`]: the sleepers' modes, an analytic free-free Euler beam on a Winkler
//!   foundation;
//! - [`linear`]: the linear track in modal coordinates (rails, sleepers, pad coupling), shared
//!   by the time-domain model, its energy audit and the receptance;
//! - [`mode_table`]: mode shapes tabulated for evaluation at moving points;
//! - [`railpad`]: railpad force laws, eq. (10);
//! - [`ballast`]: linear Winkler, tension-less, voided sleepers;
//! - [`symmetry`]: the track's lateral and longitudinal mirror symmetries, and the rail seats
//!   split by the latter;
//! - [`bending`]: design quantities from the modes: rail and sleeper bending moments, ballast
//!   force.
//!
//! A new track component (a pad or ballast law, a new kind of support) goes in its own module
//! here, with its settings in [`TrackSettings`]; its modal coupling goes in
//! [`linear::LinearTrack`] (which the modal model, its energy audit and the receptance all
//! read), and the FE reference ([`crate::fe`]) discretises it on its own. New modes of a beam go in
//! [`rail_modes`] or [`sleeper_modes`] and reach the model through [`mode_table`].
//!
//! # Layout
//! The sleepers s = 1..N_s sit at x = b_s = overhang + (s − 1) D_s along the rail, and the rail
//! is L_r = (N_s − 1) D_s + 2 overhang long. The rails are at y = ∓ `rail_seat_m` (rail 1, the
//! right rail, at y < 0; y points to the left of the direction of travel), which is also where
//! the railpads sit on the sleepers (y = ±d_r from the sleeper's centre) and where the wheels
//! touch the rails. Defaults: the paper's benchmark, 51 sleepers at 0.65 m, no overhang (the
//! first and last sleepers at the rail ends, L_r = 32.5 m), rail seats at ±0.75 m.

pub mod ballast;
pub mod beam;
pub mod bending;
pub mod linear;
pub mod mode_table;
pub mod rail_modes;
pub mod railpad;
pub mod sleeper_modes;
pub mod symmetry;

use serde::{Deserialize, Serialize};

use crate::track::ballast::BallastSettings;
use crate::track::beam::BeamSection;
use crate::track::rail_modes::{elastic_modes_below, RailModes, MAX_ELASTIC_MODES};
use crate::track::railpad::RailpadSettings;
use crate::track::sleeper_modes::SleeperModes;
use crate::SimError;

/// Default `track.bandwidth_hz` (Hz): the rail and sleeper modes kept by `"auto"`. The
/// convergence study of impact peaks (`docs/validation-tests.md`, "Rail modes from a bandwidth";
/// `scripts/mode_convergence.py`) puts every peak within 1 % of the converged value from here on.
pub const DEFAULT_BANDWIDTH_HZ: f64 = 6000.0;

/// Most elastic rail modes per rail a scenario may ask for (explicitly or through the
/// bandwidth).
pub const MAX_RAIL_MODES: usize = 2000;

/// Most elastic sleeper modes `"auto"` keeps: the Euler sleeper's 12th mode is near 12 kHz,
/// where its wavelength is comparable with the sleeper's depth and the model has no meaning.
pub const MAX_AUTO_SLEEPER_MODES: usize = 12;

/// A mode count: `"auto"` (from `track.bandwidth_hz`) or a number (TOML: `"auto"` or an
/// integer).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ModeCount {
    /// Every mode up to the bandwidth.
    #[default]
    Auto,
    /// This many elastic modes.
    Count(usize),
}

impl From<usize> for ModeCount {
    fn from(n: usize) -> Self {
        ModeCount::Count(n)
    }
}

impl std::fmt::Display for ModeCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModeCount::Auto => f.write_str("auto"),
            ModeCount::Count(n) => write!(f, "{n}"),
        }
    }
}

impl std::str::FromStr for ModeCount {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim().eq_ignore_ascii_case("auto") {
            return Ok(ModeCount::Auto);
        }
        s.trim()
            .parse::<usize>()
            .map(ModeCount::Count)
            .map_err(|_| format!("{s:?}: expected \"auto\" or a whole number of modes"))
    }
}

impl Serialize for ModeCount {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            ModeCount::Auto => s.serialize_str("auto"),
            ModeCount::Count(n) => s.serialize_u64(*n as u64),
        }
    }
}

impl<'de> Deserialize<'de> for ModeCount {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = ModeCount;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"auto\" or a whole number of modes")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<ModeCount, E> {
                Ok(ModeCount::Count(v as usize))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<ModeCount, E> {
                usize::try_from(v)
                    .map(ModeCount::Count)
                    .map_err(|_| E::custom(format!("{v}: a mode count cannot be negative")))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ModeCount, E> {
                v.parse().map_err(E::custom)
            }
        }
        d.deserialize_any(Visitor)
    }
}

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
    /// Elastic rail modes N_mr per rail, besides the two rigid-body modes [default: `"auto"`:
    /// every mode up to `bandwidth_hz`; an explicit number is accepted].
    pub rail_modes: ModeCount,
    /// Bandwidth (Hz) the `"auto"` mode counts keep: every rail and sleeper mode with natural
    /// frequency up to it [default: [`DEFAULT_BANDWIDTH_HZ`], from the convergence study of
    /// impact peaks in `docs/validation-tests.md`, "Rail modes from a bandwidth"].
    pub bandwidth_hz: f64,
    /// Add the static flexibility of the rail modes left out at each contact point, in series
    /// with the contact spring ([`crate::model::residual_flexibility`]) [default: true; false gives
    /// the paper's plain modal rail, which is a few per cent too stiff under a wheel].
    pub rail_static_correction: bool,
    /// Modal damping ratio ζ of every rail mode [default: 0: Table 1 gives none; the pads and
    /// the ballast dissipate].
    pub rail_damping_ratio: f64,
    /// Sleeper section and material [default: Table 1].
    pub sleeper: BeamSection,
    /// Sleeper length L_s (m) [default: 2.36].
    pub sleeper_length_m: f64,
    /// Elastic sleeper modes N_ms per sleeper, besides the two rigid-body modes [default:
    /// `"auto"`: every mode up to `bandwidth_hz`, at most [`MAX_AUTO_SLEEPER_MODES`]; see
    /// [`crate::track::sleeper_modes`]].
    pub sleeper_modes: ModeCount,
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
            rail_modes: ModeCount::Auto,
            bandwidth_hz: DEFAULT_BANDWIDTH_HZ,
            rail_static_correction: true,
            rail_damping_ratio: 0.0,
            sleeper: BeamSection::paper_sleeper(),
            sleeper_length_m: 2.36,
            sleeper_modes: ModeCount::Auto,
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
    /// foundation with [`Self::sleeper_mode_count`] elastic modes ([`SleeperModes::new`]).
    pub fn sleeper_mode_set(&self) -> Result<SleeperModes, SimError> {
        self.sleeper_modes_with(self.sleeper_mode_count()?)
    }

    fn sleeper_modes_with(&self, elastic_modes: usize) -> Result<SleeperModes, SimError> {
        SleeperModes::new(
            &self.sleeper,
            self.sleeper_length_m,
            self.ballast.stiffness_n_per_m2,
            self.ballast.damping_n_s_per_m2,
            elastic_modes,
        )
    }

    /// The elastic rail modes per rail these settings ask for: the explicit count, or for
    /// `"auto"` the number of modes of the free-free rail of length L_r with natural frequency
    /// up to `bandwidth_hz` (at least 1).
    pub fn rail_mode_count(&self) -> Result<usize, SimError> {
        match self.rail_modes {
            ModeCount::Count(n) => Ok(n),
            ModeCount::Auto => {
                let omega_max = 2.0 * std::f64::consts::PI * self.bandwidth_hz;
                let below = elastic_modes_below(&self.rail, self.rail_length_m(), omega_max)?;
                if below > MAX_RAIL_MODES.min(MAX_ELASTIC_MODES) {
                    return Err(SimError::invalid(
                        "track.bandwidth_hz (--bandwidth-hz)",
                        format!(
                            "{} Hz needs more than {MAX_RAIL_MODES} rail modes on this {:.1} m \
                             rail; lower it, shorten the track or give track.rail_modes",
                            self.bandwidth_hz,
                            self.rail_length_m()
                        ),
                    ));
                }
                Ok(below.max(1))
            }
        }
    }

    /// The track's layout and supports in words, for captions: `"51 sleepers at 0.65 m,
    /// 32.50 m of rail; railpads 150 MN/m, 50 kN s/m; ballast 67.8 MN/m^2"`.
    pub fn describe_layout(&self) -> String {
        format!(
            "{} sleepers at {} m, {:.2} m of rail; {}",
            self.sleepers,
            self.sleeper_spacing_m,
            self.rail_length_m(),
            self.describe_supports()
        )
    }

    /// The railpads and the ballast in words: `"railpads 150 MN/m, 50 kN s/m; ballast 67.8
    /// MN/m^2"`.
    pub fn describe_supports(&self) -> String {
        // Three decimals at most: 150e6 * 1e-6 is not exactly 150.
        let r = |v: f64| (v * 1e3).round() / 1e3;
        format!(
            "railpads {} MN/m, {} kN s/m; ballast {} MN/m^2",
            r(self.railpad.stiffness_n_per_m * 1e-6),
            r(self.railpad.damping_n_s_per_m * 1e-3),
            r(self.ballast.stiffness_n_per_m2 * 1e-6)
        )
    }

    /// The chosen mode counts and their top natural frequencies, for the console and the
    /// summaries, e.g. "266 rail modes per rail (auto: up to 6000 Hz; top 5993 Hz), 8 sleeper
    /// modes (auto: up to 6000 Hz; top 5431 Hz)" on the benchmark track.
    pub fn describe_modes(&self) -> Result<String, SimError> {
        let rail = RailModes::new(&self.rail, self.rail_length_m(), self.rail_mode_count()?)?;
        Ok(self.describe_built_modes(&rail, &self.sleeper_mode_set()?))
    }

    /// [`TrackSettings::describe_modes`] of modes already built from these settings (a run's
    /// own: the Wittrick–Williams count and the rail modes are not computed again).
    pub fn describe_built_modes(&self, rail: &RailModes, sleeper: &SleeperModes) -> String {
        let top = |w: &[f64]| w.last().copied().unwrap_or(0.0) / (2.0 * std::f64::consts::PI);
        let how = |m: ModeCount| match m {
            ModeCount::Auto => format!("auto: up to {} Hz; ", self.bandwidth_hz),
            ModeCount::Count(_) => String::new(),
        };
        format!(
            "{} rail modes per rail ({}top {:.0} Hz), {} sleeper modes ({}top {:.0} Hz)",
            rail.elastic_len(),
            how(self.rail_modes),
            top(rail.angular_frequencies()),
            sleeper.len() - 2,
            how(self.sleeper_modes),
            top(sleeper.angular_frequencies())
        )
    }

    /// The elastic sleeper modes per sleeper these settings ask for: the explicit count, or
    /// for `"auto"` the number of modes with natural frequency up to `bandwidth_hz`, at most
    /// [`MAX_AUTO_SLEEPER_MODES`].
    pub fn sleeper_mode_count(&self) -> Result<usize, SimError> {
        match self.sleeper_modes {
            ModeCount::Count(n) => Ok(n),
            ModeCount::Auto => {
                let omega_max = 2.0 * std::f64::consts::PI * self.bandwidth_hz;
                let modes = self.sleeper_modes_with(MAX_AUTO_SLEEPER_MODES)?;
                let elastic = &modes.angular_frequencies()[2..];
                Ok(elastic.iter().take_while(|&&w| w <= omega_max).count())
            }
        }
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
        if let ModeCount::Count(n) = self.rail_modes {
            if !(1..=MAX_RAIL_MODES).contains(&n) {
                return Err(SimError::invalid(
                    "track.rail_modes (--rail-modes)",
                    format!("{n}; allowed 1 to {MAX_RAIL_MODES}, or \"auto\""),
                ));
            }
        }
        if let ModeCount::Count(n) = self.sleeper_modes {
            if n > 40 {
                return Err(SimError::invalid(
                    "track.sleeper_modes (--sleeper-modes)",
                    format!("{n}; allowed 0 to 40, or \"auto\""),
                ));
            }
        }
        let f = self.bandwidth_hz;
        if !(100.0..=50_000.0).contains(&f) {
            return Err(SimError::invalid(
                "track.bandwidth_hz (--bandwidth-hz)",
                format!("{f}; allowed 100 to 50000 Hz (default {DEFAULT_BANDWIDTH_HZ})"),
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
