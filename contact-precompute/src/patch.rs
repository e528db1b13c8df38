//! What an engineer looks at in one solved case: the pressure field p(x, y) as a CSV file and
//! as a colour map with the patch outline, and the patch's equivalent semi-axes.
//!
//! **Equivalent semi-axes.** The patch extents of [`tables::CaseResult`] are cell bounds: the
//! outermost loaded cells' outer edges, up to a cell too large. The equivalent semi-axes are
//! those of the ellipse with the same pressure second moments: for the Hertz pressure
//! p0 sqrt(1 - x^2/a^2 - y^2/b^2) the load-weighted mean of (x - x_c)^2 is a^2/5 (and of
//! (y - y_c)^2, b^2/5) (Johnson, *Contact Mechanics*, 1985, eq. (3.64) integrated), so
//!
//! ```text
//! a = sqrt(5 sum p (x - x_c)^2 / sum p),   b = sqrt(5 sum p (y - y_c)^2 / sum p)
//! ```
//!
//! with (x_c, y_c) the pressure centre. The pressure vanishes at the patch edge like a square
//! root, so the cells there weigh little and the moments converge faster with the mesh than
//! the loaded cells' bounds. For a non-Hertzian patch (a flat's line contact) a and b are the
//! semi-axes of the Hertz patch of the same load spread; they are not its half-lengths.

use std::io::Write as _;
use std::path::Path;

#[cfg(feature = "plots")]
use railmodal_plot::colour_map::{write_colour_map, ColourMap};

use crate::error::ContactError;
use crate::mesh::Grid;

/// Equivalent semi-axes [a (x), b (y)] (m) of the pressure `p` on `grid` (module docs).
/// NaN if no cell carries pressure.
pub fn equivalent_semi_axes(grid: &Grid, p: &[f64]) -> [f64; 2] {
    let (mut s, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for_cells(grid, p, |x, y, v| {
        s += v;
        sx += v * x;
        sy += v * y;
    });
    let (cx, cy) = (sx / s, sy / s);
    let (mut sxx, mut syy) = (0.0, 0.0);
    for_cells(grid, p, |x, y, v| {
        sxx += v * (x - cx).powi(2);
        syy += v * (y - cy).powi(2);
    });
    [(5.0 * sxx / s).sqrt(), (5.0 * syy / s).sqrt()]
}

/// Call `f(x, y, p)` for every cell centre of `grid` and its pressure.
fn for_cells(grid: &Grid, p: &[f64], mut f: impl FnMut(f64, f64, f64)) {
    for iy in 0..grid.ny {
        for ix in 0..grid.nx {
            f(grid.x(ix), grid.y(iy), p[iy * grid.nx + ix]);
        }
    }
}

/// Write the pressure field to `path` as CSV: a header `x_m,y_m,pressure_pa`, then one row a
/// cell of the final potential contact box (cells out of contact included, with p = 0), x
/// fastest. Cell centres in m, pressure in Pa; the cells are `grid.dx` x `grid.dy`, so
/// sum(pressure_pa) dx dy is the load.
pub fn write_pressure_csv(path: &Path, grid: &Grid, p: &[f64]) -> Result<(), ContactError> {
    let io = |e| ContactError::io("writing", path, e);
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "x_m,y_m,pressure_pa").map_err(io)?;
    let mut result = Ok(());
    for_cells(grid, p, |x, y, v| {
        if result.is_ok() {
            result = writeln!(w, "{x:e},{y:e},{v:e}");
        }
    });
    result.map_err(io)?;
    w.flush().map_err(io)
}

/// Draw the pressure on `grid` as a colour map (mm, MPa) with the outline of the cells whose
/// pressure exceeds `threshold` (Pa), into `dir/pressure.svg` and `dir/pressure.png`.
#[cfg(feature = "plots")]
pub fn write_pressure_plot(
    dir: &Path,
    title: String,
    grid: &Grid,
    p: &[f64],
    threshold: f64,
) -> Result<Vec<std::path::PathBuf>, ContactError> {
    let map = ColourMap {
        title,
        x_label: "x [mm]  (+ in the direction of travel)".into(),
        y_label: "y [mm]".into(),
        value_label: "p [MPa]".into(),
        outline_label: "patch outline (p > 0)".into(),
        x0: grid.x0 * 1e3,
        y0: grid.y0 * 1e3,
        dx: grid.dx * 1e3,
        dy: grid.dy * 1e3,
        nx: grid.nx,
        ny: grid.ny,
        values: p.iter().map(|v| v / 1e6).collect(),
        outline_above: threshold / 1e6,
    };
    Ok(write_colour_map(&map, dir, "pressure")?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hertz pressure sqrt(1 - x^2/a^2 - y^2/b^2) on a fine grid.
    fn hertz_field(a: f64, b: f64, n: usize) -> (Grid, Vec<f64>) {
        let (dx, dy) = (2.4 * a / n as f64, 2.4 * b / n as f64);
        let grid = Grid {
            nx: n,
            ny: n,
            dx,
            dy,
            x0: -1.2 * a + 0.5 * dx,
            y0: -1.2 * b + 0.5 * dy,
        };
        let mut p = Vec::new();
        for iy in 0..n {
            for ix in 0..n {
                let (x, y) = (grid.x(ix), grid.y(iy));
                p.push((1.0 - (x / a).powi(2) - (y / b).powi(2)).max(0.0).sqrt());
            }
        }
        (grid, p)
    }

    #[test]
    fn hertz_pressure_moments_give_its_semi_axes_within_half_a_percent() {
        let (a, b) = (7e-3, 5e-3);
        let (grid, p) = hertz_field(a, b, 60);
        let [ea, eb] = equivalent_semi_axes(&grid, &p);
        assert!((ea / a - 1.0).abs() < 5e-3, "a = {ea}");
        assert!((eb / b - 1.0).abs() < 5e-3, "b = {eb}");
    }
}
