//! Overlay plots of columns from several CSV files (the `railmodal-plot` tool): e.g. the
//! receptances of the modal and the FE model in one figure, or the contact forces of runs at
//! several speeds.
//!
//! Each input is `FILE` or `FILE=LABEL`; the files need a header row and numeric columns (the
//! `frf.csv` and `history.csv` that railmodal writes). Rows whose x or y is not a number are
//! skipped.

use std::path::{Path, PathBuf};

use crate::{write_figure, Figure, PlotError, Series};

/// One curve to draw: a CSV file and its legend label.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// The CSV file.
    pub path: PathBuf,
    /// Legend text (the file stem unless given).
    pub label: String,
}

impl Input {
    /// Parse `FILE` or `FILE=LABEL`.
    pub fn parse(arg: &str) -> Input {
        match arg.split_once('=') {
            Some((path, label)) => Input {
                path: path.into(),
                label: label.into(),
            },
            None => Input {
                path: arg.into(),
                label: Path::new(arg)
                    .parent()
                    .and_then(|p| p.file_name())
                    .or_else(|| Path::new(arg).file_stem())
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| arg.to_string()),
            },
        }
    }
}

/// What to draw from the inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct Overlay {
    /// x column name.
    pub x: String,
    /// y column name.
    pub y: String,
    /// Keep rows with x in this range (inclusive) only.
    pub x_range: Option<(f64, f64)>,
    /// Multiply x by this before drawing (e.g. 1e3 for milliseconds).
    pub x_scale: f64,
    /// Multiply y by this before drawing (e.g. 1e-3 for kN).
    pub y_scale: f64,
    /// Title, axis labels, log y: as in [`Figure`].
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Logarithmic y axis.
    pub log_y: bool,
}

/// Read columns `x` and `y` of the CSV text `text` (named `source` in errors). Fields are
/// trimmed and blank lines skipped; a row whose x or y is missing or not a number is skipped.
pub fn read_columns(
    text: &str,
    source: &str,
    x: &str,
    y: &str,
) -> Result<(Vec<f64>, Vec<f64>), PlotError> {
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let at = |e: csv::Error| {
        let line = e.position().map_or(0, csv::Position::line);
        PlotError::invalid(source, format!("line {line}: {e}"))
    };
    let header = reader.headers().map_err(at)?.clone();
    if header.is_empty() {
        return Err(PlotError::invalid(
            source,
            "empty file: a header row is needed",
        ));
    }
    let find = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            PlotError::invalid(
                source,
                format!(
                    "no column '{name}'; the columns are {}",
                    header.iter().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    };
    let (ix, iy) = (find(x)?, find(y)?);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for record in reader.records() {
        let cells = record.map_err(at)?;
        let get = |i: usize| cells.get(i).and_then(|c| c.parse::<f64>().ok());
        if let (Some(a), Some(b)) = (get(ix), get(iy)) {
            xs.push(a);
            ys.push(b);
        }
    }
    Ok((xs, ys))
}

/// Draw the overlay of `inputs` into `dir/stem.svg` and `.png`; returns the files.
pub fn draw(
    overlay: &Overlay,
    inputs: &[Input],
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut series = Vec::new();
    for input in inputs {
        let text = std::fs::read_to_string(&input.path)
            .map_err(|e| PlotError::io("reading", &input.path, e))?;
        let source = input.path.display().to_string();
        let (x, y) = read_columns(&text, &source, &overlay.x, &overlay.y)?;
        let keep = |v: &f64| overlay.x_range.is_none_or(|(a, b)| *v >= a && *v <= b);
        let (x, y): (Vec<f64>, Vec<f64>) = x
            .iter()
            .zip(&y)
            .filter(|(a, _)| keep(a))
            .map(|(a, b)| (a * overlay.x_scale, b * overlay.y_scale))
            .unzip();
        if x.is_empty() {
            return Err(PlotError::invalid(
                &source,
                "no numeric rows (in the x range): nothing to draw",
            ));
        }
        series.push(Series::line(&input.label, x, y));
    }
    let fig = Figure {
        title: overlay.title.clone(),
        x_label: overlay.x_label.clone(),
        y_label: overlay.y_label.clone(),
        series,
        log_y: overlay.log_y,
    };
    write_figure(&fig, dir, stem)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::assert_svg_and_png;
    use tables::test_support::TempDir;

    #[test]
    fn columns_are_read_by_name_and_bad_rows_skipped() {
        let text = "f_hz,re,abs_m_per_n\n0,1,2\n1,x,3\n2,5,NaN\n";
        let (x, y) = read_columns(text, "t.csv", "f_hz", "abs_m_per_n").unwrap();
        assert_eq!(x, vec![0.0, 1.0, 2.0]);
        assert_eq!(y[..2], [2.0, 3.0]);
        assert!(y[2].is_nan());
        let err = read_columns(text, "t.csv", "f_hz", "nope")
            .unwrap_err()
            .to_string();
        assert!(err.contains("nope") && err.contains("abs_m_per_n"), "{err}");
        let err = read_columns("", "t.csv", "f_hz", "re")
            .unwrap_err()
            .to_string();
        assert!(err.contains("t.csv") && err.contains("header"), "{err}");
    }

    /// A short row (missing the y column) and a blank line are skipped, like a non-numeric
    /// cell; trimmed cells are read.
    #[test]
    fn short_and_blank_rows_are_skipped() {
        let text = "t_s, force_n\n0, 10\n1\n\n2 ,30\n";
        let (x, y) = read_columns(text, "t.csv", "t_s", "force_n").unwrap();
        assert_eq!(x, [0.0, 2.0]);
        assert_eq!(y, [10.0, 30.0]);
    }

    #[test]
    fn two_files_are_drawn_in_one_figure() {
        let dir = TempDir::new("overlay");
        let a = dir.path().join("a.csv");
        let b = dir.path().join("b.csv");
        std::fs::write(&a, "t_s,force_n_1\n0,1\n1,2\n2,1.5\n").unwrap();
        std::fs::write(&b, "t_s,force_n_1\n0,2\n1,1\n2,3\n").unwrap();
        let overlay = Overlay {
            x: "t_s".into(),
            y: "force_n_1".into(),
            x_range: Some((0.0, 1.5)),
            x_scale: 1e3,
            y_scale: 1e-3,
            title: "two runs".into(),
            x_label: "t [ms]".into(),
            y_label: "F [kN]".into(),
            log_y: false,
        };
        let inputs = [
            Input::parse(a.to_str().unwrap()),
            Input::parse(&format!("{}=second", b.display())),
        ];
        assert_eq!(inputs[1].label, "second");
        let files = draw(&overlay, &inputs, dir.path(), "fig").unwrap();
        assert_svg_and_png(&files);
    }
}
