//! Small line plots written both as SVG and as PNG, shared by the railmodal tools
//! (`contact-precompute report`, `railmodal simulate`), and the `railmodal-plot` tool that
//! overlays columns of several CSV files ([`overlay`]).
//!
//! A [`Figure`] is a title, two axis labels and a list of [`Series`] (solid lines, dashed
//! lines or points). [`write_figure`] draws it twice with the same layout: `DIR/STEM.svg`
//! (vector, for documents) and `DIR/STEM.png` ([`WIDTH_PX`] x [`HEIGHT_PX`], for a quick
//! look). The legend sits in a strip to the right of the plot so it never hides data.
//!
//! Ranges are chosen automatically from the finite values of all series, with a little
//! padding; non-finite values (NaN, +-inf) are skipped and break a line into pieces; a
//! constant series gets a small range around its value. With [`Figure::log_y`] the y axis is
//! logarithmic and values <= 0 are skipped as well; [`write_figure_log_x`] makes the x axis
//! logarithmic too (log-log with [`Figure::log_y`]).
//!
//! A title may have more lines, separated by `\n`: the first is the title, the others a
//! smaller subtitle (e.g. the geometry a plot is for).
//!
//! [`colour_map::write_colour_map`] draws a field on a grid of cells (a contact pressure)
//! as a colour map with a colour bar and the outline of where the field is positive.
//!
//! Text in PNGs is drawn with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, Bitstream Vera licence in `assets/DejaVuSans-LICENSE.txt`), so
//! no system font library is needed.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod colour_map;
pub mod overlay;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::{Circle, DashedPathElement, PathElement, Text};
use plotters::prelude::{
    BitMapBackend, ChartBuilder, DashedLineSeries, DrawingArea, DrawingAreaErrorKind,
    DrawingBackend, IntoDrawingArea, LineSeries, SVGBackend,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    register_font, Color, FontStyle, IntoFont, RGBColor, ShapeStyle, TextStyle, WHITE,
};

/// Width of the PNG (and of the SVG's canvas), in pixels.
pub const WIDTH_PX: u32 = 1000;
/// Height of the PNG (and of the SVG's canvas), in pixels.
pub const HEIGHT_PX: u32 = 700;

/// Width of the legend strip on the right, in pixels.
const LEGEND_WIDTH_PX: u32 = 240;
/// What can go wrong when writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A series or the font is unusable.
    #[error("invalid {what}: {detail}")]
    Invalid {
        /// The series or item at fault.
        what: String,
        /// What was wrong.
        detail: String,
    },
    /// A file or directory could not be written.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done ("writing", "creating").
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

impl PlotError {
    fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        PlotError::Invalid {
            what: what.into(),
            detail: detail.into(),
        }
    }

    fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        PlotError::Io {
            action,
            path: path.into(),
            source,
        }
    }
}

/// Font family every text of a figure uses (registered by [`ensure_font`]).
const FONT: &str = "sans-serif";
/// The embedded font (DejaVu Sans, see the module docs).
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// Line width of the series, in pixels.
const STROKE_PX: u32 = 2;
/// Font size of a title's caption lines (px).
const CAPTION_FONT_PX: u32 = 16;
/// Radius of a point marker, in pixels.
const POINT_RADIUS_PX: u32 = 4;
/// Dash length and gap of dashed lines, in pixels.
const DASH_PX: (u32, u32) = (8, 5);
/// Padding added on each side of the data range, as a fraction of the range.
const PAD_FRACTION: f64 = 0.05;

/// Series colours (Okabe–Ito palette without its yellow, which is unreadable on white), used
/// in turn by series that do not set [`Series::color`].
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A solid line through the points, in order.
    Line,
    /// A dashed line through the points, in order (reference curves: Hertz, rigid).
    Dashed,
    /// One filled marker per point, not joined.
    Points,
}

/// One curve of a [`Figure`]: `(x[i], y[i])` pairs, in the units of the figure's axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values, as many as `x`.
    pub y: Vec<f64>,
    /// Line, dashed line or points.
    pub style: SeriesStyle,
    /// Colour as RGB; `None` picks the next colour of the built-in palette.
    pub color: Option<[u8; 3]>,
}

impl Series {
    /// A series with the given style and a palette colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: SeriesStyle) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style,
            color: None,
        }
    }

    /// A solid line.
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, SeriesStyle::Line)
    }

    /// A dashed line.
    pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, SeriesStyle::Dashed)
    }

    /// Unjoined markers.
    pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, SeriesStyle::Points)
    }

    /// The same series drawn in the colour `rgb`.
    pub fn with_color(mut self, rgb: [u8; 3]) -> Self {
        self.color = Some(rgb);
        self
    }
}

/// A line plot: what [`write_figure`] draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Title above the plot. Lines after the first are a caption, drawn smaller under it
    /// (what the figure belongs to: geometry, load case, model).
    pub title: String,
    /// x-axis label, with its unit, e.g. `wheel angle α [deg]`.
    pub x_label: String,
    /// y-axis label, with its unit.
    pub y_label: String,
    /// The curves, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Logarithmic y axis (values <= 0 are not drawn).
    pub log_y: bool,
}

/// Draw `fig` into `dir/stem.svg` and `dir/stem.png` (creating `dir` if needed) and return
/// the two paths, SVG first.
///
/// Errors: [`PlotError::Io`] when a file or the directory cannot be written;
/// [`PlotError::Invalid`] when a series has different numbers of x and y values or the
/// plotting library fails for another reason.
pub fn write_figure(fig: &Figure, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, PlotError> {
    write_figure_scaled(fig, false, dir, stem)
}

/// [`write_figure`] with a logarithmic x axis (values <= 0 are not drawn); with
/// [`Figure::log_y`] the plot is log-log, where a power law y = k x^g is a straight line.
pub fn write_figure_log_x(fig: &Figure, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, PlotError> {
    write_figure_scaled(fig, true, dir, stem)
}

fn write_figure_scaled(
    fig: &Figure,
    log_x: bool,
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError::io("creating", dir, e))?;
    let svg_path = dir.join(format!("{stem}.svg"));
    let svg = render_svg_scaled(fig, log_x)?;
    std::fs::write(&svg_path, svg).map_err(|e| PlotError::io("writing", &svg_path, e))?;
    let png_path = dir.join(format!("{stem}.png"));
    write_png(fig, log_x, &png_path)?;
    Ok(vec![svg_path, png_path])
}

/// Draw `fig` as an SVG document ([`WIDTH_PX`] x [`HEIGHT_PX`]) and return its text.
///
/// Errors as for [`write_figure`], except that nothing is written.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    render_svg_scaled(fig, false)
}

fn render_svg_scaled(fig: &Figure, log_x: bool) -> Result<String, PlotError> {
    let layout = Layout::of(fig, log_x)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        draw_figure(fig, &layout, &root).map_err(|e| plot_failed(Path::new("(svg)"), &e))?;
        root.present()
            .map_err(|e| plot_failed(Path::new("(svg)"), &e))?;
    }
    Ok(svg)
}

/// Draw `fig` into an RGB buffer of [`WIDTH_PX`] x [`HEIGHT_PX`] pixels (row-major, 3 bytes a
/// pixel), as the PNG shows it.
///
/// Errors as for [`render_svg`].
pub fn render_rgb(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    let layout = Layout::of(fig, false)?;
    let mut buf = vec![0u8; (WIDTH_PX * HEIGHT_PX * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        draw_figure(fig, &layout, &root).map_err(|e| plot_failed(Path::new("(bitmap)"), &e))?;
        root.present()
            .map_err(|e| plot_failed(Path::new("(bitmap)"), &e))?;
    }
    Ok(buf)
}

/// Draw `fig` into the PNG file `path`.
fn write_png(fig: &Figure, log_x: bool, path: &Path) -> Result<(), PlotError> {
    let layout = Layout::of(fig, log_x)?;
    // Opening the file first turns the common failures (no permission, not a directory)
    // into a plain IO error; the bitmap backend's own errors are harder to read.
    std::fs::File::create(path).map_err(|e| PlotError::io("writing", path, e))?;
    let root = BitMapBackend::new(path, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
    draw_figure(fig, &layout, &root).map_err(|e| png_failed(path, e))?;
    root.present().map_err(|e| png_failed(path, e))
}

/// The axis ranges of a figure, and the font check, done once before drawing.
struct Layout {
    /// x range of the plot.
    x: Range<f64>,
    /// y range of the plot; log10 of the values when the figure has a log y axis.
    y: Range<f64>,
    /// Logarithmic x axis: `x` holds log10 of the values.
    log_x: bool,
}

impl Layout {
    /// Check the series, register the font and choose the ranges.
    fn of(fig: &Figure, log_x: bool) -> Result<Self, PlotError> {
        for s in &fig.series {
            if s.x.len() != s.y.len() {
                return Err(PlotError::invalid(
                    format!("plot series \"{}\" of \"{}\"", s.label, fig.title),
                    format!(
                        "it has {} x values but {} y values; they must be as many",
                        s.x.len(),
                        s.y.len()
                    ),
                ));
            }
        }
        ensure_font()?;
        let points: Vec<(f64, f64)> = fig
            .series
            .iter()
            .flat_map(|s| plotted_points_scaled(s, log_x, fig.log_y))
            .flatten()
            .collect();
        Ok(Layout {
            x: padded_range(points.iter().map(|p| p.0), log_x),
            y: padded_range(points.iter().map(|p| p.1), fig.log_y),
            log_x,
        })
    }
}

/// Register the embedded font under [`FONT`], once per process.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded font assets/DejaVuSans.ttf is not a valid font".into())
        })
        .clone()
        .map_err(|detail| PlotError::invalid("plot font", detail))
}

/// The drawable points of a series, in plot coordinates (log10 of y on a log axis), split
/// into runs at every point that cannot be drawn (non-finite, or y <= 0 on a log axis).
#[cfg(test)]
fn plotted_points(series: &Series, log_y: bool) -> Vec<Vec<(f64, f64)>> {
    plotted_points_scaled(series, false, log_y)
}

/// [`plotted_points`] with x on a log axis too if `log_x`.
fn plotted_points_scaled(series: &Series, log_x: bool, log_y: bool) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for (&x, &y) in series.x.iter().zip(&series.y) {
        let y = if log_y { y.log10() } else { y };
        let x = if log_x { x.log10() } else { x };
        if x.is_finite() && y.is_finite() {
            if let Some(run) = runs.last_mut() {
                run.push((x, y));
            }
        } else if runs.last().is_some_and(|run| !run.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs.retain(|run| !run.is_empty());
    runs
}

/// The range of `values` padded by [`PAD_FRACTION`] on each side. A constant (or nearly
/// constant) set gets a range of +-10 % around its value (+-1 around 0; +-0.1 decade on a
/// log axis, where `values` are log10); an empty set gets 0..1.
fn padded_range(values: impl Iterator<Item = f64>, log: bool) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return 0.0..1.0;
    }
    let span = hi - lo;
    let size = lo.abs().max(hi.abs());
    if span <= 1e-9 * size || span == 0.0 {
        let half = if log {
            0.1
        } else if size > 0.0 {
            0.1 * size
        } else {
            1.0
        };
        return (lo - half)..(hi + half);
    }
    (lo - PAD_FRACTION * span)..(hi + PAD_FRACTION * span)
}

/// The colour of series number `index`.
fn series_color(series: &Series, index: usize) -> RGBColor {
    match series.color {
        Some([r, g, b]) => RGBColor(r, g, b),
        None => PALETTE[index % PALETTE.len()],
    }
}

/// Draw the whole figure (title, chart, legend) on `root`.
fn draw_figure<DB: DrawingBackend>(
    fig: &Figure,
    layout: &Layout,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = draw_title(root, &fig.title)?;
    let (width, _) = body.dim_in_pixel();
    let (chart_area, legend_area) = body.split_horizontally(width.saturating_sub(LEGEND_WIDTH_PX));
    draw_chart(fig, layout, &chart_area)?;
    draw_legend(fig, &legend_area)
}

/// Draw `title` at the top of `root` and return the area below it. One line is drawn as
/// before (26 px, centred); further lines (after `\n`) follow in a smaller font.
pub(crate) fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    if !title.contains('\n') {
        return root.titled(title, (FONT, 26).into_font());
    }
    let (width, _) = root.dim_in_pixel();
    let mut y = 6;
    for (n, text) in title.split('\n').enumerate() {
        let size = if n == 0 { 26 } else { CAPTION_FONT_PX as i32 };
        let style =
            TextStyle::from((FONT, size).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        root.draw(&Text::new(text.to_string(), (width as i32 / 2, y), style))?;
        y += size + 6;
    }
    Ok(root.split_vertically(y + 4).1)
}

/// Draw the axes, grid and series.
fn draw_chart<DB: DrawingBackend>(
    fig: &Figure,
    layout: &Layout,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(95)
        .build_cartesian_2d(layout.x.clone(), layout.y.clone())?;
    let decades = layout.y.end - layout.y.start;
    let log_label = |v: &f64| log_tick_label(*v, decades);
    let x_decades = layout.x.end - layout.x.start;
    let log_x_label = |v: &f64| log_tick_label(*v, x_decades);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 19))
        .max_light_lines(4)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(205, 205, 205));
    if fig.log_y {
        mesh.y_label_formatter(&log_label);
    }
    if layout.log_x {
        mesh.x_label_formatter(&log_x_label);
    }
    mesh.draw()?;
    let (columns, _) = chart.plotting_area().dim_in_pixel();
    for (index, series) in fig.series.iter().enumerate() {
        let style = series_color(series, index).stroke_width(STROKE_PX);
        for run in plotted_points_scaled(series, layout.log_x, fig.log_y) {
            let run = match series.style {
                SeriesStyle::Points => run,
                _ => {
                    // Consecutive points on the same pixel make zero-length segments, which
                    // the thick-line drawing turns into stray lines across the figure.
                    let mut last = None;
                    column_envelope(run, &layout.x, columns)
                        .into_iter()
                        .filter(|p| {
                            let pixel = chart.backend_coord(p);
                            let new = last != Some(pixel);
                            last = Some(pixel);
                            new
                        })
                        .collect()
                }
            };
            match series.style {
                SeriesStyle::Line => {
                    // One element a segment: a thick polyline's mitred joins shoot far out
                    // where a line turns back on itself (an impact drawn within one pixel
                    // column goes down and up again).
                    if run.len() == 1 {
                        chart.draw_series(LineSeries::new(run, style))?;
                    } else {
                        chart.draw_series(
                            run.windows(2)
                                .map(|pair| PathElement::new(vec![pair[0], pair[1]], style)),
                        )?;
                    }
                }
                SeriesStyle::Dashed => {
                    chart.draw_series(DashedLineSeries::new(run, DASH_PX.0, DASH_PX.1, style))?;
                }
                SeriesStyle::Points => {
                    chart.draw_series(
                        run.into_iter()
                            .map(|p| Circle::new(p, POINT_RADIUS_PX, style.filled())),
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// A line's points reduced to what a plot `columns` pixels wide over `x_range` can show:
/// each stretch of consecutive points within one pixel column keeps its first, lowest,
/// highest and last point, in their order. The drawn envelope is the same as with every
/// point (a spike keeps its top and its bottom), the lines between them are long enough to be
/// drawn whole, and a 20 kHz history of 20 000 points costs a few thousand segments.
fn column_envelope(run: Vec<(f64, f64)>, x_range: &Range<f64>, columns: u32) -> Vec<(f64, f64)> {
    let span = x_range.end - x_range.start;
    if run.len() <= 4 || span.is_nan() || span <= 0.0 || columns == 0 {
        return run;
    }
    let scale = columns as f64 / span;
    let column = |x: f64| ((x - x_range.start) * scale).floor() as i64;
    let mut out = Vec::with_capacity(run.len().min(8 * columns as usize));
    let mut start = 0;
    while start < run.len() {
        let c = column(run[start].0);
        let mut end = start + 1;
        while end < run.len() && column(run[end].0) == c {
            end += 1;
        }
        let group = &run[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in group.iter().enumerate() {
            if p.1 < group[lo].1 {
                lo = k;
            }
            if p.1 > group[hi].1 {
                hi = k;
            }
        }
        let mut keep = [0, lo.min(hi), lo.max(hi), group.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(group[k]);
                last = k;
            }
        }
        start = end;
    }
    out
}

/// Label of a tick at log10 value `v` on a log axis spanning `decades`: the value itself in
/// scientific notation, with enough digits to tell neighbouring ticks apart.
fn log_tick_label(v: f64, decades: f64) -> String {
    let extra = if decades > 0.0 {
        (-decades.log10()).ceil().clamp(0.0, 4.0) as usize
    } else {
        0
    };
    format!("{:.*e}", 1 + extra, 10f64.powf(v))
}

/// Draw one legend entry per series: a short sample of its line or marker and its label,
/// the label wrapped at spaces (or anywhere, for a word too long) to the strip's width, so
/// that no label is cut off at the figure's edge.
fn draw_legend<DB: DrawingBackend>(
    fig: &Figure,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    const TOP: i32 = 40;
    const ROW: i32 = 26;
    const LINE: i32 = 19;
    const SAMPLE: i32 = 34;
    const RIGHT_MARGIN: i32 = 8;
    let font = TextStyle::from((FONT, 16).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let (width, _) = area.dim_in_pixel();
    let room = (width as i32 - 16 - SAMPLE - RIGHT_MARGIN).max(40) as u32;
    let fits = |text: &str| -> Result<bool, DrawingAreaErrorKind<DB::ErrorType>> {
        Ok(area.estimate_text_size(text, &font)?.0 <= room)
    };
    let mut y = TOP;
    for (index, series) in fig.series.iter().enumerate() {
        let style = series_color(series, index).stroke_width(STROKE_PX);
        draw_sample(area, series.style, style, (8, y), SAMPLE)?;
        let lines = wrap_label(&series.label, &fits)?;
        for (k, line) in lines.iter().enumerate() {
            area.draw(&Text::new(
                line.clone(),
                (16 + SAMPLE, y + LINE * k as i32),
                font.clone(),
            ))?;
        }
        y += ROW + LINE * (lines.len() as i32 - 1);
    }
    Ok(())
}

/// `label` broken into lines that each satisfy `fits`: greedily at spaces, and a word that
/// does not fit alone is cut between characters.
fn wrap_label<E>(label: &str, fits: &dyn Fn(&str) -> Result<bool, E>) -> Result<Vec<String>, E> {
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in label.split(' ') {
        let candidate = if current.is_empty() {
            word.to_string()
        } else {
            format!("{current} {word}")
        };
        if fits(&candidate)? {
            current = candidate;
            continue;
        }
        if !current.is_empty() {
            lines.push(std::mem::take(&mut current));
        }
        // The word alone: cut it where it stops fitting.
        for ch in word.chars() {
            let mut next = current.clone();
            next.push(ch);
            if !current.is_empty() && !fits(&next)? {
                lines.push(std::mem::take(&mut current));
                current.push(ch);
            } else {
                current = next;
            }
        }
    }
    if !current.is_empty() || lines.is_empty() {
        lines.push(current);
    }
    Ok(lines)
}

/// Draw a legend sample of `kind`, `length` pixels wide, starting at `start`.
fn draw_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    kind: SeriesStyle,
    style: ShapeStyle,
    (x, y): (i32, i32),
    length: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ends = vec![(x, y), (x + length, y)];
    match kind {
        SeriesStyle::Line => area.draw(&PathElement::new(ends, style)),
        SeriesStyle::Dashed => {
            area.draw(&DashedPathElement::new(ends, DASH_PX.0, DASH_PX.1, style))
        }
        SeriesStyle::Points => area.draw(&Circle::new(
            (x + length / 2, y),
            POINT_RADIUS_PX,
            style.filled(),
        )),
    }
}

/// A drawing failure that is not a file error.
fn plot_failed(path: &Path, error: &dyn std::error::Error) -> PlotError {
    PlotError::invalid(
        format!("plot {}", path.display()),
        format!("the plotting library failed: {error}"),
    )
}

/// A failure while drawing or saving the PNG `path`. Backend errors are reported as IO
/// errors: the bitmap backend only fails when saving the file (its font errors cannot occur
/// here, since the SVG, drawn first with the same font and layout, succeeded).
fn png_failed<E: std::error::Error + Send + Sync>(
    path: &Path,
    error: DrawingAreaErrorKind<E>,
) -> PlotError {
    match error {
        DrawingAreaErrorKind::BackendError(e) => {
            PlotError::io("writing", path, std::io::Error::other(e.to_string()))
        }
        other => plot_failed(path, &other),
    }
}

/// Helpers for the tests of crates that write figures.
pub mod testing {
    use std::path::PathBuf;

    /// The first bytes of every PNG file.
    pub const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

    /// Check that `files` are a non-empty SVG and a PNG, in that order.
    pub fn assert_svg_and_png(files: &[PathBuf]) {
        assert_eq!(files.len(), 2, "{files:?}");
        let svg = std::fs::read_to_string(&files[0]).expect("the SVG is UTF-8 text");
        assert!(svg.contains("<svg"), "{}", files[0].display());
        let png = std::fs::read(&files[1]).unwrap();
        assert!(png.starts_with(&PNG_SIGNATURE), "{}", files[1].display());
    }
}

#[cfg(test)]
mod tests {
    use super::testing::assert_svg_and_png;
    use super::*;
    use tables::test_support::TempDir;

    fn figure(series: Vec<Series>, log_y: bool) -> Figure {
        Figure {
            title: "test figure".into(),
            x_label: "x [m]".into(),
            y_label: "y [N]".into(),
            series,
            log_y,
        }
    }

    /// The pixels of colour `rgb` left of the legend strip, and how many 8-connected pieces
    /// they form.
    fn pieces_of_colour(buf: &[u8], rgb: [u8; 3]) -> (usize, usize) {
        let (w, h) = (WIDTH_PX as usize, HEIGHT_PX as usize);
        let chart_w = w - LEGEND_WIDTH_PX as usize;
        let on = |x: usize, y: usize| buf[3 * (y * w + x)..3 * (y * w + x) + 3] == rgb;
        let mut seen = vec![false; w * h];
        let (mut pixels, mut pieces) = (0, 0);
        for y0 in 0..h {
            for x0 in 0..chart_w {
                if seen[y0 * w + x0] || !on(x0, y0) {
                    continue;
                }
                pieces += 1;
                let mut stack = vec![(x0, y0)];
                seen[y0 * w + x0] = true;
                while let Some((x, y)) = stack.pop() {
                    pixels += 1;
                    for dy in -1i64..=1 {
                        for dx in -1i64..=1 {
                            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                            if nx < 0 || ny < 0 || nx >= chart_w as i64 || ny >= h as i64 {
                                continue;
                            }
                            let (nx, ny) = (nx as usize, ny as usize);
                            if !seen[ny * w + nx] && on(nx, ny) {
                                seen[ny * w + nx] = true;
                                stack.push((nx, ny));
                            }
                        }
                    }
                }
            }
        }
        (pixels, pieces)
    }

    /// An impact as a simulation samples it (20 000 points over 30 m, a 5 mm loss of contact
    /// then a 3 mm wide spike to 290 kN on a 75 kN level) is drawn as one connected line, its
    /// top included: no floating fragments, whatever the slope, and no stray lines. (Drawn
    /// as one thick polyline of every point it fell into 4 pieces.)
    #[test]
    fn a_sampled_impact_is_drawn_as_one_connected_line() {
        let n = 20_000;
        let x: Vec<f64> = (0..=n).map(|i| 30.0 * i as f64 / n as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|&x| {
                let ripple = 20.0 * (x * 2.0 * std::f64::consts::PI / 0.65).sin();
                if (14.995..15.0).contains(&x) {
                    0.0
                } else {
                    75.0 + ripple + 215.0 * (-((x - 15.0035) / 0.0015).powi(2)).exp()
                }
            })
            .collect();
        let fig = figure(vec![Series::line("F", x, y)], false);
        let buf = render_rgb(&fig).unwrap();
        let c = PALETTE[0];
        let (pixels, pieces) = pieces_of_colour(&buf, [c.0, c.1, c.2]);
        assert!(pixels > 1000, "the line is drawn ({pixels} pixels)");
        assert_eq!(pieces, 1, "the line falls into {pieces} pieces");
        // The spike's top is drawn: some pixel of the line is within 2 % of the plot height
        // of the top of the data (the padded range puts 290 at 1/1.1 of the way up).
        let (w, h) = (WIDTH_PX as usize, HEIGHT_PX as usize);
        let top = (0..h)
            .find(|&yy| {
                (0..w - LEGEND_WIDTH_PX as usize)
                    .any(|xx| buf[3 * (yy * w + xx)..3 * (yy * w + xx) + 3] == [c.0, c.1, c.2])
            })
            .unwrap();
        let level = (0..h)
            .rev()
            .find(|&yy| buf[3 * (yy * w + 300)..3 * (yy * w + 300) + 3] == [c.0, c.1, c.2]);
        assert!(level.is_some(), "the level line crosses column 300");
        assert!(
            top < level.unwrap() - 250,
            "the spike reaches up: top row {top}"
        );
        // Nothing strays above the plot (into the title): the joins of a line that turns
        // back on itself within one column.
        assert!(top > 40, "a line pixel at row {top}, in the title strip");
    }

    /// A legend label longer than the strip is wrapped onto more lines, not cut off at the
    /// figure's edge (Fig. 10's "... static" and frf's "plai" were).
    #[test]
    fn long_legend_labels_are_wrapped_not_clipped() {
        let x: Vec<f64> = (0..50).map(f64::from).collect();
        let long = "modal, 266 rail modes (auto: up to 6000 Hz) with the static correction";
        let fig = figure(
            vec![
                Series::line(long, x.clone(), x.clone()),
                Series::dashed(
                    "FE_reference_without_any_space_in_its_name_at_all",
                    x.clone(),
                    x,
                ),
            ],
            false,
        );
        let buf = render_rgb(&fig).unwrap();
        let (w, h) = (WIDTH_PX as usize, HEIGHT_PX as usize);
        let dark = |xx: usize, yy: usize| {
            buf[3 * (yy * w + xx)..3 * (yy * w + xx) + 3]
                .iter()
                .all(|&c| c < 128)
        };
        let edge = (0..h)
            .filter(|&yy| (w - 4..w).any(|xx| dark(xx, yy)))
            .count();
        assert_eq!(edge, 0, "text reaches the right edge in {edge} rows");
        // The labels are drawn: dark pixels in the legend strip over several text lines.
        let strip = w - LEGEND_WIDTH_PX as usize + 50;
        let rows = (0..h)
            .filter(|&yy| (strip..w - 4).any(|xx| dark(xx, yy)))
            .count();
        assert!(rows > 4 * 10, "the legend text spans {rows} rows");
        let fits = |t: &str| Ok::<_, ()>(t.len() <= 20);
        let lines = wrap_label(long, &fits).unwrap();
        assert!(lines.iter().all(|l| l.len() <= 20), "{lines:?}");
        assert_eq!(lines.join(" "), long);
    }

    /// A title's second line is drawn as a caption under it, and the chart moves down to
    /// make room: the caption never overlaps the plot.
    #[test]
    fn a_caption_is_drawn_under_the_title() {
        let x: Vec<f64> = (0..50).map(f64::from).collect();
        let mut fig = figure(vec![Series::line("s", x.clone(), x)], false);
        let caption = "wheelset, 100 km/h, rounded flat 150 x 2.15 mm, Hertz";
        let top_row = |fig: &Figure| {
            let buf = render_rgb(fig).unwrap();
            let (w, h) = (WIDTH_PX as usize, HEIGHT_PX as usize);
            let c = PALETTE[0];
            (0..h)
                .find(|&yy| {
                    (0..w - LEGEND_WIDTH_PX as usize)
                        .any(|xx| buf[3 * (yy * w + xx)..3 * (yy * w + xx) + 3] == [c.0, c.1, c.2])
                })
                .unwrap()
        };
        let plain = top_row(&fig);
        fig.title = format!("test figure\n{caption}");
        let svg = render_svg(&fig).unwrap();
        assert!(
            svg.contains(caption) && svg.contains("test figure"),
            "{svg:.300}"
        );
        let captioned = top_row(&fig);
        assert!(
            captioned >= plain + CAPTION_FONT_PX as usize,
            "the chart starts at row {captioned} with a caption, {plain} without"
        );
    }

    #[test]
    fn writes_svg_and_png_with_every_style() {
        let dir = TempDir::new("styles");
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| v * v).collect();
        let fig = figure(
            vec![
                Series::line("line", x.clone(), y.clone()),
                Series::dashed("dashed", x.clone(), y.iter().map(|v| v + 5.0).collect()),
                Series::points("points", x, y).with_color([200, 0, 0]),
            ],
            false,
        );
        let files = write_figure(&fig, &dir.path().join("new subdir"), "styles").unwrap();
        assert_eq!(files[0].file_name().unwrap(), "styles.svg");
        assert_eq!(files[1].file_name().unwrap(), "styles.png");
        assert_svg_and_png(&files);
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        for text in ["test figure", "x [m]", "y [N]", "dashed"] {
            assert!(svg.contains(text), "the SVG lacks {text:?}");
        }
    }

    #[test]
    fn constant_nan_and_empty_series_do_not_fail() {
        let dir = TempDir::new("degenerate");
        let x = vec![0.0, 1.0, 2.0, 3.0, 4.0];
        let series = vec![
            Series::line("constant", x.clone(), vec![2.5; 5]),
            Series::line(
                "with NaN",
                x.clone(),
                vec![1.0, f64::NAN, 3.0, f64::INFINITY, 2.0],
            ),
            Series::points("empty", vec![], vec![]),
        ];
        for log_y in [false, true] {
            let fig = figure(series.clone(), log_y);
            assert_svg_and_png(&write_figure(&fig, dir.path(), &format!("log_{log_y}")).unwrap());
        }
        let only_zero = figure(vec![Series::line("zero", x.clone(), vec![0.0; 5])], false);
        assert_svg_and_png(&write_figure(&only_zero, dir.path(), "zero").unwrap());
        let nothing = figure(vec![Series::line("all NaN", x, vec![f64::NAN; 5])], true);
        assert_svg_and_png(&write_figure(&nothing, dir.path(), "nothing").unwrap());
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        let r = padded_range([1.0, 3.0].into_iter(), false);
        assert!(
            (r.start - 0.9).abs() < 1e-12 && (r.end - 3.1).abs() < 1e-12,
            "{r:?}"
        );
        assert_eq!(padded_range([2.0, 2.0].into_iter(), false), 1.8..2.2);
        assert_eq!(padded_range([0.0].into_iter(), false), -1.0..1.0);
        assert_eq!(padded_range([11.0].into_iter(), true), 10.9..11.1);
        assert_eq!(padded_range(std::iter::empty(), false), 0.0..1.0);
    }

    #[test]
    fn non_finite_points_split_lines() {
        let s = Series::line("s", vec![0.0, 1.0, 2.0, 3.0], vec![1.0, f64::NAN, 2.0, 3.0]);
        assert_eq!(
            plotted_points(&s, false),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
        let s = Series::line("s", vec![0.0, 1.0], vec![-1.0, 100.0]);
        assert_eq!(plotted_points(&s, true), vec![vec![(1.0, 2.0)]]);
    }

    #[test]
    fn log_tick_labels_resolve_the_range() {
        assert_eq!(log_tick_label(11.0, 2.0), "1.0e11");
        assert_eq!(log_tick_label(11.0, 0.05), "1.000e11");
    }

    #[test]
    fn mismatched_series_is_an_error() {
        let dir = TempDir::new("mismatch");
        let fig = figure(vec![Series::line("bad", vec![0.0, 1.0], vec![1.0])], false);
        let err = write_figure(&fig, dir.path(), "bad").unwrap_err();
        assert!(matches!(err, PlotError::Invalid { .. }), "{err}");
        assert!(
            err.to_string().contains("2 x values but 1 y values"),
            "{err}"
        );
    }

    #[test]
    fn unwritable_directory_is_an_io_error() {
        let dir = TempDir::new("unwritable");
        let file = dir.path().join("a file");
        std::fs::write(&file, "not a directory").unwrap();
        let fig = figure(
            vec![Series::line("s", vec![0.0, 1.0], vec![1.0, 2.0])],
            false,
        );
        let err = write_figure(&fig, &file, "x").unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err}");
    }
}
