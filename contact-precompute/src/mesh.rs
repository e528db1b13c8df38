//! Uniform rectangular cells over a potential contact box, and the rule that sizes them.

use crate::error::ContactError;
use serde::{Deserialize, Serialize};

/// Grids of at least this many cells do their per-cell work on all cores: the FFT product
/// (rayon over the rows of the x pass and the columns of the y pass), the influence lattice
/// and the CG's vector loops. Smaller ones run on the calling thread, which in a sweep is one
/// of the workers solving cases in parallel. Each row, column and chunk is computed alone, so
/// the result is the same whatever the thread count. 2^17: a 362 x 362 grid.
pub const PARALLEL_CELLS: usize = 1 << 17;

/// A uniform grid of `nx x ny` cells of size `dx x dy`; cell (ix, iy) has its centre at
/// (x0 + ix dx, y0 + iy dy) and number `iy * nx + ix`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell length along x (m).
    pub dx: f64,
    /// Cell width along y (m).
    pub dy: f64,
    /// x of the first cell centre (m).
    pub x0: f64,
    /// y of the first cell centre (m).
    pub y0: f64,
}

impl Grid {
    /// The grid of cells of size (dx, dy) that covers `bbox`, centred on it.
    pub fn covering(bbox: &BoundingBox, dx: f64, dy: f64) -> Grid {
        let nx = ((bbox.x[1] - bbox.x[0]) / dx).ceil().max(1.0) as usize;
        let ny = ((bbox.y[1] - bbox.y[0]) / dy).ceil().max(1.0) as usize;
        let (cx, cy) = bbox.centre();
        Grid {
            nx,
            ny,
            dx,
            dy,
            x0: cx - 0.5 * (nx as f64 - 1.0) * dx,
            y0: cy - 0.5 * (ny as f64 - 1.0) * dy,
        }
    }

    /// The grid of cells of about (dx, dy) covering `bbox`, with cell boundaries on the
    /// given x positions of sharp tread edges that lie inside the box: one edge shifts the
    /// grid; two edges also adjust dx so that both fall on boundaries. A cell straddling a
    /// sharp edge would otherwise gain or lose up to half a cell of contact length.
    pub fn aligned(bbox: &BoundingBox, dx: f64, dy: f64, edges: &[f64]) -> Grid {
        let (inside, dx) = edges_inside(bbox, dx, edges);
        let mut grid = Grid::covering(bbox, dx, dy);
        if let Some(&edge) = inside.first() {
            // Move the first cell centre so that edge - (x0 - dx/2) is a whole number of cells,
            // then add a column if the shift uncovered the box's far end.
            let offset = (edge - (grid.x0 - 0.5 * dx)) / dx;
            grid.x0 += (offset - offset.round()) * dx;
            if grid.bounds().x[1] < bbox.x[1] {
                grid.nx += 1;
            }
            if grid.bounds().x[0] > bbox.x[0] {
                grid.x0 -= dx;
                grid.nx += 1;
            }
        }
        grid
    }

    /// The grid of cells of (dx, dy) covering `bbox` whose cell centres lie on the lattice
    /// through (`xa`, `ya`): x = xa + i dx, y = ya + j dy. The cells then do not depend on the
    /// box, only on which of them it covers, so that solutions on two boxes that both hold the
    /// patch agree to the solver's tolerance. A box symmetric about `ya` gives symmetric rows.
    pub fn on_lattice(bbox: &BoundingBox, dx: f64, dy: f64, xa: f64, ya: f64) -> Grid {
        let (x0, nx) = lattice_span(bbox.x, dx, xa);
        let (y0, ny) = lattice_span(bbox.y, dy, ya);
        Grid {
            nx,
            ny,
            dx,
            dy,
            x0,
            y0,
        }
    }

    /// [`Grid::aligned`] on a fixed lattice ([`Grid::on_lattice`]): cell boundaries on the
    /// sharp edges inside the box, and otherwise cell centres on the lattice through
    /// (`xa`, `ya`). The grid of a fixed cell size: its cells do not depend on the box.
    pub fn aligned_on_lattice(
        bbox: &BoundingBox,
        dx: f64,
        dy: f64,
        edges: &[f64],
        (xa, ya): (f64, f64),
    ) -> Grid {
        let (inside, dx) = edges_inside(bbox, dx, edges);
        let xa = inside.first().map_or(xa, |&e| e + 0.5 * dx);
        Grid::on_lattice(bbox, dx, dy, xa, ya)
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell area dx dy (m^2).
    pub fn cell_area(&self) -> f64 {
        self.dx * self.dy
    }

    /// x of cell column `ix` (m).
    pub fn x(&self, ix: usize) -> f64 {
        self.x0 + ix as f64 * self.dx
    }

    /// y of cell row `iy` (m).
    pub fn y(&self, iy: usize) -> f64 {
        self.y0 + iy as f64 * self.dy
    }

    /// The box the cells cover.
    pub fn bounds(&self) -> BoundingBox {
        BoundingBox {
            x: [self.x0 - 0.5 * self.dx, self.x(self.nx - 1) + 0.5 * self.dx],
            y: [self.y0 - 0.5 * self.dy, self.y(self.ny - 1) + 0.5 * self.dy],
        }
    }
}

/// The sharp-edge positions inside `bbox` (more than half a cell from its ends), and the cell
/// length: `dx`, or with two edges inside, the nearest length that puts both on boundaries.
fn edges_inside(bbox: &BoundingBox, dx: f64, edges: &[f64]) -> (Vec<f64>, f64) {
    let inside: Vec<f64> = edges
        .iter()
        .copied()
        .filter(|&x| x > bbox.x[0] + 0.5 * dx && x < bbox.x[1] - 0.5 * dx)
        .collect();
    let mut dx = dx;
    if let [a, b] = inside[..] {
        let k = ((b - a).abs() / dx).round().max(1.0);
        dx = (b - a).abs() / k;
    }
    (inside, dx)
}

/// First cell centre and cell count of the cells of size `d` centred on a + k d that cover
/// [lo, hi]: the cell of centre c covers [c - d/2, c + d/2].
fn lattice_span([lo, hi]: [f64; 2], d: f64, a: f64) -> (f64, usize) {
    let first = ((lo - a) / d + 0.5).floor();
    let last = ((hi - a) / d - 0.5).ceil().max(first);
    (a + first * d, (last - first) as usize + 1)
}

/// An axis-aligned box [x0, x1] x [y0, y1] (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingBox {
    /// [min, max] along x.
    pub x: [f64; 2],
    /// [min, max] along y.
    pub y: [f64; 2],
}

impl BoundingBox {
    /// Extents (x1 - x0, y1 - y0).
    pub fn extents(&self) -> (f64, f64) {
        (self.x[1] - self.x[0], self.y[1] - self.y[0])
    }

    /// Centre point.
    pub fn centre(&self) -> (f64, f64) {
        (0.5 * (self.x[0] + self.x[1]), 0.5 * (self.y[0] + self.y[1]))
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &BoundingBox) -> BoundingBox {
        BoundingBox {
            x: [self.x[0].min(other.x[0]), self.x[1].max(other.x[1])],
            y: [self.y[0].min(other.y[0]), self.y[1].max(other.y[1])],
        }
    }

    /// The box scaled by `factor` about its centre.
    pub fn scaled(&self, factor: f64) -> BoundingBox {
        let (cx, cy) = self.centre();
        let (hx, hy) = (
            0.5 * factor * (self.x[1] - self.x[0]),
            0.5 * factor * (self.y[1] - self.y[0]),
        );
        BoundingBox {
            x: [cx - hx, cx + hx],
            y: [cy - hy, cy + hy],
        }
    }

    /// The box grown on every side by `fraction` of its extent plus `pad_x`/`pad_y`.
    pub fn grown(&self, fraction: f64, pad_x: f64, pad_y: f64) -> BoundingBox {
        let (ex, ey) = self.extents();
        let (gx, gy) = (fraction * ex + pad_x, fraction * ey + pad_y);
        BoundingBox {
            x: [self.x[0] - gx, self.x[1] + gx],
            y: [self.y[0] - gy, self.y[1] + gy],
        }
    }
}

/// How the automatic mesh is chosen. Every field has a documented default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshSettings {
    /// Cells across the narrowest dimension of the contact patch. Default 24.
    pub cells_across: u32,
    /// Cells across the narrowest dimension instead of `cells_across` when a sharp tread edge
    /// (a fresh flat's end) lies in the patch: the pressure concentrates along the edge and
    /// delta_e converges more slowly there. Default 32.
    pub edge_cells_across: u32,
    /// Cells along the longer dimension of the patch, at least. Default 64: a patch bounded by
    /// a fresh flat's sharp edge converges to first order in the cell length across the edge.
    pub cells_along: u32,
    /// Largest cell aspect ratio max(dx, dy)/min(dx, dy), either way: where the two counts
    /// would make cells more elongated, the coarser direction is refined. Default 4.
    pub max_aspect: f64,
    /// Margin of the potential contact box around the located patch, as a fraction of the
    /// patch extent on each side (plus one cell). Default 0.1.
    pub margin: f64,
    /// Fixed cell size [dx, dy] (m) instead of the rule (`--cell-size-m`). Default none.
    pub cell_size_m: Option<[f64; 2]>,
}

impl Default for MeshSettings {
    /// The fine rule (24 across, 32 at a sharp edge, 64 along, aspect <= 4): under 0.5 % mesh
    /// error on delta_e over the paper's wheel-flat table, measured against meshes 4x finer in
    /// each direction (`fine_default_mesh_is_within_half_a_percent_of_a_4x_finer_mesh`,
    /// `docs/validation-tests.md`). Meant for the CG solver; the cells per case it gives are in
    /// `docs/user-guide.md`.
    fn default() -> Self {
        MeshSettings {
            cells_across: 24,
            edge_cells_across: 32,
            cells_along: 64,
            max_aspect: 4.0,
            margin: 0.1,
            cell_size_m: None,
        }
    }
}

impl MeshSettings {
    /// A coarse rule for the dense clarabel solver (16 across, 16 along, aspect <= 25): Hertz
    /// within 0.4 %, 200–1200 cells per case, but about 1 % stiff for a fresh flat in full
    /// contact.
    pub fn coarse() -> Self {
        MeshSettings {
            cells_across: 16,
            edge_cells_across: 16,
            cells_along: 16,
            max_aspect: 25.0,
            ..MeshSettings::default()
        }
    }
}

impl MeshSettings {
    /// Check every field before any work.
    pub fn validate(&self) -> Result<(), ContactError> {
        if !(4..=2000).contains(&self.cells_across) {
            return Err(ContactError::invalid(
                "mesh.cells_across",
                format!("{}; allowed 4 to 2000", self.cells_across),
            ));
        }
        if !(4..=2000).contains(&self.edge_cells_across) {
            return Err(ContactError::invalid(
                "mesh.edge_cells_across",
                format!("{}; allowed 4 to 2000", self.edge_cells_across),
            ));
        }
        if !(1..=20000).contains(&self.cells_along) {
            return Err(ContactError::invalid(
                "mesh.cells_along",
                format!("{}; allowed 1 to 20000", self.cells_along),
            ));
        }
        if !(self.max_aspect >= 1.0 && self.max_aspect <= 100.0) {
            return Err(ContactError::invalid(
                "mesh.max_aspect",
                format!("{}; allowed 1 to 100", self.max_aspect),
            ));
        }
        if !(self.margin >= 0.0 && self.margin <= 2.0) {
            return Err(ContactError::invalid(
                "mesh.margin",
                format!("{}; allowed 0 to 2", self.margin),
            ));
        }
        if let Some([dx, dy]) = self.cell_size_m {
            if !(dx > 0.0 && dy > 0.0 && dx.is_finite() && dy.is_finite()) {
                return Err(ContactError::invalid(
                    "--cell-size-m",
                    format!("[{dx}, {dy}] m; cell sizes must be positive, e.g. --cell-size-m 2e-4"),
                ));
            }
        }
        Ok(())
    }

    /// Cell size (dx, dy) for a patch of extents (ex, ey): `across` cells across the narrowest
    /// dimension, at least `along` (and `across`) cells along the longer one, and no cell
    /// with an aspect ratio above `max_aspect`. The override `cell_size_m` wins.
    pub fn cell_size_for(&self, patch_extents: (f64, f64), across: u32, along: u32) -> (f64, f64) {
        if let Some([dx, dy]) = self.cell_size_m {
            return (dx, dy);
        }
        let (ex, ey) = patch_extents;
        let narrow = ex.min(ey) / across as f64;
        let long = (ex.max(ey) / along.max(across) as f64).min(self.max_aspect * narrow);
        let narrow = narrow.min(self.max_aspect * long);
        if ex <= ey {
            (narrow, long)
        } else {
            (long, narrow)
        }
    }

    /// Cells across the narrowest dimension of a patch with or without a sharp edge in it
    /// (at an edge, never fewer than `cells_across`).
    pub fn across(&self, at_sharp_edge: bool) -> u32 {
        if at_sharp_edge {
            self.edge_cells_across.max(self.cells_across)
        } else {
            self.cells_across
        }
    }

    /// Cell size of the final mesh for a patch of `patch_extents`.
    pub fn final_cell_size(&self, patch_extents: (f64, f64), at_sharp_edge: bool) -> (f64, f64) {
        self.cell_size_for(patch_extents, self.across(at_sharp_edge), self.cells_along)
    }

    /// Cell size of the coarse locating solve: half the final counts (at least 8).
    pub fn coarse_cell_size(&self, patch_extents: (f64, f64)) -> (f64, f64) {
        let half = |n: u32| (n / 2).max(8);
        self.cell_size_for(
            patch_extents,
            half(self.cells_across),
            half(self.cells_along),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covering_grid_contains_the_box_and_is_centred() {
        let b = BoundingBox {
            x: [-0.013, 0.007],
            y: [-0.004, 0.004],
        };
        let g = Grid::covering(&b, 7e-4, 3e-4);
        let c = g.bounds();
        assert!(c.x[0] <= b.x[0] && c.x[1] >= b.x[1] && c.y[0] <= b.y[0] && c.y[1] >= b.y[1]);
        assert!((c.centre().0 - b.centre().0).abs() < 1e-15);
        assert!(
            (g.y(0) + g.y(g.ny - 1)).abs() < 1e-15,
            "a box symmetric in y gives symmetric rows"
        );
    }

    #[test]
    fn lattice_grids_of_two_boxes_share_their_cells_and_cover_them() {
        let (dx, dy, xa) = (6e-5, 7e-5, 1.3e-4);
        let small = BoundingBox {
            x: [-0.0071, 0.0069],
            y: [-0.0051, 0.0051],
        };
        let large = small.grown(0.37, 0.0, 0.0);
        let (a, b) = (
            Grid::on_lattice(&small, dx, dy, xa, 0.0),
            Grid::on_lattice(&large, dx, dy, xa, 0.0),
        );
        for g in [a, b] {
            let c = g.bounds();
            let bx = if g == a { small } else { large };
            // Covered to round-off (1e-12 of a cell).
            let e = 1e-12 * dx;
            assert!(
                c.x[0] <= bx.x[0] + e && c.x[1] >= bx.x[1] - e,
                "{c:?} {bx:?}"
            );
            assert!(
                c.y[0] <= bx.y[0] + e && c.y[1] >= bx.y[1] - e,
                "{c:?} {bx:?}"
            );
            // Centres on the lattice, and symmetric rows for a box symmetric in y.
            let k = (g.x0 - xa) / dx;
            assert!((k - k.round()).abs() < 1e-9, "x lattice offset {k}");
            assert!((g.y(0) + g.y(g.ny - 1)).abs() < 1e-12);
            assert!(g.nx as f64 <= ((bx.x[1] - bx.x[0]) / dx).ceil() + 1.0);
        }
        let shift = (a.x0 - b.x0) / dx;
        assert!(
            (shift - shift.round()).abs() < 1e-9,
            "same cells, shifted by {shift}"
        );
    }

    #[test]
    fn aligned_grid_puts_boundaries_on_both_edges() {
        let b = BoundingBox {
            x: [-0.05, 0.05],
            y: [-0.003, 0.003],
        };
        let edges = [-0.04635, 0.04635];
        let g = Grid::aligned(&b, 4.1e-3, 3e-4, &edges);
        for e in edges {
            let k = (e - (g.x0 - 0.5 * g.dx)) / g.dx;
            assert!(
                (k - k.round()).abs() < 1e-9,
                "edge {e} at cell fraction {k}"
            );
        }
        let c = g.bounds();
        assert!(c.x[0] <= b.x[0] && c.x[1] >= b.x[1]);
    }

    #[test]
    fn rule_resolves_the_narrow_dimension_and_caps_the_aspect() {
        let s = MeshSettings {
            max_aspect: 4.0,
            ..MeshSettings::default()
        };
        // A long thin patch: the aspect cap, not `along`, sets dx.
        let (dx, dy) = s.cell_size_for((0.09, 0.004), 20, 20);
        assert!((dy - 0.004 / 20.0).abs() < 1e-18);
        assert!((dx / dy - 4.0).abs() < 1e-12, "aspect capped");
        // A compact patch: `across` sets the narrow side, `along` the long one.
        let (dx, dy) = s.cell_size_for((0.010, 0.008), 20, 40);
        assert!((dy - 0.008 / 20.0).abs() < 1e-18 && (dx - 0.010 / 40.0).abs() < 1e-18);
        // Never a cell more elongated than the cap, in either direction.
        let (dx, dy) = s.cell_size_for((0.010, 0.009), 4, 400);
        assert!(dy / dx <= 4.0 + 1e-12, "{dx} {dy}");
    }
}
