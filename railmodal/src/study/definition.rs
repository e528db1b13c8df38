//! The study file (TOML): a base scenario and the lists whose product is the grid of runs
//! (`railmodal study --example` prints a commented one, [`EXAMPLE_TOML`]).
//!
//! Every key has a default; unknown keys are errors that name the key and the line. A grid
//! list left out holds the base scenario's value alone.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use sim_core::contact::irregularity::{PAPER_FRESH_FLAT_LENGTH_M, PAPER_ROUNDED_FLAT_LENGTH_M};
use sim_core::run::scenario::{Scenario, TrackModel};
use sim_core::vehicle::VehicleKind;

use crate::StudyError;
use tables::FlatKind;

/// The commented example study (`railmodal study --example`): the benchmark issue's 5 speeds
/// x 4 strike positions x 3 flats.
pub const EXAMPLE_TOML: &str = include_str!("example.toml");

/// Largest number of runs in one study.
pub const MAX_RUNS: usize = 1_000_000;

/// A study file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// The base scenario, a `railmodal simulate` scenario file, relative to the study file
    /// [default: the built-in benchmark].
    pub base: Option<PathBuf>,
    /// `[grid]`: the lists whose product is the study.
    #[serde(default)]
    pub grid: Grid,
    /// `[run]`: where each run starts and stops around its strike.
    #[serde(default)]
    pub run: RunWindow,
    /// `[output]`.
    #[serde(default)]
    pub output: StudyOutput,
    /// `[tables]`: the contact tables built on demand.
    #[serde(default)]
    pub tables: TablePlan,
}

/// `[grid]`: each list is one dimension of the study; a list left out holds the base
/// scenario's value alone.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Vehicle speeds (km/h).
    pub speed_kmh: Option<Vec<f64>>,
    /// The flats (`[[grid.flat]]`), each a kind with lists of lengths and depths.
    pub flat: Option<Vec<FlatEntry>>,
    /// Where the flat strikes, as a fraction of the sleeper bay: 0 over a sleeper, 0.5
    /// mid-bay [default: 0].
    pub strike_phase: Option<Vec<f64>>,
    /// Wheel radii R (m).
    pub wheel_radius_m: Option<Vec<f64>>,
    /// Vehicles: `wheelset`, `bogie` or `car`.
    pub vehicle: Option<Vec<String>>,
    /// Contact laws: `hertz`, `table` (built on demand for each flat) or a table's path.
    pub contact: Option<Vec<String>>,
    /// Track models: `modal` or `fe`.
    pub model: Option<Vec<String>>,
}

/// One `[[grid.flat]]` entry: a kind and the lengths and depths whose product it stands for.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlatEntry {
    /// `none`, `fresh` or `rounded`.
    pub kind: String,
    /// Lengths (m) [default: the kind's, 0.0927 fresh, 0.15 rounded].
    pub length_m: Option<Vec<f64>>,
    /// Depths (m), rounded flats only [default: the depth of the paper's 92.7 mm fresh flat
    /// on the wheel, 2.15 mm for R = 0.5 m].
    pub depth_m: Option<Vec<f64>>,
}

/// `[run]`: each run starts `run_in_m` before the flat's strike and stops `run_out_m` after
/// it (the flat wheel's centre; the strike is where the flat's centre faces the rail).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunWindow {
    /// Run-in before the strike (m) [default: 5 m or 0.15 s of travel, whichever is longer:
    /// the static start has settled by then, [`super::placement`]]. The wheel is round over
    /// it: the flat strikes from half a circumference before the strike on.
    pub run_in_m: Option<f64>,
    /// Run-out after the strike (m) [default: πR, the end of the impact's window].
    pub run_out_m: Option<f64>,
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StudyOutput {
    /// Keep each run's history, summary and plots in `DIR/runs/run-NNNN` [default: false].
    pub keep_histories: bool,
    /// Write the study's plots into `DIR/plots` [default: true].
    pub plots: bool,
}

impl Default for StudyOutput {
    fn default() -> Self {
        StudyOutput {
            keep_histories: false,
            plots: true,
        }
    }
}

/// `[tables]`: the plan of the contact tables built for `contact = "table"` runs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TablePlan {
    /// Wheel angles `MIN:STEP:MAX` (deg) [default: the paper preset's, -10:0.1:10].
    pub angles_deg: Option<String>,
    /// Loads (N) [default: the paper preset's, 10 to 250 kN by 10 kN].
    pub loads_n: Option<Vec<f64>>,
    /// The cache folder, relative to the study file [default: DIR/tables].
    pub dir: Option<PathBuf>,
}

/// One run of the study: its grid values, defaults resolved and names parsed (a
/// `results.csv` row's first columns).
///
/// In a checkpoint (and the study's hash) the kinds are spelled in words, as the study file
/// spells them ([`RunPointWords`]), so that checkpoints of earlier versions still resume.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "RunPointWords", try_from = "RunPointWords")]
pub struct RunPoint {
    /// Speed (km/h).
    pub speed_kmh: f64,
    /// The flat's kind.
    pub flat_kind: FlatKind,
    /// Flat length L (m); None without a flat.
    pub flat_length_m: Option<f64>,
    /// Flat depth d (m) (a fresh flat's sagitta); None without a flat.
    pub flat_depth_m: Option<f64>,
    /// Strike position as a fraction of the bay; None without a flat.
    pub strike_phase: Option<f64>,
    /// Wheel radius R (m).
    pub wheel_radius_m: f64,
    /// The vehicle.
    pub vehicle: VehicleKind,
    /// The contact law.
    pub contact: StudyContact,
    /// The track model.
    pub model: TrackModel,
    /// The index of the `[[grid.flat]]` entry it came from (0-based), for the plots' groups.
    pub flat_entry: usize,
}

/// The contact law of a run (`grid.contact`): `hertz`, `table` (the table the study builds for
/// the run's wheel and flat) or the path of a table file.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum StudyContact {
    /// Hertz, eq. (8).
    Hertz,
    /// The table the study builds (or finds in its cache) for the run's wheel and flat.
    Built,
    /// A table file, relative paths resolved against the study file's folder.
    File(PathBuf),
}

impl StudyContact {
    /// The law a `grid.contact` word names: `hertz`, `table`, else a table's path.
    pub fn from_word(word: &str) -> Self {
        match word {
            "hertz" => StudyContact::Hertz,
            "table" => StudyContact::Built,
            path => StudyContact::File(PathBuf::from(path)),
        }
    }
}

impl std::fmt::Display for StudyContact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StudyContact::Hertz => f.write_str("hertz"),
            StudyContact::Built => f.write_str("table"),
            StudyContact::File(path) => write!(f, "{}", path.display()),
        }
    }
}

/// A [`RunPoint`] as checkpoints store it: the kinds as the study file's words.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunPointWords {
    speed_kmh: f64,
    flat_kind: String,
    flat_length_m: Option<f64>,
    flat_depth_m: Option<f64>,
    strike_phase: Option<f64>,
    wheel_radius_m: f64,
    vehicle: String,
    contact: String,
    model: String,
    flat_entry: usize,
}

impl From<RunPoint> for RunPointWords {
    fn from(p: RunPoint) -> Self {
        RunPointWords {
            speed_kmh: p.speed_kmh,
            flat_kind: p.flat_kind.name().to_string(),
            flat_length_m: p.flat_length_m,
            flat_depth_m: p.flat_depth_m,
            strike_phase: p.strike_phase,
            wheel_radius_m: p.wheel_radius_m,
            vehicle: p.vehicle.name().to_string(),
            contact: p.contact.to_string(),
            model: p.model.to_string(),
            flat_entry: p.flat_entry,
        }
    }
}

impl TryFrom<RunPointWords> for RunPoint {
    type Error = String;

    fn try_from(w: RunPointWords) -> Result<Self, String> {
        let unknown = |what: &str, word: &str| format!("unknown {what} {word:?}");
        Ok(RunPoint {
            speed_kmh: w.speed_kmh,
            flat_kind: flat_kind(&w.flat_kind).ok_or_else(|| unknown("flat", &w.flat_kind))?,
            flat_length_m: w.flat_length_m,
            flat_depth_m: w.flat_depth_m,
            strike_phase: w.strike_phase,
            wheel_radius_m: w.wheel_radius_m,
            vehicle: vehicle_kind(&w.vehicle).ok_or_else(|| unknown("vehicle", &w.vehicle))?,
            contact: StudyContact::from_word(&w.contact),
            model: track_model(&w.model).ok_or_else(|| unknown("model", &w.model))?,
            flat_entry: w.flat_entry,
        })
    }
}

/// A study file read and checked, with its base scenario.
#[derive(Clone, Debug)]
pub struct Study {
    /// The file as read.
    pub file: StudyFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// The base scenario.
    pub base: Scenario,
}

impl Study {
    /// Read and parse a study file and its base scenario.
    pub fn from_file(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError::io("reading", path, e))?;
        Self::from_toml(&text, path)
    }

    /// Parse study TOML; `path` names it in errors and anchors its relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, StudyError> {
        let mut file: StudyFile = toml::from_str(text).map_err(|e| StudyError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let base = match &file.base {
            Some(b) => Scenario::from_file(&dir.join(b))?,
            None => Scenario::benchmark(),
        };
        if let Some(d) = &mut file.tables.dir {
            if d.is_relative() {
                *d = dir.join(&*d);
            }
        }
        if let Some(list) = &mut file.grid.contact {
            for c in list.iter_mut() {
                if c != "hertz" && c != "table" && Path::new(c).is_relative() {
                    *c = dir.join(&*c).to_string_lossy().into_owned();
                }
            }
        }
        let study = Study {
            file,
            path: path.to_path_buf(),
            base,
        };
        study.check_lists()?;
        Ok(study)
    }

    fn invalid(&self, key: impl Into<String>, detail: impl Into<String>) -> StudyError {
        StudyError::Invalid {
            path: self.path.clone(),
            key: key.into(),
            detail: detail.into(),
        }
    }

    /// Check each grid value against its allowed range, naming the key.
    fn check_lists(&self) -> Result<(), StudyError> {
        let g = &self.file.grid;
        let nonempty = |key: &str, len: Option<usize>| match len {
            Some(0) => Err(self.invalid(
                key,
                "an empty list; give at least one value or leave the key out",
            )),
            _ => Ok(()),
        };
        nonempty("grid.speed_kmh", g.speed_kmh.as_ref().map(Vec::len))?;
        nonempty("grid.flat", g.flat.as_ref().map(Vec::len))?;
        nonempty("grid.strike_phase", g.strike_phase.as_ref().map(Vec::len))?;
        nonempty(
            "grid.wheel_radius_m",
            g.wheel_radius_m.as_ref().map(Vec::len),
        )?;
        nonempty("grid.vehicle", g.vehicle.as_ref().map(Vec::len))?;
        nonempty("grid.contact", g.contact.as_ref().map(Vec::len))?;
        nonempty("grid.model", g.model.as_ref().map(Vec::len))?;
        for (i, &v) in g.speed_kmh.iter().flatten().enumerate() {
            if !(v > 0.0 && v <= 500.0) {
                return Err(self.invalid(
                    format!("grid.speed_kmh[{i}]"),
                    format!("{v}; allowed 0 < V <= 500 km/h"),
                ));
            }
        }
        for (i, &p) in g.strike_phase.iter().flatten().enumerate() {
            if !(0.0..1.0).contains(&p) {
                return Err(self.invalid(
                    format!("grid.strike_phase[{i}]"),
                    format!("{p}; allowed 0 <= phase < 1 (0 over a sleeper, 0.5 mid-bay)"),
                ));
            }
        }
        for (i, &r) in g.wheel_radius_m.iter().flatten().enumerate() {
            if !(r > 0.05 && r <= 2.0) {
                return Err(self.invalid(
                    format!("grid.wheel_radius_m[{i}]"),
                    format!("{r} m; allowed 0.05 < R <= 2 m"),
                ));
            }
        }
        for (i, v) in g.vehicle.iter().flatten().enumerate() {
            vehicle_kind(v).ok_or_else(|| {
                self.invalid(
                    format!("grid.vehicle[{i}]"),
                    format!("{v:?}; allowed \"wheelset\", \"bogie\" or \"car\""),
                )
            })?;
        }
        for (i, m) in g.model.iter().flatten().enumerate() {
            track_model(m).ok_or_else(|| {
                self.invalid(
                    format!("grid.model[{i}]"),
                    format!("{m:?}; allowed \"modal\" or \"fe\""),
                )
            })?;
        }
        for (i, c) in g.contact.iter().flatten().enumerate() {
            if c.is_empty() {
                return Err(self.invalid(
                    format!("grid.contact[{i}]"),
                    "empty; allowed \"hertz\", \"table\" or the path of a contact table",
                ));
            }
        }
        for (i, f) in g.flat.iter().flatten().enumerate() {
            self.check_flat(i, f)?;
        }
        self.check_window()?;
        let n = self.points()?.len();
        if n > MAX_RUNS {
            return Err(self.invalid(
                "grid",
                format!("{n} runs; at most {MAX_RUNS} in one study (split it into several)"),
            ));
        }
        Ok(())
    }

    fn check_flat(&self, i: usize, f: &FlatEntry) -> Result<(), StudyError> {
        let key = |k: &str| format!("grid.flat[{i}].{k}");
        let kind = flat_kind(&f.kind).ok_or_else(|| {
            self.invalid(
                key("kind"),
                format!("{:?}; allowed \"none\", \"fresh\" or \"rounded\"", f.kind),
            )
        })?;
        if f.length_m.as_ref().is_some_and(Vec::is_empty) {
            return Err(self.invalid(
                key("length_m"),
                "an empty list; leave the key out for the kind's default",
            ));
        }
        if f.depth_m.as_ref().is_some_and(Vec::is_empty) {
            return Err(self.invalid(
                key("depth_m"),
                "an empty list; leave the key out for the default",
            ));
        }
        match kind {
            FlatKind::None if f.length_m.is_some() || f.depth_m.is_some() => Err(self.invalid(
                key("length_m"),
                "given for kind = \"none\"; a round wheel has no flat dimensions",
            )),
            FlatKind::Fresh if f.depth_m.is_some() => Err(self.invalid(
                key("depth_m"),
                "given for a fresh flat; its depth follows from its length (give kind = \"rounded\" for a depth of your own)",
            )),
            _ => {
                for (j, &l) in f.length_m.iter().flatten().enumerate() {
                    if !(l > 0.0 && l < 1.0) {
                        return Err(self.invalid(
                            format!("grid.flat[{i}].length_m[{j}]"),
                            format!("{l} m; allowed 0 < L < 1 m"),
                        ));
                    }
                }
                for (j, &d) in f.depth_m.iter().flatten().enumerate() {
                    if !(d > 0.0 && d < 0.05) {
                        return Err(self.invalid(
                            format!("grid.flat[{i}].depth_m[{j}]"),
                            format!("{d} m; allowed 0 < d < 0.05 m"),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    fn check_window(&self) -> Result<(), StudyError> {
        let w = &self.file.run;
        for (key, v) in [("run.run_in_m", w.run_in_m), ("run.run_out_m", w.run_out_m)] {
            if let Some(v) = v {
                if !(v > 0.0 && v.is_finite()) {
                    return Err(self.invalid(key, format!("{v} m; must be positive")));
                }
            }
        }
        Ok(())
    }

    /// The runs, in their order (the grid's lists nested speed innermost, then strike phase,
    /// flat, wheel radius, vehicle, contact and model outermost).
    pub fn points(&self) -> Result<Vec<RunPoint>, StudyError> {
        let g = &self.file.grid;
        let b = &self.base;
        let speeds = g.speed_kmh.clone().unwrap_or_else(|| vec![b.run.speed_kmh]);
        let phases = g.strike_phase.clone().unwrap_or_else(|| vec![0.0]);
        let radii = g
            .wheel_radius_m
            .clone()
            .unwrap_or_else(|| vec![b.irregularity.wheel_radius_m]);
        let vehicles = parsed(&g.vehicle, vehicle_kind, b.vehicle.kind);
        let models = parsed(&g.model, track_model, b.run.model);
        let contacts: Vec<StudyContact> = match &g.contact {
            Some(list) => list.iter().map(|c| StudyContact::from_word(c)).collect(),
            None => vec![StudyContact::from_word(&b.contact.model.to_string())],
        };
        let flats = match &g.flat {
            Some(list) => list.clone(),
            None => vec![self.base_flat()],
        };
        let mut points = Vec::new();
        for model in &models {
            for contact in &contacts {
                for vehicle in &vehicles {
                    for &r in &radii {
                        for (e, entry) in flats.iter().enumerate() {
                            for (length, depth) in self.flat_dimensions(entry, r)? {
                                let phases: Vec<Option<f64>> = if entry.kind == "none" {
                                    vec![None]
                                } else {
                                    phases.iter().map(|&p| Some(p)).collect()
                                };
                                for &phase in &phases {
                                    for &v in &speeds {
                                        points.push(RunPoint {
                                            speed_kmh: v,
                                            flat_kind: flat_kind(&entry.kind)
                                                .unwrap_or(FlatKind::None),
                                            flat_length_m: length,
                                            flat_depth_m: depth,
                                            strike_phase: phase,
                                            wheel_radius_m: r,
                                            vehicle: *vehicle,
                                            contact: contact.clone(),
                                            model: *model,
                                            flat_entry: e,
                                        });
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(points)
    }

    /// The base scenario's flat as a grid entry.
    fn base_flat(&self) -> FlatEntry {
        let f = &self.base.irregularity.flat;
        FlatEntry {
            kind: f.kind.name().to_string(),
            length_m: f.length_m.map(|l| vec![l]),
            depth_m: f.depth_m.map(|d| vec![d]),
        }
    }

    /// The (length, depth) pairs of `entry` on a wheel of radius `r`, defaults resolved.
    fn flat_dimensions(
        &self,
        entry: &FlatEntry,
        r: f64,
    ) -> Result<Vec<FlatDimensions>, StudyError> {
        let kind = flat_kind(&entry.kind).unwrap_or(FlatKind::None);
        let default_length = match kind {
            FlatKind::None => return Ok(vec![(None, None)]),
            FlatKind::Fresh => PAPER_FRESH_FLAT_LENGTH_M,
            FlatKind::Rounded => PAPER_ROUNDED_FLAT_LENGTH_M,
        };
        let lengths = entry
            .length_m
            .clone()
            .unwrap_or_else(|| vec![default_length]);
        let mut out = Vec::new();
        for &l in &lengths {
            let depths: Vec<Option<f64>> = match (kind, &entry.depth_m) {
                (FlatKind::Rounded, Some(d)) => d.iter().map(|&d| Some(d)).collect(),
                _ => vec![None],
            };
            for d in depths {
                let settings = sim_core::contact::irregularity::WheelFlatSettings {
                    kind,
                    length_m: Some(l),
                    depth_m: d,
                    ..Default::default()
                };
                let (_, depth) = settings.dimensions(r)?.unwrap_or((l, 0.0));
                out.push((Some(l), Some(depth)));
            }
        }
        Ok(out)
    }

    /// The folder of the study file (relative paths of the study are resolved against it).
    pub fn folder(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

/// A grid list of names parsed by `parse`, or the base's value alone. The names were checked
/// by [`Study::check_lists`]; an unknown one would stand for the base's value.
fn parsed<T: Copy>(list: &Option<Vec<String>>, parse: fn(&str) -> Option<T>, base: T) -> Vec<T> {
    match list {
        Some(list) => list.iter().map(|w| parse(w).unwrap_or(base)).collect(),
        None => vec![base],
    }
}

/// A flat's length and depth (m), None without a flat.
type FlatDimensions = (Option<f64>, Option<f64>);

/// The vehicle kind named `name`.
pub fn vehicle_kind(name: &str) -> Option<VehicleKind> {
    clap::ValueEnum::from_str(name, false).ok()
}

/// The flat kind named `name`.
pub fn flat_kind(name: &str) -> Option<FlatKind> {
    FlatKind::from_name(name)
}

/// The track model named `name`.
pub fn track_model(name: &str) -> Option<TrackModel> {
    clap::ValueEnum::from_str(name, false).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Study, StudyError> {
        Study::from_toml(text, Path::new("study.toml"))
    }

    #[test]
    fn the_example_parses_into_the_benchmark_grid_of_60_runs() {
        let s = parse(EXAMPLE_TOML).unwrap();
        let p = s.points().unwrap();
        assert_eq!(p.len(), 60);
        assert_eq!(p[0].speed_kmh, 40.0);
        assert_eq!(p[1].speed_kmh, 60.0, "speed innermost");
        assert_eq!(p[5].strike_phase, Some(0.25), "then the strike position");
    }

    #[test]
    fn an_empty_file_is_the_base_scenario_alone() {
        let s = parse("").unwrap();
        let p = s.points().unwrap();
        assert_eq!(p.len(), 1);
        let b = Scenario::benchmark();
        assert_eq!(p[0].speed_kmh, b.run.speed_kmh);
        assert_eq!(p[0].flat_kind, FlatKind::Rounded);
        assert_eq!(p[0].flat_length_m, Some(0.15));
        assert_eq!(p[0].flat_depth_m, Some(2.15e-3));
    }

    #[test]
    fn a_fresh_flat_gets_its_sagitta_and_no_flat_gets_one_run_per_speed() {
        let s = parse(
            "[grid]\nspeed_kmh = [50, 100]\nstrike_phase = [0.0, 0.5]\n\
             [[grid.flat]]\nkind = \"fresh\"\nlength_m = [0.0927]\n\
             [[grid.flat]]\nkind = \"none\"\n",
        )
        .unwrap();
        let p = s.points().unwrap();
        assert_eq!(p.len(), 2 * 2 + 2);
        let d = p[0].flat_depth_m.unwrap();
        assert!((d - tables::model::fresh_flat_depth(0.5, 0.0927)).abs() < 1e-15);
        assert!(p[4].strike_phase.is_none() && p[4].flat_length_m.is_none());
    }

    #[test]
    fn bad_values_name_the_key_and_the_allowed_range() {
        for (text, key, allowed) in [
            (
                "[grid]\nspeed_kmh = [50, 0]",
                "grid.speed_kmh[1]",
                "0 < V <= 500",
            ),
            (
                "[grid]\nstrike_phase = [1.0]",
                "grid.strike_phase[0]",
                "0 <= phase < 1",
            ),
            ("[grid]\nspeed_kmh = []", "grid.speed_kmh", "empty list"),
            (
                "[grid]\nvehicle = [\"tram\"]",
                "grid.vehicle[0]",
                "\"wheelset\", \"bogie\" or \"car\"",
            ),
            (
                "[grid]\nmodel = [\"fem\"]",
                "grid.model[0]",
                "\"modal\" or \"fe\"",
            ),
            (
                "[grid]\nwheel_radius_m = [5.0]",
                "grid.wheel_radius_m[0]",
                "0.05 < R <= 2",
            ),
            (
                "[[grid.flat]]\nkind = \"square\"",
                "grid.flat[0].kind",
                "\"none\", \"fresh\" or \"rounded\"",
            ),
            (
                "[[grid.flat]]\nkind = \"fresh\"\ndepth_m = [1e-3]",
                "grid.flat[0].depth_m",
                "follows from its length",
            ),
            (
                "[[grid.flat]]\nkind = \"rounded\"\nlength_m = [0.1, -1]",
                "grid.flat[0].length_m[1]",
                "0 < L < 1",
            ),
            ("[run]\nrun_in_m = -1", "run.run_in_m", "positive"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(allowed), "{text}: {e}");
        }
        let e = parse("[grid]\nspeeds = [1]").unwrap_err().to_string();
        assert!(e.contains("speeds") && e.contains("unknown field"), "{e}");
    }
}
