//! Modal truncation: the accuracy criterion (18) and the number of rail modes a model needs
//! (the paper's section 4.3 and Fig. 12).
//!
//! # Criterion (18)
//! The accuracy of an estimated receptance H* against the exact H over [0, f_max] is
//!
//! ```text
//! ε = 100 √( (1/f_max) ∫₀^f_max (|H*| − |H|)² / |H|² df )   (%),
//! ```
//!
//! evaluated here by the trapezoidal rule on the receptances' uniform grid ([`criterion_pct`]).
//!
//! # The study (Fig. 12)
//! For a track of N bays — N + 1 sleepers at the scenario's spacing (0.65 m), the rail from the
//! first to the last sleeper (no overhang), every other property the scenario's — the
//! receptance is taken at the paper's point, 2^−½ of a bay from a sleeper, where no rail mode
//! has a node: in the middle bay, [`study_point`]. The exact receptance is the modal one with
//! `reference_modes` (120) rail modes; the number needed for f_max is the least number of
//! elastic rail modes whose modal receptance meets the tolerance (2 %) on [0, f_max]
//! ([`modes_needed`]).
//!
//! The count is searched by doubling from one mode until the tolerance is met, then by
//! bisection between the last failing and the first passing count, so that about 2 log₂ N_mr
//! decompositions are needed per track rather than N_mr. This finds the least count if the
//! criterion falls with the number of modes, which it does but for small bumps when a mode
//! pair is added; the test `bisection_finds_the_least_count_of_a_full_scan` checks it against
//! a full scan.
//!
//! # The static correction
//! The receptances are the scenario's modal ones ([`crate::frf::receptance`]), so with
//! `track.rail_static_correction` (the default) both the estimate and the reference include
//! the truncated modes' static flexibility, and far fewer modes are needed than in the
//! paper's plain modal study (`rail_static_correction = false`, the paper's Fig. 12;
//! `scripts/reproduce-paper.sh` runs both). The study compares a modal receptance with a
//! modal reference: it says when more modes stop mattering, not how close either is to the
//! beam (for that, the receptance tests against the FE reference).
//!
//! # Availability
//! [`RailModes::new`](crate::track::rail_modes::RailModes::new) provides the modes below and above
//! the Timoshenko critical frequency (the second spectrum), up to
//! [`MAX_ELASTIC_MODES`](crate::track::rail_modes::MAX_ELASTIC_MODES), so a short track's 120-mode
//! reference exists; the reference is limited to 400 modes (`--reference-modes`).

use faer::c64;

use crate::frf::receptance::{mid_bay_point, FrequencyGrid, Frf, ModalTrack};
use crate::track::TrackSettings;
use crate::SimError;

/// Criterion (18) in %: the RMS over the grid of the relative error of |H*| against |H|
/// (trapezoidal rule over the uniform grid of spacing `df_hz` on which both are sampled; the
/// interval is the grid's span, [0, f_max] when the grid starts at 0).
///
/// Errors: different lengths, fewer than two samples, df ≤ 0, or |H| = 0 at a sample.
pub fn criterion_pct(h_est: &[c64], h_exact: &[c64], df_hz: f64) -> Result<f64, SimError> {
    if h_est.len() != h_exact.len() || h_exact.len() < 2 {
        return Err(SimError::invalid(
            "criterion (18)",
            format!(
                "{} estimated and {} exact samples; give two equal-length receptances of at \
                 least 2 frequencies",
                h_est.len(),
                h_exact.len()
            ),
        ));
    }
    if !(df_hz > 0.0 && df_hz.is_finite()) {
        return Err(SimError::invalid(
            "criterion (18)",
            format!("df = {df_hz} Hz; must be positive"),
        ));
    }
    let mut integrand = Vec::with_capacity(h_exact.len());
    for (i, (e, x)) in h_est.iter().zip(h_exact).enumerate() {
        let h = x.norm();
        if !(h > 0.0) {
            return Err(SimError::invalid(
                "criterion (18)",
                format!("the exact receptance is {h} at sample {i}; |H| must be positive"),
            ));
        }
        integrand.push(((e.norm() - h) / h).powi(2));
    }
    let n = integrand.len();
    let sum: f64 = integrand.iter().sum::<f64>() - 0.5 * (integrand[0] + integrand[n - 1]);
    let span = (n - 1) as f64 * df_hz;
    Ok(100.0 * (sum * df_hz / span).sqrt())
}

/// The track of the study with `bays` bays: `bays` + 1 sleepers of `base`, no overhang.
pub fn study_track(base: &TrackSettings, bays: usize) -> TrackSettings {
    TrackSettings {
        sleepers: bays + 1,
        overhang_m: 0.0,
        ..base.clone()
    }
}

/// The paper's response point: 2^−½ of a bay past the sleeper that starts the middle bay
/// ([`mid_bay_point`]).
pub fn study_point(track: &TrackSettings) -> f64 {
    mid_bay_point(track, std::f64::consts::FRAC_1_SQRT_2)
}

/// What [`modes_needed`] computes.
#[derive(Clone, Debug, PartialEq)]
pub struct TruncationSettings {
    /// Numbers of sleeper bays [default: 35, 40, 45, 50: those for which the 120-mode reference
    /// exists below the critical frequency] (`--bays`).
    pub bays: Vec<usize>,
    /// Upper frequencies f_max (Hz) [default: 1000, 2000, 3000, 4000, the paper's Fig. 12]
    /// (`--fmax-hz`).
    pub fmax_hz: Vec<f64>,
    /// Tolerance on criterion (18) (%) [default: 2] (`--tolerance-pct`).
    pub tolerance_pct: f64,
    /// Rail modes of the exact receptance [default: 120] (`--reference-modes`).
    pub reference_modes: usize,
    /// Frequency spacing of the receptances (Hz) [default: 1] (`--df-hz`).
    pub df_hz: f64,
}

impl Default for TruncationSettings {
    fn default() -> Self {
        TruncationSettings {
            bays: vec![35, 40, 45, 50],
            fmax_hz: vec![1000.0, 2000.0, 3000.0, 4000.0],
            tolerance_pct: 2.0,
            reference_modes: 120,
            df_hz: 1.0,
        }
    }
}

impl TruncationSettings {
    /// Check the settings; messages name the CLI flags and the allowed ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.bays.is_empty() || self.bays.iter().any(|&b| !(1..=1999).contains(&b)) {
            return Err(SimError::invalid(
                "--bays",
                format!(
                    "{:?}; give one or more bay counts from 1 to 1999",
                    self.bays
                ),
            ));
        }
        if self.fmax_hz.is_empty() {
            return Err(SimError::invalid(
                "--fmax-hz",
                "empty; give one or more upper frequencies",
            ));
        }
        for &f in &self.fmax_hz {
            FrequencyGrid {
                fmin_hz: 0.0,
                fmax_hz: f,
                df_hz: self.df_hz,
            }
            .validate()?;
        }
        let tol = self.tolerance_pct;
        if !(tol > 0.0 && tol < 100.0) {
            return Err(SimError::invalid(
                "--tolerance-pct",
                format!("{tol}; allowed 0 < tolerance < 100 %"),
            ));
        }
        if !(1..=400).contains(&self.reference_modes) {
            return Err(SimError::invalid(
                "--reference-modes",
                format!("{}; allowed 1 to 400", self.reference_modes),
            ));
        }
        Ok(())
    }

    /// The grid from 0 to the largest f_max.
    fn grid(&self) -> FrequencyGrid {
        FrequencyGrid {
            fmin_hz: 0.0,
            fmax_hz: self.fmax_hz.iter().copied().fold(0.0, f64::max),
            df_hz: self.df_hz,
        }
    }
}

/// One result of the study: a track length and an upper frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct ModesNeeded {
    /// Sleeper bays N.
    pub bays: usize,
    /// Rail length N D_s (m).
    pub rail_length_m: f64,
    /// The response point x (m).
    pub x_m: f64,
    /// Upper frequency f_max (Hz).
    pub fmax_hz: f64,
    /// Elastic rail modes needed (at most the reference's, which meets any tolerance).
    pub modes: usize,
    /// Criterion (18) with that many modes (%).
    pub criterion_pct: f64,
    /// Natural frequency of the highest of those modes (Hz).
    pub top_mode_hz: f64,
}

/// The header of `modes_needed.csv`.
pub const MODES_NEEDED_CSV_HEADER: &str = "bays,rail_length_m,x_m,fmax_hz,rail_modes,criterion_pct";

/// Write `rows` to `path` as CSV with the header [`MODES_NEEDED_CSV_HEADER`].
pub fn write_csv(rows: &[ModesNeeded], path: &std::path::Path) -> Result<(), SimError> {
    use std::io::Write;
    let io = |e| SimError::io("writing", path, e);
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    writeln!(w, "{MODES_NEEDED_CSV_HEADER}").map_err(io)?;
    for r in rows {
        writeln!(
            w,
            "{},{},{},{},{},{}",
            r.bays, r.rail_length_m, r.x_m, r.fmax_hz, r.modes, r.criterion_pct
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Natural frequency (Hz) of elastic rail mode `modes` of `track`.
fn top_mode_hz(track: &TrackSettings, modes: usize) -> Result<f64, SimError> {
    let rail = crate::track::rail_modes::RailModes::new(&track.rail, track.rail_length_m(), modes)?;
    let w = rail.angular_frequencies().last().copied().unwrap_or(0.0);
    Ok(w / (2.0 * std::f64::consts::PI))
}

/// The modal receptance at the study point of `track` with `modes` rail modes on `grid`.
fn study_receptance(
    track: &TrackSettings,
    modes: usize,
    grid: &FrequencyGrid,
) -> Result<Frf, SimError> {
    let pr = ModalTrack::new(track, modes)?
        .decompose()?
        .point_receptance(0, study_point(track))?;
    Ok(pr.sweep(grid))
}

/// Criterion (18) of `est` against `exact` on [0, f_max] (both on the same grid from 0).
fn criterion_up_to(est: &Frf, exact: &Frf, fmax_hz: f64) -> Result<f64, SimError> {
    let df = exact.df_hz();
    let n = ((fmax_hz / df) + 1e-9).floor() as usize + 1;
    criterion_pct(&est.h_m_per_n[..n], &exact.h_m_per_n[..n], df)
}

/// The number of rail modes needed for every bay count and f_max of `settings` (module docs),
/// on tracks like `base`; `tick(done, total)` is called after every modal decomposition
/// (a progress bar; `total` is an estimate). Errors name the limit when the reference cannot
/// be built.
pub fn modes_needed(
    base: &TrackSettings,
    settings: &TruncationSettings,
    mut tick: impl FnMut(usize, usize),
) -> Result<Vec<ModesNeeded>, SimError> {
    settings.validate()?;
    let grid = settings.grid();
    let per_track = 2 * (usize::BITS - settings.reference_modes.leading_zeros()) as usize + 1;
    let total = per_track * settings.bays.len();
    let mut done = 0;
    let mut out = Vec::new();
    for &bays in &settings.bays {
        let track = study_track(base, bays);
        let reference = study_receptance(&track, settings.reference_modes, &grid).map_err(|e| {
            SimError::invalid(
                "--reference-modes",
                format!(
                    "the {}-mode reference for {bays} bays ({:.2} m rail) cannot be built: {e}",
                    settings.reference_modes,
                    track.rail_length_m()
                ),
            )
        })?;
        let mut search = Search::new(&track, &reference, &grid, settings.reference_modes);
        for &fmax in &settings.fmax_hz {
            let (modes, criterion_pct) = search.least(fmax, settings.tolerance_pct, || {
                done += 1;
                tick(done, total.max(done));
            })?;
            out.push(ModesNeeded {
                bays,
                rail_length_m: track.rail_length_m(),
                x_m: study_point(&track),
                fmax_hz: fmax,
                modes,
                criterion_pct,
                top_mode_hz: top_mode_hz(&track, modes)?,
            });
        }
    }
    Ok(out)
}

/// The doubling-and-bisection search of one track, caching every receptance computed.
struct Search<'a> {
    track: &'a TrackSettings,
    reference: &'a Frf,
    grid: &'a FrequencyGrid,
    reference_modes: usize,
    cache: std::collections::BTreeMap<usize, Frf>,
}

impl<'a> Search<'a> {
    fn new(
        track: &'a TrackSettings,
        reference: &'a Frf,
        grid: &'a FrequencyGrid,
        reference_modes: usize,
    ) -> Self {
        Search {
            track,
            reference,
            grid,
            reference_modes,
            cache: Default::default(),
        }
    }

    /// Criterion (18) on [0, fmax] with `modes` rail modes.
    fn criterion(
        &mut self,
        modes: usize,
        fmax: f64,
        tick: &mut impl FnMut(),
    ) -> Result<f64, SimError> {
        if modes == self.reference_modes {
            return Ok(0.0);
        }
        if !self.cache.contains_key(&modes) {
            let frf = study_receptance(self.track, modes, self.grid)?;
            tick();
            self.cache.insert(modes, frf);
        }
        criterion_up_to(&self.cache[&modes], self.reference, fmax)
    }

    /// The least count meeting `tolerance` on [0, fmax], and its criterion (module docs).
    fn least(
        &mut self,
        fmax: f64,
        tolerance: f64,
        mut tick: impl FnMut(),
    ) -> Result<(usize, f64), SimError> {
        let top = self.reference_modes;
        let (mut fail, mut pass) = (0, 1);
        loop {
            let c = self.criterion(pass, fmax, &mut tick)?;
            if c < tolerance {
                break;
            }
            fail = pass;
            pass = (2 * pass).min(top);
        }
        while pass - fail > 1 {
            let mid = (fail + pass) / 2;
            if self.criterion(mid, fmax, &mut tick)? < tolerance {
                pass = mid;
            } else {
                fail = mid;
            }
        }
        Ok((pass, self.criterion(pass, fmax, &mut tick)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(v: f64) -> c64 {
        c64::new(v, 0.0)
    }

    /// Criterion (18) on analytic inputs: a constant relative error r gives 100 r; an error
    /// growing linearly from 0 to r gives 100 r/√3 (trapezoidal rule: exact to O(df²)); phase
    /// does not count; mismatched lengths and |H| = 0 are errors.
    #[test]
    fn criterion_on_analytic_inputs() {
        let n = 3001;
        let exact: Vec<c64> = (0..n).map(|i| c(1e-9 * (1.0 + i as f64 * 1e-3))).collect();
        let constant: Vec<c64> = exact.iter().map(|h| h * 1.03).collect();
        let e = criterion_pct(&constant, &exact, 1.0).unwrap();
        assert!((e - 3.0).abs() < 1e-10, "{e}");
        let linear: Vec<c64> = exact
            .iter()
            .enumerate()
            .map(|(i, h)| h * (1.0 + 0.05 * i as f64 / (n - 1) as f64))
            .collect();
        let e = criterion_pct(&linear, &exact, 1.0).unwrap();
        let want = 5.0 / 3f64.sqrt();
        assert!((e - want).abs() < 1e-5 * want, "{e} vs {want}");
        let rotated: Vec<c64> = exact.iter().map(|h| h * c64::new(0.0, 1.0)).collect();
        assert!(criterion_pct(&rotated, &exact, 1.0).unwrap() < 1e-12);
        assert!(criterion_pct(&exact[..10], &exact, 1.0).is_err());
        let mut zero = exact.clone();
        zero[7] = c(0.0);
        let e = criterion_pct(&exact, &zero, 1.0).unwrap_err().to_string();
        assert!(e.contains("sample 7"), "{e}");
    }

    #[test]
    fn the_study_track_and_point() {
        let t = study_track(&TrackSettings::default(), 3);
        assert_eq!(t.sleepers, 4);
        assert!((t.rail_length_m() - 1.95).abs() < 1e-12);
        let x = study_point(&t);
        assert!((x - (0.65 + 0.65 / 2f64.sqrt())).abs() < 1e-12);
    }

    /// A short track's 120-mode reference is built from the rail's second-spectrum modes
    /// (a 3-bay rail has 10 modes below the critical frequency), and the count found lies
    /// between 1 and the reference.
    #[test]
    fn a_short_track_reference_uses_the_second_spectrum() {
        let base = TrackSettings::default();
        let available = crate::track::rail_modes::elastic_modes_below_critical(
            &base.rail,
            study_track(&base, 3).rail_length_m(),
        )
        .unwrap();
        assert!(available < 120);
        let s = TruncationSettings {
            bays: vec![3],
            fmax_hz: vec![1000.0],
            ..TruncationSettings::default()
        };
        let rows = modes_needed(&base, &s, |_, _| {}).unwrap();
        println!("{rows:?}");
        assert_eq!(rows.len(), 1);
        assert!(rows[0].modes >= 1 && rows[0].modes <= 120, "{:?}", rows[0]);
        assert!(rows[0].criterion_pct < s.tolerance_pct, "{:?}", rows[0]);
    }

    /// The search ends on a transition: the count found meets the tolerance and one mode
    /// fewer does not (35 bays, f_max 1 kHz, 120-mode reference, 5 Hz grid).
    #[test]
    fn the_count_found_passes_and_one_fewer_fails() {
        let base = TrackSettings::default();
        let s = TruncationSettings {
            bays: vec![35],
            fmax_hz: vec![1000.0],
            df_hz: 5.0,
            ..TruncationSettings::default()
        };
        let mut calls = 0;
        let rows = modes_needed(&base, &s, |done, _| calls = done).unwrap();
        let row = &rows[0];
        println!("{row:?} after {calls} decompositions");
        assert!(row.criterion_pct < s.tolerance_pct);
        assert!(calls <= 16, "{calls} decompositions");
        let track = study_track(&base, 35);
        let reference = study_receptance(&track, s.reference_modes, &s.grid()).unwrap();
        let fewer = study_receptance(&track, row.modes - 1, &s.grid()).unwrap();
        let c = criterion_up_to(&fewer, &reference, 1000.0).unwrap();
        assert!(c >= s.tolerance_pct, "{} modes: {c} %", row.modes - 1);
    }

    /// The search against a full upward scan: 35 bays, f_max 1 and 2 kHz, 120-mode
    /// reference, df 2 Hz. Measured: 74 and 92 modes, as the scan.
    #[test]
    #[ignore = "study (100 decompositions): cargo test --release -p sim-core --lib truncation -- --ignored --nocapture"]
    fn bisection_finds_the_least_count_of_a_full_scan() {
        let base = TrackSettings::default();
        let s = TruncationSettings {
            bays: vec![35],
            fmax_hz: vec![1000.0, 2000.0],
            df_hz: 2.0,
            ..TruncationSettings::default()
        };
        let rows = modes_needed(&base, &s, |_, _| {}).unwrap();
        let track = study_track(&base, 35);
        let grid = s.grid();
        let reference = study_receptance(&track, s.reference_modes, &grid).unwrap();
        for row in &rows {
            let mut scan = None;
            for n in 1..=s.reference_modes {
                let est = study_receptance(&track, n, &grid).unwrap();
                let e = criterion_up_to(&est, &reference, row.fmax_hz).unwrap();
                if e < s.tolerance_pct {
                    scan = Some((n, e));
                    break;
                }
            }
            println!("{row:?}; full scan: {scan:?}");
            assert_eq!(Some(row.modes), scan.map(|s| s.0));
            assert!(row.criterion_pct < s.tolerance_pct);
        }
        assert!(
            rows[1].modes > rows[0].modes,
            "a wider band needs more modes"
        );
    }
}
