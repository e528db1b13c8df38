//! Wheel and rail irregularities: everything that adds to the wheel–rail compression (SPEC §3,
//! the paper's section 2.4 and Fig. 4).
//!
//! # Signs
//!
//! * The **wheel irregularity** eta (m) is the rigid **drop** of the wheel centre: how far the
//!   centre of the undeformed wheel sits below that of a round wheel when both touch the
//!   undeformed level rail (SPEC §3; the `tables` crate's `rigid_drop`). A flat gives eta >= 0;
//!   a radius excess Δr at the contact lifts the wheel, eta = -Δr.
//! * The **rail irregularity** r (m) is the height of the rail surface above its nominal
//!   (z-up): a bump or a corrugation crest is r > 0.
//! * With w the wheel-centre displacement (z-up, zero for a round wheel just touching the
//!   undeformed rail) and v the rail displacement at the contact, the compression is
//!   delta = (v + r) - (w + eta) ([`compression`]); at rigid first touch w = v + r - eta, i.e.
//!   the wheel centre has dropped by eta. (SPEC §3 writes (w - eta); with eta >= 0 defined as a
//!   drop that would make a flat lift the wheel, so the drop enters with +.)
//!
//! # Wheel angle
//!
//! A wheel's flat returns once per revolution. For a wheel whose centre is at track position x
//! and a flat whose centre is at the bottom when the wheel centre is at x_f, the angle is
//! alpha = wrap((x - x_f) / R) in (-pi, pi] (SPEC §3: alpha > 0 once the flat's centre has
//! passed the contact). The material angle of the tread at the contact is psi = x / R for the
//! out-of-roundness (psi = alpha measured from the flat's centre, as in the contact tables).
//!
//! Everything here is evaluated per wheel or per rail without allocation.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::SimError;
use railmodal_numeric::wrap_pi_by_reflection;
use tables::FlatKind;

use std::f64::consts::TAU;

pub use tables::model::{fresh_flat_depth, PAPER_FRESH_FLAT_LENGTH_M, PAPER_ROUNDED_FLAT_LENGTH_M};

/// Compression delta = (v + r) - (w + eta) (m): rail displacement `rail_z` and irregularity
/// `rail_r` at the contact, wheel-centre displacement `wheel_z` and wheel drop `eta` (SPEC §3,
/// with the drop's sign; see the module docs). Contact is lost when delta <= 0.
pub fn compression(rail_z: f64, rail_r: f64, wheel_z: f64, eta: f64) -> f64 {
    (rail_z + rail_r) - (wheel_z + eta)
}

/// Exact rigid drop of a fresh flat (a chord of half-angle beta = asin(L / 2R)) at wheel angle
/// `alpha` (rad): eta = R (1 - cos(beta - |alpha|)) for |alpha| < beta, else 0.
///
/// At angle alpha the chord spans the polar angles [-alpha - beta, -alpha + beta] about the
/// downward vertical; the lowest wheel point is max_phi r(phi) cos(phi). For |alpha| < beta the
/// vertical phi = 0 lies on the chord, whose lowest point is its end nearer the vertical, at
/// |phi| = beta - |alpha| on the round tread: depth R cos(beta - |alpha|). For |alpha| >= beta the
/// chord has left the bottom and the round tread touches at phi = 0, eta = 0 (the same formula
/// as contact-precompute's `geometry.rs`, which finds the maximum numerically).
pub fn fresh_flat_drop(radius: f64, half_angle: f64, alpha: f64) -> f64 {
    let t = half_angle - alpha.abs();
    if t > 0.0 {
        2.0 * radius * (0.5 * t).sin().powi(2)
    } else {
        0.0
    }
}

/// Rounded-flat wheel-centre irregularity at track distance `s` (m) from the flat's centre
/// (SPEC §3, the classical form): eta = (d/2)(1 + cos(2 pi s / L)) for |s| < L/2, else 0,
/// i.e. (d/2)(1 - cos(2 pi (x - x0) / L)) on x0 <= x <= x0 + L with x0 = x_f - L/2.
pub fn rounded_flat_drop(length: f64, depth: f64, s: f64) -> f64 {
    if s.abs() < 0.5 * length {
        0.5 * depth * (1.0 + (TAU * s / length).cos())
    } else {
        0.0
    }
}

/// Which wheels an irregularity is on: `"first"` (wheel 1, the front wheelset's right wheel),
/// `"all"`, or a list of 1-based wheel numbers, e.g. `[1, 2]` (SPEC §3 numbering).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WheelSelection {
    /// Wheel 1 only.
    First,
    /// Every wheel.
    All,
    /// These wheels (1-based).
    Wheels(Vec<usize>),
}

impl WheelSelection {
    /// 0-based wheel indices for a vehicle of `wheel_count` wheels; `key` names the setting.
    pub fn resolve(&self, wheel_count: usize, key: &str) -> Result<Vec<usize>, SimError> {
        match self {
            WheelSelection::First => Ok(vec![0]),
            WheelSelection::All => Ok((0..wheel_count).collect()),
            WheelSelection::Wheels(list) => {
                let mut out: Vec<usize> = Vec::with_capacity(list.len());
                for &w in list {
                    if !(1..=wheel_count).contains(&w) {
                        return Err(SimError::invalid(
                            key,
                            format!(
                                "wheel {w}; the vehicle has {wheel_count} wheels \
                                 (allowed 1..={wheel_count}, right wheel first)"
                            ),
                        ));
                    }
                    if out.contains(&(w - 1)) {
                        return Err(SimError::invalid(key, format!("wheel {w} is listed twice")));
                    }
                    out.push(w - 1);
                }
                Ok(out)
            }
        }
    }
}

impl Serialize for WheelSelection {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            WheelSelection::First => s.serialize_str("first"),
            WheelSelection::All => s.serialize_str("all"),
            WheelSelection::Wheels(list) => list.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for WheelSelection {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WheelSelection;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"first\", \"all\" or a list of 1-based wheel numbers")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<WheelSelection, E> {
                match v {
                    "first" => Ok(WheelSelection::First),
                    "all" => Ok(WheelSelection::All),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<WheelSelection, A::Error> {
                let mut list = Vec::new();
                while let Some(w) = seq.next_element::<usize>()? {
                    list.push(w);
                }
                Ok(WheelSelection::Wheels(list))
            }
        }
        d.deserialize_any(V)
    }
}

/// Which rails a rail irregularity is on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RailSelection {
    /// Both rails (the same profile on each).
    #[default]
    Both,
    /// The right rail (rail 0, y < 0).
    Right,
    /// The left rail (rail 1, y > 0).
    Left,
}

impl RailSelection {
    /// Whether rail `rail` (0 right, 1 left) is selected.
    pub fn includes(self, rail: usize) -> bool {
        match self {
            RailSelection::Both => true,
            RailSelection::Right => rail == 0,
            RailSelection::Left => rail == 1,
        }
    }
}

/// A wheel flat (scenario table `[irregularity.flat]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelFlatSettings {
    /// `none`, `fresh` or `rounded` [default: none].
    pub kind: FlatKind,
    /// Flat length L (m): the chord of a fresh flat, the track length of a rounded one
    /// [default: 0.0927 fresh, 0.15 rounded (the paper's Fig. 4)].
    pub length_m: Option<f64>,
    /// Rounded flat depth d (m) [default: the depth R (1 - cos asin(0.0927 / 2R)) of the
    /// paper's 92.7 mm fresh flat on this wheel, 2.15 mm for R = 0.5 m]. A fresh flat's depth
    /// follows from its length and must not be given.
    pub depth_m: Option<f64>,
    /// Track x (m) of the wheel centre when the flat's centre is at the bottom (alpha = 0)
    /// [default: 16.25, the middle of the paper's 32.5 m rail]. The flat also meets the rail
    /// at every x_f + k 2 pi R.
    pub position_m: f64,
    /// Wheels with the flat [default: "first"].
    pub wheels: WheelSelection,
    /// Where the flat starts to strike (m): the wheel is round while its centre is at
    /// x < this, so the strikes x_f + k 2 pi R before it are left out [default: none, the flat
    /// strikes at every x_f + k 2 pi R]. An impact study sets it to x_f - pi R, so that its
    /// run-in, however long, meets no earlier passage.
    pub strikes_from_m: Option<f64>,
}

impl Default for WheelFlatSettings {
    fn default() -> Self {
        WheelFlatSettings {
            kind: FlatKind::None,
            length_m: None,
            depth_m: None,
            position_m: 16.25,
            wheels: WheelSelection::First,
            strikes_from_m: None,
        }
    }
}

/// One out-of-roundness harmonic: Δr(psi) = A cos(n psi + phi).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Harmonic {
    /// Order n >= 1 (lobes per revolution). Required.
    pub order: u32,
    /// Amplitude A (m), 0 <= A < R: half the peak-to-peak radius variation. Required.
    pub amplitude_m: f64,
    /// Phase phi (rad) [default: 0].
    #[serde(default)]
    pub phase_rad: f64,
}

/// Wheel out-of-roundness (scenario table `[irregularity.out_of_roundness]`):
/// radius deviation Δr(psi) = sum_n A_n cos(n psi + phi_n), psi = x / R.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutOfRoundnessSettings {
    /// Wheels that are out of round [default: "all"].
    pub wheels: WheelSelection,
    /// Harmonics [default: none].
    pub harmonics: Vec<Harmonic>,
}

impl Default for OutOfRoundnessSettings {
    fn default() -> Self {
        OutOfRoundnessSettings {
            wheels: WheelSelection::All,
            harmonics: Vec::new(),
        }
    }
}

/// Rail corrugation (one entry of `[[irregularity.corrugation]]`):
/// r(x) = (A/2) sin(2 pi (x - x_a) / lambda) on x_a <= x <= x_e, 0 elsewhere.
///
/// The zone ends at x_e, the last whole half-wavelength from x_a within `to_m`, so r is
/// continuous (its slope jumps at both ends; no taper).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CorrugationSettings {
    /// Wavelength lambda (m) [default: 0.05, short-pitch corrugation].
    pub wavelength_m: f64,
    /// Peak-to-peak amplitude A (m) [default: 50e-6].
    pub amplitude_m: f64,
    /// Start x_a (m) [default: 10].
    pub from_m: f64,
    /// End (m), > from_m + lambda/2, may be inf [default: 20].
    pub to_m: f64,
    /// Rails [default: both].
    pub rails: RailSelection,
}

impl Default for CorrugationSettings {
    fn default() -> Self {
        CorrugationSettings {
            wavelength_m: 0.05,
            amplitude_m: 50e-6,
            from_m: 10.0,
            to_m: 20.0,
            rails: RailSelection::Both,
        }
    }
}

/// Measured rail roughness (one entry of `[[irregularity.roughness]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughnessSettings {
    /// CSV file with the header `x_m,r_m`: track x (m, strictly increasing) and rail surface
    /// height (m, z-up). Required; a relative path is the caller's to resolve (the scenario
    /// loader resolves it against the scenario file's folder).
    pub csv: PathBuf,
    /// Rails [default: both].
    #[serde(default)]
    pub rails: RailSelection,
}

/// All irregularities (scenario table `[irregularity]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IrregularitySettings {
    /// Wheel radius R (m) [default: 0.5].
    pub wheel_radius_m: f64,
    /// Wheel flat [default: none].
    pub flat: WheelFlatSettings,
    /// Wheel out-of-roundness [default: none].
    pub out_of_roundness: OutOfRoundnessSettings,
    /// Rail corrugation zones [default: none].
    pub corrugation: Vec<CorrugationSettings>,
    /// Measured rail roughness profiles, added together [default: none].
    pub roughness: Vec<RoughnessSettings>,
}

impl Default for IrregularitySettings {
    fn default() -> Self {
        IrregularitySettings {
            wheel_radius_m: 0.5,
            flat: WheelFlatSettings::default(),
            out_of_roundness: OutOfRoundnessSettings::default(),
            corrugation: Vec::new(),
            roughness: Vec::new(),
        }
    }
}

impl IrregularitySettings {
    /// Check every value that needs neither the vehicle nor the files (see
    /// [`Irregularities::new`]).
    pub fn validate(&self) -> Result<(), SimError> {
        let r = self.wheel_radius_m;
        if !(r > 0.0 && r.is_finite()) {
            return Err(SimError::invalid(
                "irregularity.wheel_radius_m",
                format!("{r} m; must be positive and finite (e.g. 0.5)"),
            ));
        }
        FlatShape::new(&self.flat, r)?;
        for (i, h) in self.out_of_roundness.harmonics.iter().enumerate() {
            check_harmonic(i, h, r)?;
        }
        for (i, c) in self.corrugation.iter().enumerate() {
            Corrugation::new(i, c)?;
        }
        Ok(())
    }
}

fn check_harmonic(i: usize, h: &Harmonic, radius: f64) -> Result<(), SimError> {
    let key = |k: &str| format!("irregularity.out_of_roundness.harmonics[{i}].{k}");
    if h.order == 0 {
        return Err(SimError::invalid(key("order"), "0; must be >= 1"));
    }
    if !(h.amplitude_m >= 0.0 && h.amplitude_m < radius) {
        return Err(SimError::invalid(
            key("amplitude_m"),
            format!("{} m; allowed 0 <= A < R = {radius} m", h.amplitude_m),
        ));
    }
    if !h.phase_rad.is_finite() {
        return Err(SimError::invalid(key("phase_rad"), "must be finite"));
    }
    Ok(())
}

impl WheelFlatSettings {
    /// The flat's length L and depth d (m), its defaults resolved for a wheel of radius `r`
    /// (m) (a fresh flat's depth is its sagitta, [`fresh_flat_depth`]), or None for no flat.
    pub fn dimensions(&self, r: f64) -> Result<Option<(f64, f64)>, SimError> {
        Ok(match FlatShape::new(self, r)? {
            None => None,
            Some(FlatShape::Fresh { half_angle }) => {
                let l = 2.0 * r * half_angle.sin();
                Some((l, fresh_flat_depth(r, l)))
            }
            Some(FlatShape::Rounded { length, depth }) => Some((length, depth)),
        })
    }

    /// The flat in words, its defaults resolved for a wheel of radius `r` (m): `"rounded
    /// flat 150 x 2.15 mm"`, `"fresh flat 92.7 mm (2.15 mm deep)"` or `"no flat"`.
    pub fn describe(&self, r: f64) -> Result<String, SimError> {
        // Millimetres to the micrometre, without trailing zeros: 150, 2.15, 92.7.
        let mm = |v: f64| {
            let t = format!("{:.3}", v * 1e3);
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        };
        Ok(match FlatShape::new(self, r)? {
            None => "no flat".into(),
            Some(FlatShape::Fresh { half_angle }) => {
                let l = 2.0 * r * half_angle.sin();
                format!(
                    "fresh flat {} mm ({} mm deep)",
                    mm(l),
                    mm(fresh_flat_depth(r, l))
                )
            }
            Some(FlatShape::Rounded { length, depth }) => {
                format!("rounded flat {} x {} mm", mm(length), mm(depth))
            }
        })
    }
}

/// A checked flat shape.
#[derive(Clone, Copy, Debug, PartialEq)]
enum FlatShape {
    Fresh { half_angle: f64 },
    Rounded { length: f64, depth: f64 },
}

impl FlatShape {
    /// The shape of `s` on a wheel of radius `r`, or None for no flat.
    fn new(s: &WheelFlatSettings, r: f64) -> Result<Option<Self>, SimError> {
        if !s.position_m.is_finite() {
            return Err(SimError::invalid(
                "irregularity.flat.position_m",
                format!("{}; must be finite", s.position_m),
            ));
        }
        if let Some(x) = s.strikes_from_m.filter(|x| !x.is_finite()) {
            return Err(SimError::invalid(
                "irregularity.flat.strikes_from_m",
                format!("{x}; must be finite (or left out: the flat strikes everywhere)"),
            ));
        }
        match s.kind {
            FlatKind::None => Ok(None),
            FlatKind::Fresh => Self::fresh(s, r).map(Some),
            FlatKind::Rounded => Self::rounded(s, r).map(Some),
        }
    }

    fn fresh(s: &WheelFlatSettings, r: f64) -> Result<Self, SimError> {
        let l = s.length_m.unwrap_or(PAPER_FRESH_FLAT_LENGTH_M);
        if !(l > 0.0 && l < 2.0 * r) {
            return Err(SimError::invalid(
                "irregularity.flat.length_m",
                format!(
                    "{l} m; a fresh flat's chord must be 0 < L < 2R = {} m",
                    2.0 * r
                ),
            ));
        }
        if let Some(d) = s.depth_m {
            return Err(SimError::invalid(
                "irregularity.flat.depth_m",
                format!(
                    "{d} m given for a fresh flat, whose depth follows from its length: \
                     R (1 - cos asin(L/2R)) = {:.4e} m; remove depth_m or use kind = \"rounded\"",
                    fresh_flat_depth(r, l)
                ),
            ));
        }
        Ok(FlatShape::Fresh {
            half_angle: (0.5 * l / r).asin(),
        })
    }

    fn rounded(s: &WheelFlatSettings, r: f64) -> Result<Self, SimError> {
        let l = s.length_m.unwrap_or(PAPER_ROUNDED_FLAT_LENGTH_M);
        if !(l > 0.0 && l < TAU * r) {
            return Err(SimError::invalid(
                "irregularity.flat.length_m",
                format!(
                    "{l} m; a rounded flat must be 0 < L < 2 pi R = {} m",
                    TAU * r
                ),
            ));
        }
        let d = s
            .depth_m
            .unwrap_or_else(|| fresh_flat_depth(r, PAPER_FRESH_FLAT_LENGTH_M.min(2.0 * r)));
        if !(d > 0.0 && d < r) {
            return Err(SimError::invalid(
                "irregularity.flat.depth_m",
                format!("{d} m; allowed 0 < d < R = {r} m"),
            ));
        }
        Ok(FlatShape::Rounded {
            length: l,
            depth: d,
        })
    }
}

/// A checked corrugation zone.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Corrugation {
    wavenumber: f64,
    half_amplitude: f64,
    from: f64,
    end: f64,
    rails: RailSelection,
}

impl Corrugation {
    fn new(i: usize, c: &CorrugationSettings) -> Result<Self, SimError> {
        let key = |k: &str| format!("irregularity.corrugation[{i}].{k}");
        let lambda = c.wavelength_m;
        if !(lambda > 0.0 && lambda.is_finite()) {
            return Err(SimError::invalid(
                key("wavelength_m"),
                format!("{lambda} m; must be positive and finite"),
            ));
        }
        if !(c.amplitude_m >= 0.0 && c.amplitude_m.is_finite()) {
            return Err(SimError::invalid(
                key("amplitude_m"),
                format!(
                    "{} m; must be >= 0 and finite (peak to peak)",
                    c.amplitude_m
                ),
            ));
        }
        if !c.from_m.is_finite() {
            return Err(SimError::invalid(key("from_m"), "must be finite"));
        }
        let half = 0.5 * lambda;
        if !(c.to_m - c.from_m >= half) {
            return Err(SimError::invalid(
                key("to_m"),
                format!(
                    "{} m; must be at least from_m + wavelength/2 = {} m",
                    c.to_m,
                    c.from_m + half
                ),
            ));
        }
        // The last whole half-wave within to_m (1e-9 keeps an exact multiple).
        let halves = ((c.to_m - c.from_m) / half + 1e-9).floor();
        Ok(Corrugation {
            wavenumber: TAU / lambda,
            half_amplitude: 0.5 * c.amplitude_m,
            from: c.from_m,
            end: c.from_m + halves * half,
            rails: c.rails,
        })
    }

    fn eval(&self, x: f64) -> f64 {
        if x >= self.from && x <= self.end {
            self.half_amplitude * (self.wavenumber * (x - self.from)).sin()
        } else {
            0.0
        }
    }
}

/// A measured roughness profile: linear between the points, 0 outside their range.
#[derive(Clone, Debug, PartialEq)]
pub struct RoughnessProfile {
    x: Vec<f64>,
    r: Vec<f64>,
}

impl RoughnessProfile {
    /// Read a CSV file with the header `x_m,r_m` (see [`RoughnessProfile::from_csv_str`]).
    pub fn from_csv_file(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SimError::io("reading roughness file", path, e))?;
        Self::from_csv_str(&text, &path.display().to_string())
    }

    /// Parse CSV text: blank lines and lines starting with `#` are skipped; the first other
    /// line must be the header `x_m,r_m`; then at least two rows `x,r` with x strictly
    /// increasing. `source` names the file in errors, with the line number.
    pub fn from_csv_str(text: &str, source: &str) -> Result<Self, SimError> {
        let what = format!("roughness file {source}");
        let err =
            |line: usize, msg: String| SimError::invalid(&what, format!("line {line}: {msg}"));
        let mut rows = tables::csv_records(text);
        match rows
            .next()
            .transpose()
            .map_err(|e| err(e.line, e.message))?
        {
            Some(h) if h.fields.iter().eq(["x_m", "r_m"]) => {}
            Some(h) => {
                return Err(err(
                    h.line,
                    format!("header is {:?}; expected \"x_m,r_m\"", h.joined()),
                ))
            }
            None => {
                return Err(SimError::invalid(
                    &what,
                    "empty; expected a header \"x_m,r_m\"",
                ))
            }
        }
        let (mut x, mut r) = (Vec::new(), Vec::new());
        for row in rows {
            let row = row.map_err(|e| err(e.line, e.message))?;
            let n = row.line;
            let (xi, ri) = parse_row(&row).map_err(|m| err(n, m))?;
            if let Some(&prev) = x.last() {
                if !(xi > prev) {
                    return Err(err(
                        n,
                        format!("x_m {xi} does not exceed the previous {prev}; x must be strictly increasing"),
                    ));
                }
            }
            x.push(xi);
            r.push(ri);
        }
        if x.len() < 2 {
            return Err(SimError::invalid(
                &what,
                format!("{} data row(s); give at least 2", x.len()),
            ));
        }
        Ok(RoughnessProfile { x, r })
    }

    /// Rail height r(x) (m): linear interpolation, 0 outside [x_first, x_last].
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.x.len();
        if !(x >= self.x[0] && x <= self.x[n - 1]) {
            return 0.0;
        }
        let i = self.x.partition_point(|&xi| xi <= x).clamp(1, n - 1);
        let t = (x - self.x[i - 1]) / (self.x[i] - self.x[i - 1]);
        self.r[i - 1] + t * (self.r[i] - self.r[i - 1])
    }

    /// The x range [first, last] (m).
    pub fn range(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }
}

fn parse_row(record: &tables::CsvRecord) -> Result<(f64, f64), String> {
    let f = &record.fields;
    if f.len() != 2 {
        return Err(format!(
            "{} fields in {:?}; expected 2 (x_m,r_m)",
            f.len(),
            record.joined()
        ));
    }
    let num = |s: &str, name: &str| -> Result<f64, String> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("{name} {s:?} is not a finite number")),
        }
    };
    Ok((num(&f[0], "x_m")?, num(&f[1], "r_m")?))
}

/// The irregularities of one wheel.
#[derive(Clone, Debug, Default, PartialEq)]
struct WheelIrregularity {
    flat: Option<FlatShape>,
    harmonics: Vec<Harmonic>,
}

/// The rail irregularities of one rail.
#[derive(Clone, Debug, Default, PartialEq)]
struct RailIrregularity {
    corrugation: Vec<Corrugation>,
    roughness: Vec<RoughnessProfile>,
}

/// Every irregularity of a run, checked, per wheel and per rail.
#[derive(Clone, Debug, PartialEq)]
pub struct Irregularities {
    radius: f64,
    flat_position: f64,
    /// The wheel is round for x below this (`flat.strikes_from_m`, else -inf).
    flat_from: f64,
    wheels: Vec<WheelIrregularity>,
    rails: [RailIrregularity; 2],
}

impl Irregularities {
    /// Check `settings` for a vehicle of `wheel_count` wheels and read the roughness files.
    pub fn new(settings: &IrregularitySettings, wheel_count: usize) -> Result<Self, SimError> {
        settings.validate()?;
        let r = settings.wheel_radius_m;
        let mut wheels = vec![WheelIrregularity::default(); wheel_count];
        if let Some(shape) = FlatShape::new(&settings.flat, r)? {
            for w in settings
                .flat
                .wheels
                .resolve(wheel_count, "irregularity.flat.wheels")?
            {
                wheels[w].flat = Some(shape);
            }
        }
        let oor = &settings.out_of_roundness;
        if !oor.harmonics.is_empty() {
            let key = "irregularity.out_of_roundness.wheels";
            for w in oor.wheels.resolve(wheel_count, key)? {
                wheels[w].harmonics = oor.harmonics.clone();
            }
        }
        let mut rails = [RailIrregularity::default(), RailIrregularity::default()];
        for (i, c) in settings.corrugation.iter().enumerate() {
            let c = Corrugation::new(i, c)?;
            for (k, rail) in rails.iter_mut().enumerate() {
                if c.rails.includes(k) {
                    rail.corrugation.push(c);
                }
            }
        }
        for s in &settings.roughness {
            let profile = RoughnessProfile::from_csv_file(&s.csv)?;
            for (k, rail) in rails.iter_mut().enumerate() {
                if s.rails.includes(k) {
                    rail.roughness.push(profile.clone());
                }
            }
        }
        Ok(Irregularities {
            radius: r,
            flat_position: settings.flat.position_m,
            flat_from: settings.flat.strikes_from_m.unwrap_or(f64::NEG_INFINITY),
            wheels,
            rails,
        })
    }

    /// Wheel radius R (m).
    pub fn wheel_radius_m(&self) -> f64 {
        self.radius
    }

    /// Whether wheel `wheel` (0-based) has a flat.
    pub fn has_flat(&self, wheel: usize) -> bool {
        self.wheels[wheel].flat.is_some()
    }

    /// Flat angle alpha = wrap((x - x_f) / R) (rad) of wheel `wheel` at centre position `x`,
    /// or None without a flat; this is the angle to query a contact table with.
    pub fn flat_angle(&self, wheel: usize, x: f64) -> Option<f64> {
        if x < self.flat_from {
            return None;
        }
        self.wheels[wheel]
            .flat
            .map(|_| wrap_pi_by_reflection((x - self.flat_position) / self.radius))
    }

    /// Rigid drop of wheel `wheel`'s flat at centre position `x` (m) for Hertz contact: the
    /// exact chord drop of a fresh flat, the cosine of a rounded one, 0 without a flat. With a
    /// contact table, take eta(alpha) from the table instead.
    pub fn flat_drop(&self, wheel: usize, x: f64) -> f64 {
        let Some(shape) = self.wheels[wheel].flat.filter(|_| x >= self.flat_from) else {
            return 0.0;
        };
        let alpha = wrap_pi_by_reflection((x - self.flat_position) / self.radius);
        match shape {
            FlatShape::Fresh { half_angle } => fresh_flat_drop(self.radius, half_angle, alpha),
            FlatShape::Rounded { length, depth } => {
                rounded_flat_drop(length, depth, self.radius * alpha)
            }
        }
    }

    /// Drop from out-of-roundness, -Δr(psi) with psi = x / R (m): a radius excess lifts.
    pub fn out_of_round_drop(&self, wheel: usize, x: f64) -> f64 {
        let psi = x / self.radius;
        -self.wheels[wheel]
            .harmonics
            .iter()
            .map(|h| h.amplitude_m * (h.order as f64 * psi + h.phase_rad).cos())
            .sum::<f64>()
    }

    /// Total wheel irregularity eta_w(x) (m) for Hertz contact: flat + out-of-roundness
    /// (superposed, valid while both are small against R).
    pub fn wheel_drop(&self, wheel: usize, x: f64) -> f64 {
        self.flat_drop(wheel, x) + self.out_of_round_drop(wheel, x)
    }

    /// Rail irregularity r(x) (m, z-up) of rail `rail` (0 right, 1 left): corrugation plus
    /// roughness.
    pub fn rail(&self, rail: usize, x: f64) -> f64 {
        let r = &self.rails[rail];
        r.corrugation.iter().map(|c| c.eval(x)).sum::<f64>()
            + r.roughness.iter().map(|p| p.eval(x)).sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::value::{Error as DeError, SeqDeserializer, StrDeserializer};
    use std::f64::consts::PI;

    const R: f64 = 0.5;

    fn with(settings: IrregularitySettings, wheels: usize) -> Irregularities {
        Irregularities::new(&settings, wheels).unwrap()
    }

    fn flat(kind: FlatKind, wheels: WheelSelection) -> IrregularitySettings {
        IrregularitySettings {
            flat: WheelFlatSettings {
                kind,
                wheels,
                ..WheelFlatSettings::default()
            },
            ..IrregularitySettings::default()
        }
    }

    #[test]
    fn fresh_flat_drop_is_the_chord_depth_at_zero_and_symmetric() {
        let beta = (0.5 * PAPER_FRESH_FLAT_LENGTH_M / R).asin();
        let depth = R * (1.0 - beta.cos());
        assert!((fresh_flat_drop(R, beta, 0.0) - depth).abs() < 1e-16);
        // The series l^2/8R + l^4/128R^3 (next term ~2e-8 m).
        let l = PAPER_FRESH_FLAT_LENGTH_M;
        assert!((depth - (l * l / (8.0 * R) + l.powi(4) / (128.0 * R.powi(3)))).abs() < 1e-7);
        for k in 0..=100 {
            let a = k as f64 * 1.2 * beta / 100.0;
            assert_eq!(fresh_flat_drop(R, beta, a), fresh_flat_drop(R, beta, -a));
        }
        assert_eq!(fresh_flat_drop(R, beta, beta), 0.0);
        assert_eq!(fresh_flat_drop(R, beta, 1.5 * beta), 0.0);
        // Continuous at the edge |alpha| = beta.
        assert!(fresh_flat_drop(R, beta, beta * (1.0 - 1e-9)) < 1e-15);
    }

    #[test]
    fn fresh_flat_drop_matches_a_brute_force_lowest_point_search() {
        // The tread: r(psi) = R cos(beta) / cos(psi) on the chord, R elsewhere; the centre
        // height at touch is max over phi of r(phi + alpha) cos(phi).
        let beta = (0.5 * PAPER_FRESH_FLAT_LENGTH_M / R).asin();
        let radius = |psi: f64| {
            if psi.abs() < beta {
                R * beta.cos() / psi.cos()
            } else {
                R
            }
        };
        for k in -30..=30 {
            let alpha = k as f64 * 0.05 * beta;
            let n = 200_000;
            let reach = (0..=n)
                .map(|i| -0.3 + 0.6 * i as f64 / n as f64)
                .chain([beta - alpha, -beta - alpha])
                .map(|phi| radius(phi + alpha) * phi.cos())
                .fold(f64::NEG_INFINITY, f64::max);
            let eta = fresh_flat_drop(R, beta, alpha);
            assert!(
                (R - reach - eta).abs() < 1e-12,
                "alpha {alpha}: {} vs {eta}",
                R - reach
            );
        }
    }

    #[test]
    fn flats_return_once_per_revolution() {
        for kind in [FlatKind::Fresh, FlatKind::Rounded] {
            let irr = with(flat(kind, WheelSelection::First), 2);
            let xf = 16.25;
            for k in -20..=20 {
                let x = xf + k as f64 * 1e-3;
                let eta = irr.flat_drop(0, x);
                for rev in [-2.0, -1.0, 1.0, 3.0] {
                    let again = irr.flat_drop(0, x + rev * TAU * R);
                    assert!((again - eta).abs() < 1e-12, "{kind:?} x {x}");
                }
            }
            assert!(irr.flat_drop(0, xf) > 2e-3);
            assert_eq!(irr.flat_drop(0, xf + 0.5 * PI * R), 0.0);
            // Only wheel 1 has it.
            assert_eq!(irr.flat_drop(1, xf), 0.0);
            assert!(irr.has_flat(0) && !irr.has_flat(1));
        }
    }

    #[test]
    fn flat_angle_follows_the_wheel_centre() {
        let irr = with(flat(FlatKind::Fresh, WheelSelection::All), 4);
        assert_eq!(irr.flat_angle(3, 16.25), Some(0.0));
        // 10 mm past the flat position the flat's centre has passed: alpha = +0.02 rad.
        assert!((irr.flat_angle(0, 16.26).unwrap() - 0.02).abs() < 1e-12);
        // Half a revolution away the angle is +-pi (the wrap point).
        assert!((irr.flat_angle(0, 16.25 + PI * R).unwrap().abs() - PI).abs() < 1e-12);
        assert!((irr.flat_angle(0, 16.25 - 1.01 * PI * R).unwrap() - 0.99 * PI).abs() < 1e-12);
        let none = with(IrregularitySettings::default(), 2);
        assert_eq!(none.flat_angle(0, 16.25), None);
        assert_eq!(none.wheel_drop(0, 16.25), 0.0);
    }

    #[test]
    fn a_flat_strikes_only_from_strikes_from_m_on() {
        let mut settings = IrregularitySettings::default();
        settings.flat.kind = FlatKind::Rounded;
        settings.flat.position_m = 10.0;
        let circumference = std::f64::consts::TAU * settings.wheel_radius_m;
        let everywhere = Irregularities::new(&settings, 2).unwrap();
        settings.flat.strikes_from_m = Some(10.0 - 0.5 * circumference);
        let once = Irregularities::new(&settings, 2).unwrap();
        // The strike at x_f is the same; the one before it is gone, the wheel round there.
        for x in [9.95, 10.0, 10.03, 10.0 + circumference] {
            assert_eq!(once.flat_drop(0, x), everywhere.flat_drop(0, x), "{x}");
            assert_eq!(once.flat_angle(0, x), everywhere.flat_angle(0, x), "{x}");
        }
        let before = 10.0 - circumference + 0.01;
        assert!(everywhere.flat_drop(0, before) > 0.0);
        assert_eq!(once.flat_drop(0, before), 0.0);
        assert_eq!(once.flat_angle(0, before), None);
        settings.flat.strikes_from_m = Some(f64::NAN);
        let e = Irregularities::new(&settings, 2).unwrap_err().to_string();
        assert!(e.contains("irregularity.flat.strikes_from_m"), "{e}");
    }

    #[test]
    fn rounded_flat_is_the_cosine_with_peak_d_at_the_flat_position() {
        let (l, d, xf) = (0.15, 2.15e-3, 16.25);
        let mut s = flat(FlatKind::Rounded, WheelSelection::First);
        s.flat.depth_m = Some(d);
        let irr = with(s, 2);
        assert!((irr.flat_drop(0, xf) - d).abs() < 1e-15);
        let x0 = xf - 0.5 * l;
        for k in 0..=50 {
            let x = x0 + k as f64 * l / 50.0;
            let spec = 0.5 * d * (1.0 - (TAU * (x - x0) / l).cos());
            assert!((irr.flat_drop(0, x) - spec).abs() < 1e-12, "x {x}");
            let u = xf + (xf - x);
            assert!((irr.flat_drop(0, u) - irr.flat_drop(0, x)).abs() < 1e-12);
        }
        assert_eq!(irr.flat_drop(0, x0 - 1e-6), 0.0);
        assert_eq!(irr.flat_drop(0, x0 + l + 1e-6), 0.0);
    }

    #[test]
    fn rounded_flat_depth_defaults_to_the_paper_fresh_flat() {
        let irr = with(flat(FlatKind::Rounded, WheelSelection::First), 2);
        let expected = fresh_flat_depth(R, 0.0927);
        assert!((irr.flat_drop(0, 16.25) - expected).abs() < 1e-15);
        assert!((expected - 2.1529e-3).abs() < 1e-7, "{expected}");
    }

    #[test]
    fn out_of_roundness_lifts_at_a_radius_excess() {
        let mut s = IrregularitySettings::default();
        s.out_of_roundness.harmonics = vec![
            Harmonic {
                order: 3,
                amplitude_m: 40e-6,
                phase_rad: 0.0,
            },
            Harmonic {
                order: 20,
                amplitude_m: 5e-6,
                phase_rad: 0.5,
            },
        ];
        let irr = with(s, 2);
        for k in 0..40 {
            let x = 0.037 * k as f64;
            let psi = x / R;
            let exact = -(40e-6 * (3.0 * psi).cos() + 5e-6 * (20.0 * psi + 0.5).cos());
            assert!((irr.wheel_drop(1, x) - exact).abs() < 1e-18);
            assert!((irr.out_of_round_drop(0, x + TAU * R) - exact).abs() < 1e-15);
        }
        // At x = 0 the order-3 lobe is a radius excess at the contact: eta < 0 (lifted).
        assert!(irr.out_of_round_drop(0, 0.0) < 0.0);
    }

    #[test]
    fn compression_vanishes_at_rigid_first_touch() {
        // A flat wheel on a rigid level rail touches with its centre dropped by eta.
        let irr = with(flat(FlatKind::Fresh, WheelSelection::First), 2);
        let eta = irr.wheel_drop(0, 16.25);
        assert!(eta > 0.0);
        assert!(compression(0.0, 0.0, -eta, eta).abs() < 1e-18);
        // Pressed 0.1 mm further down: compression 0.1 mm; a rail bump adds to it.
        assert!((compression(0.0, 0.0, -eta - 1e-4, eta) - 1e-4).abs() < 1e-15);
        assert!((compression(0.0, 2e-5, -eta - 1e-4, eta) - 1.2e-4).abs() < 1e-15);
    }

    #[test]
    fn corrugation_is_the_sine_inside_its_zone_and_continuous() {
        let s = IrregularitySettings {
            corrugation: vec![CorrugationSettings {
                wavelength_m: 0.06,
                amplitude_m: 40e-6,
                from_m: 5.0,
                to_m: 5.52,
                rails: RailSelection::Right,
            }],
            ..IrregularitySettings::default()
        };
        let irr = with(s, 2);
        for k in 0..=1000 {
            let x = 5.0 + k as f64 * 0.5 / 1000.0;
            let exact = 20e-6 * (TAU * (x - 5.0) / 0.06).sin();
            assert!((irr.rail(0, x) - exact).abs() < 1e-15);
            assert_eq!(irr.rail(1, x), 0.0);
        }
        // The zone ends at 5.0 + 17 half-waves = 5.51 m, where r = 0: continuous.
        assert!(irr.rail(0, 5.51 - 1e-9).abs() < 1e-11);
        assert!(irr.rail(0, 5.495) > 1.99e-5);
        assert_eq!(irr.rail(0, 5.51 + 1e-9), 0.0);
        assert_eq!(irr.rail(0, 4.99), 0.0);
        // Peak to peak = the amplitude.
        let xs = (0..600).map(|k| 5.0 + k as f64 * 1e-4);
        let (lo, hi) = xs.fold((0.0f64, 0.0f64), |(a, b), x| {
            let r = irr.rail(0, x);
            (a.min(r), b.max(r))
        });
        assert!((hi - lo - 40e-6).abs() < 1e-9);
    }

    #[test]
    fn roughness_csv_interpolates_and_is_zero_outside() {
        let text = "# measured\nx_m, r_m\n1.0,0.0\n1.5,1e-5\n2.0,-1e-5\n\n";
        let p = RoughnessProfile::from_csv_str(text, "rough.csv").unwrap();
        assert_eq!(p.range(), (1.0, 2.0));
        assert!((p.eval(1.25) - 5e-6).abs() < 1e-18);
        assert!((p.eval(1.75) - 0.0).abs() < 1e-18);
        assert_eq!(p.eval(1.5), 1e-5);
        assert_eq!(p.eval(2.0), -1e-5);
        assert_eq!(p.eval(0.99), 0.0);
        assert_eq!(p.eval(2.01), 0.0);
    }

    #[test]
    fn roughness_csv_errors_name_the_file_and_line() {
        let cases = [
            ("x,r\n0,0\n1,0\n", "line 1"),
            ("x_m,r_m\n0,0\n0,1e-6\n", "line 3"),
            ("x_m,r_m\n0,0\n1,0\n0.5,0\n", "line 4"),
            ("x_m,r_m\n0,0\n1,abc\n", "line 3"),
            (
                "# measured\n  # on track 7\nx_m,r_m\n0,0\n\n1,abc\n",
                "line 6",
            ),
            ("x_m,r_m\n0,0\n1,1e-6,\n", "line 3"),
            ("x_m,r_m\n0,0\n1 0\n", "line 3"),
            ("x_m,r_m\n0,0,0\n1,0\n", "line 2"),
            ("x_m,r_m\n0,0\n", "1 data row"),
            ("", "empty"),
        ];
        for (text, expect) in cases {
            let err = RoughnessProfile::from_csv_str(text, "track7.csv").expect_err(text);
            let msg = err.to_string();
            assert!(
                msg.contains("track7.csv") && msg.contains(expect),
                "{text:?}: {msg}"
            );
        }
        let missing = Path::new("/nonexistent/railmodal/rough.csv");
        let err = RoughnessProfile::from_csv_file(missing).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/railmodal/rough.csv"));
    }

    #[test]
    fn roughness_files_are_read_onto_the_chosen_rails() {
        let dir = tables::test_support::TempDir::new("roughness");
        let path = dir.path().join("rough.csv");
        std::fs::write(&path, "x_m,r_m\n0.0,0.0\n1.0,2e-5\n").unwrap();
        let s = IrregularitySettings {
            roughness: vec![RoughnessSettings {
                csv: path.clone(),
                rails: RailSelection::Left,
            }],
            corrugation: vec![CorrugationSettings::default()],
            ..IrregularitySettings::default()
        };
        let irr = with(s, 2);
        assert!((irr.rail(1, 0.5) - 1e-5).abs() < 1e-18);
        assert_eq!(irr.rail(0, 0.5), 0.0);
        // Corrugation on both rails adds to the left rail's roughness.
        let x = 10.0125;
        assert!((irr.rail(0, x) - 25e-6).abs() < 1e-15);
        assert!((irr.rail(1, x) - irr.rail(0, x)).abs() < 1e-18);
    }

    #[test]
    fn bad_settings_are_refused_with_the_key() {
        let mut cases: Vec<(IrregularitySettings, &str)> = Vec::new();
        let mut s = flat(FlatKind::Fresh, WheelSelection::First);
        s.flat.length_m = Some(1.2);
        cases.push((s, "irregularity.flat.length_m"));
        let mut s = flat(FlatKind::Fresh, WheelSelection::First);
        s.flat.depth_m = Some(1e-3);
        cases.push((s, "irregularity.flat.depth_m"));
        let mut s = flat(FlatKind::Rounded, WheelSelection::First);
        s.flat.depth_m = Some(-1e-3);
        cases.push((s, "irregularity.flat.depth_m"));
        let mut s = flat(FlatKind::Rounded, WheelSelection::First);
        s.flat.length_m = Some(4.0);
        cases.push((s, "irregularity.flat.length_m"));
        cases.push((
            flat(FlatKind::Fresh, WheelSelection::Wheels(vec![3])),
            "irregularity.flat.wheels",
        ));
        cases.push((
            flat(FlatKind::Fresh, WheelSelection::Wheels(vec![1, 1])),
            "irregularity.flat.wheels",
        ));
        let s = IrregularitySettings {
            wheel_radius_m: 0.0,
            ..IrregularitySettings::default()
        };
        cases.push((s, "irregularity.wheel_radius_m"));
        let mut s = IrregularitySettings::default();
        s.out_of_roundness.harmonics = vec![Harmonic {
            order: 0,
            amplitude_m: 1e-5,
            phase_rad: 0.0,
        }];
        cases.push((s, "harmonics[0].order"));
        for (field, c) in [
            (
                "wavelength_m",
                CorrugationSettings {
                    wavelength_m: 0.0,
                    ..CorrugationSettings::default()
                },
            ),
            (
                "amplitude_m",
                CorrugationSettings {
                    amplitude_m: -1e-6,
                    ..CorrugationSettings::default()
                },
            ),
            (
                "to_m",
                CorrugationSettings {
                    to_m: 10.01,
                    ..CorrugationSettings::default()
                },
            ),
        ] {
            let s = IrregularitySettings {
                corrugation: vec![c],
                ..IrregularitySettings::default()
            };
            cases.push((s, field));
        }
        for (s, key) in cases {
            let err = Irregularities::new(&s, 2).expect_err(key);
            assert!(err.to_string().contains(key), "{key}: {err}");
        }
    }

    #[test]
    fn wheel_selection_reads_names_and_lists() {
        let first = WheelSelection::deserialize(StrDeserializer::<DeError>::new("first")).unwrap();
        assert_eq!(first, WheelSelection::First);
        let all = WheelSelection::deserialize(StrDeserializer::<DeError>::new("all")).unwrap();
        assert_eq!(all.resolve(4, "k").unwrap(), [0, 1, 2, 3]);
        let list = SeqDeserializer::<_, DeError>::new(vec![2usize, 3].into_iter());
        let list = WheelSelection::deserialize(list).unwrap();
        assert_eq!(list.resolve(4, "k").unwrap(), [1, 2]);
        assert!(WheelSelection::deserialize(StrDeserializer::<DeError>::new("front")).is_err());
    }
}
