//! A field on a uniform grid of cells drawn as a colour map: one filled rectangle a cell,
//! coloured by its value on a viridis-like scale from 0 to the largest value, cells at or
//! below the outline level drawn light grey, the outline of the region above that level drawn
//! black along the cell edges, and a colour bar in the strip on the right. Written as SVG and
//! PNG like [`crate::write_figure`] ([`crate::WIDTH_PX`] x [`crate::HEIGHT_PX`]).
//!
//! The axes keep the field's true shape (equal scales) unless that would leave the field
//! thinner than a quarter of the plot; then the shorter axis is stretched, and its label says
//! by how much.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::element::{PathElement, Rectangle, Text};
use plotters::prelude::{
    BitMapBackend, ChartBuilder, DrawingArea, DrawingAreaErrorKind, DrawingBackend,
    IntoDrawingArea, SVGBackend,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, IntoFont, RGBColor, TextStyle, BLACK, WHITE};

use crate::{
    draw_title, ensure_font, plot_failed, png_failed, PlotError, FONT, HEIGHT_PX, LEGEND_WIDTH_PX,
    STROKE_PX, WIDTH_PX,
};

/// The field drawn to scale fills at least 1 / MAX_STRETCH of the plot's width and height;
/// a thinner one is stretched to that.
const MAX_STRETCH: f64 = 4.0;

/// Colour of cells at or below the outline level (outside the region).
const OUTSIDE: RGBColor = RGBColor(235, 235, 235);

/// A field on `nx` x `ny` cells of size `dx` x `dy`: the cell in column `i`, row `j` has its
/// centre at (`x0 + i dx`, `y0 + j dy`) and the value `values[j * nx + i]`. Coordinates and
/// values are in the units of the labels.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourMap {
    /// Title; further lines after `\n` are drawn as a smaller subtitle.
    pub title: String,
    /// x-axis label, with its unit.
    pub x_label: String,
    /// y-axis label, with its unit.
    pub y_label: String,
    /// Colour-bar label, with its unit, e.g. `p [MPa]`.
    pub value_label: String,
    /// Legend text of the outline, e.g. `patch outline (p > 0)`.
    pub outline_label: String,
    /// Centre x of the first column.
    pub x0: f64,
    /// Centre y of the first row.
    pub y0: f64,
    /// Cell size along x (> 0).
    pub dx: f64,
    /// Cell size along y (> 0).
    pub dy: f64,
    /// Columns.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// `nx * ny` values, row by row.
    pub values: Vec<f64>,
    /// Cells with a value above this are inside the outlined region (and coloured).
    pub outline_above: f64,
}

impl ColourMap {
    fn check(&self) -> Result<(), PlotError> {
        let sane = self.dx > 0.0 && self.dy > 0.0 && self.x0.is_finite() && self.y0.is_finite();
        if !sane || self.nx == 0 || self.ny == 0 || self.values.len() != self.nx * self.ny {
            return Err(PlotError::invalid(
                format!("colour map \"{}\"", self.title),
                format!(
                    "{} values on {} x {} cells of {} x {}; it needs nx * ny values and \
                     positive cell sizes",
                    self.values.len(),
                    self.nx,
                    self.ny,
                    self.dx,
                    self.dy
                ),
            ));
        }
        ensure_font()
    }

    fn inside(&self, i: usize, j: usize) -> bool {
        self.values[j * self.nx + i] > self.outline_above
    }

    /// The largest finite value (0 if none is positive).
    fn max_value(&self) -> f64 {
        self.values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
    }

    /// The grid's outer edges: x and y ranges.
    fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        (
            [
                self.x0 - 0.5 * self.dx,
                self.x0 + (self.nx as f64 - 0.5) * self.dx,
            ],
            [
                self.y0 - 0.5 * self.dy,
                self.y0 + (self.ny as f64 - 0.5) * self.dy,
            ],
        )
    }
}

/// Draw `map` into `dir/stem.svg` and `dir/stem.png` (creating `dir`) and return the two
/// paths, SVG first. Errors as for [`crate::write_figure`].
pub fn write_colour_map(
    map: &ColourMap,
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    map.check()?;
    std::fs::create_dir_all(dir).map_err(|e| PlotError::io("creating", dir, e))?;
    let svg_path = dir.join(format!("{stem}.svg"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        draw_map(map, &root).map_err(|e| plot_failed(&svg_path, &e))?;
        root.present().map_err(|e| plot_failed(&svg_path, &e))?;
    }
    std::fs::write(&svg_path, svg).map_err(|e| PlotError::io("writing", &svg_path, e))?;
    let png_path = dir.join(format!("{stem}.png"));
    std::fs::File::create(&png_path).map_err(|e| PlotError::io("writing", &png_path, e))?;
    {
        let root = BitMapBackend::new(&png_path, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        draw_map(map, &root).map_err(|e| png_failed(&png_path, e))?;
        root.present().map_err(|e| png_failed(&png_path, e))?;
    }
    Ok(vec![svg_path, png_path])
}

/// Draw `map` into an RGB buffer as the PNG shows it (for tests).
pub fn render_colour_map_rgb(map: &ColourMap) -> Result<Vec<u8>, PlotError> {
    map.check()?;
    let mut buf = vec![0u8; (WIDTH_PX * HEIGHT_PX * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        draw_map(map, &root).map_err(|e| plot_failed(Path::new("(bitmap)"), &e))?;
        root.present()
            .map_err(|e| plot_failed(Path::new("(bitmap)"), &e))?;
    }
    Ok(buf)
}

/// The viridis colour scale at `t` in [0, 1], by linear interpolation between nine of its
/// colours (van der Walt and Smith, matplotlib's `viridis`, 2015).
pub fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (STOPS.len() - 1) as f64;
    let k = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - k as f64;
    let mix = |c: usize| (STOPS[k][c] + f * (STOPS[k + 1][c] - STOPS[k][c])).round() as u8;
    [mix(0), mix(1), mix(2)]
}

/// x and y ranges of the chart for a plotting area of `pixels`: the grid's bounds, the
/// shorter one widened to equal scales, but never so far that the field fills less than
/// 1 / [`MAX_STRETCH`] of the plot; and the stretch of y against x (1 when to scale).
fn ranges(map: &ColourMap, pixels: (u32, u32)) -> ((f64, f64), (f64, f64), f64) {
    let ([x0, x1], [y0, y1]) = map.bounds();
    let (w, h) = (f64::from(pixels.0.max(1)), f64::from(pixels.1.max(1)));
    let (sx, sy) = ((x1 - x0) / w, (y1 - y0) / h);
    let s = sx.max(sy);
    let (tx, ty) = (s.min(MAX_STRETCH * sx), s.min(MAX_STRETCH * sy));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * tx * w, 0.5 * ty * h);
    ((cx - hx, cx + hx), (cy - hy, cy + hy), tx / ty)
}

/// Draw the whole colour map on `root`.
fn draw_map<DB: DrawingBackend>(
    map: &ColourMap,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = draw_title(root, &map.title)?;
    let (width, _) = body.dim_in_pixel();
    let (chart_area, bar_area) = body.split_horizontally(width.saturating_sub(LEGEND_WIDTH_PX));
    let pixels = ChartBuilder::on(&chart_area)
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(95)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?
        .plotting_area()
        .dim_in_pixel();
    let (xr, yr, stretch) = ranges(map, pixels);
    // stretch > 1: y has more pixels a unit than x; < 1: x has.
    let stretched = |label: &str, by: f64| {
        if by > 1.0 + 1e-6 {
            format!("{label}  (stretched x{by:.1})")
        } else {
            label.to_string()
        }
    };
    let (x_label, y_label) = (
        stretched(&map.x_label, 1.0 / stretch),
        stretched(&map.y_label, stretch),
    );
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(95)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label.as_str())
        .y_desc(y_label.as_str())
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 19))
        .draw()?;
    let vmax = map.max_value();
    let cell = |i: usize, j: usize| {
        let (x, y) = (map.x0 + i as f64 * map.dx, map.y0 + j as f64 * map.dy);
        let (hx, hy) = (0.5 * map.dx, 0.5 * map.dy);
        [(x - hx, y - hy), (x + hx, y + hy)]
    };
    chart.draw_series(
        (0..map.ny)
            .flat_map(|j| (0..map.nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let colour = if map.inside(i, j) && vmax > 0.0 {
                    let [r, g, b] = viridis(map.values[j * map.nx + i] / vmax);
                    RGBColor(r, g, b)
                } else {
                    OUTSIDE
                };
                Rectangle::new(cell(i, j), colour.filled())
            }),
    )?;
    let outline = BLACK.stroke_width(STROKE_PX);
    chart.draw_series(
        outline_edges(map)
            .into_iter()
            .map(|edge| PathElement::new(edge.to_vec(), outline)),
    )?;
    draw_colour_bar(map, vmax, &bar_area)
}

/// The cell edges between a cell inside the region and one outside it (or the grid's
/// border): the region's outline, as segments.
pub fn outline_edges(map: &ColourMap) -> Vec<[(f64, f64); 2]> {
    let (hx, hy) = (0.5 * map.dx, 0.5 * map.dy);
    let mut edges = Vec::new();
    for j in 0..map.ny {
        for i in 0..map.nx {
            if !map.inside(i, j) {
                continue;
            }
            let (x, y) = (map.x0 + i as f64 * map.dx, map.y0 + j as f64 * map.dy);
            let out = |di: isize, dj: isize| {
                let (ni, nj) = (i as isize + di, j as isize + dj);
                ni < 0
                    || nj < 0
                    || ni as usize >= map.nx
                    || nj as usize >= map.ny
                    || !map.inside(ni as usize, nj as usize)
            };
            if out(-1, 0) {
                edges.push([(x - hx, y - hy), (x - hx, y + hy)]);
            }
            if out(1, 0) {
                edges.push([(x + hx, y - hy), (x + hx, y + hy)]);
            }
            if out(0, -1) {
                edges.push([(x - hx, y - hy), (x + hx, y - hy)]);
            }
            if out(0, 1) {
                edges.push([(x - hx, y + hy), (x + hx, y + hy)]);
            }
        }
    }
    edges
}

/// The colour bar (0 to `vmax`, five labelled ticks) and the outline's legend entry.
fn draw_colour_bar<DB: DrawingBackend>(
    map: &ColourMap,
    vmax: f64,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    const LEFT: i32 = 20;
    const BAR_W: i32 = 30;
    const TOP: i32 = 70;
    const STEPS: i32 = 100;
    let (_, height) = area.dim_in_pixel();
    let bottom = (height as i32 - 120).max(TOP + STEPS);
    let font = TextStyle::from((FONT, 16).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    area.draw(&Text::new(
        map.value_label.clone(),
        (LEFT, TOP - 30),
        font.clone(),
    ))?;
    let span = f64::from(bottom - TOP);
    for s in 0..STEPS {
        let y0 = bottom - (f64::from(s) * span / f64::from(STEPS)) as i32;
        let y1 = bottom - (f64::from(s + 1) * span / f64::from(STEPS)) as i32;
        let [r, g, b] = viridis((f64::from(s) + 0.5) / f64::from(STEPS));
        area.draw(&Rectangle::new(
            [(LEFT, y1), (LEFT + BAR_W, y0)],
            RGBColor(r, g, b).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(LEFT, TOP), (LEFT + BAR_W, bottom)],
        BLACK.stroke_width(1),
    ))?;
    for k in 0..=4 {
        let y = bottom - (f64::from(k) * span / 4.0) as i32;
        let value = vmax * f64::from(k) / 4.0;
        area.draw(&PathElement::new(
            vec![(LEFT + BAR_W, y), (LEFT + BAR_W + 6, y)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(
            format!("{value:.0}"),
            (LEFT + BAR_W + 10, y),
            font.clone(),
        ))?;
    }
    let legend_y = bottom + 40;
    area.draw(&PathElement::new(
        vec![(LEFT, legend_y), (LEFT + BAR_W, legend_y)],
        BLACK.stroke_width(STROKE_PX),
    ))?;
    area.draw(&Text::new(
        map.outline_label.clone(),
        (LEFT + BAR_W + 10, legend_y),
        font,
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::assert_svg_and_png;
    use tables::test_support::TempDir;

    /// A Hertz-like field sqrt(1 - x^2/4 - y^2) on 41 x 21 cells of 0.1.
    fn ellipse() -> ColourMap {
        let (nx, ny) = (41, 21);
        let mut values = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (-2.0 + 0.1 * i as f64, -1.0 + 0.1 * j as f64);
                values.push((1.0 - x * x / 3.24 - y * y / 0.81).max(0.0).sqrt() * 1000.0);
            }
        }
        ColourMap {
            title: "ellipse\nsubtitle line".into(),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            value_label: "p [MPa]".into(),
            outline_label: "outline (p > 0)".into(),
            x0: -2.0,
            y0: -1.0,
            dx: 0.1,
            dy: 0.1,
            nx,
            ny,
            values,
            outline_above: 0.0,
        }
    }

    #[test]
    fn the_outline_is_closed_every_vertex_on_an_even_number_of_edges() {
        let edges = outline_edges(&ellipse());
        assert!(edges.len() > 40);
        let key = |p: (f64, f64)| ((p.0 * 1e6).round() as i64, (p.1 * 1e6).round() as i64);
        let mut count = std::collections::HashMap::new();
        for e in &edges {
            for p in e {
                *count.entry(key(*p)).or_insert(0) += 1;
            }
        }
        assert!(count.values().all(|c| c % 2 == 0), "an open outline");
    }

    #[test]
    fn writes_svg_and_png_with_the_outline_and_colours() {
        let dir = TempDir::new("colour-map");
        let map = ellipse();
        let files = write_colour_map(&map, dir.path(), "field").unwrap();
        assert_svg_and_png(&files);
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        for text in ["ellipse", "subtitle line", "p [MPa]", "outline (p &gt; 0)"] {
            assert!(svg.contains(text), "the SVG lacks {text:?}");
        }
        let buf = render_colour_map_rgb(&map).unwrap();
        let has = |rgb: [u8; 3]| buf.chunks(3).any(|p| p == rgb);
        assert!(has(viridis(1.0)), "the peak colour is drawn");
        assert!(has([0, 0, 0]), "the outline is drawn");
    }

    #[test]
    fn fields_are_drawn_to_scale_unless_thinner_than_a_quarter_of_the_plot() {
        let (x, y, stretch) = ranges(&ellipse(), (600, 500));
        let (sx, sy) = ((x.1 - x.0) / 600.0, (y.1 - y.0) / 500.0);
        assert!((sx / sy - 1.0).abs() < 1e-12 && (stretch - 1.0).abs() < 1e-12);
        assert!(
            (x.1 - x.0 - 4.1).abs() < 1e-12,
            "the long axis fills the plot"
        );
        let mut thin = ellipse();
        thin.dy = 0.001;
        let (_, y, stretch) = ranges(&thin, (600, 500));
        let span = 21.0 * 0.001;
        assert!(
            ((y.1 - y.0) / span - MAX_STRETCH).abs() < 1e-9,
            "a quarter of the height"
        );
        let expected = (4.1 / 600.0) / (MAX_STRETCH * span / 500.0);
        assert!((stretch / expected - 1.0).abs() < 1e-9, "{stretch}");
    }

    #[test]
    fn a_wrong_value_count_is_an_error() {
        let mut map = ellipse();
        map.values.pop();
        let e = render_colour_map_rgb(&map).unwrap_err().to_string();
        assert!(e.contains("nx * ny"), "{e}");
    }
}
