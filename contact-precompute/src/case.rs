//! One (angle, load) contact case: the potential contact box found automatically, the mesh
//! chosen by the rule of [`MeshSettings`], the solve, and the per-case results.
//!
//! The box starts as the rigid interpenetration region at the Hertz approach of the round
//! wheel for the same load. A first solve on a coarse mesh locates the patch; the final mesh
//! resolves the located patch with `cells_across` cells across its narrowest dimension, inside
//! a margin. Whenever pressure reaches the box boundary, the box is enlarged and the case is
//! solved again; if the final patch is narrower than planned, it is re-meshed.
//!
//! Without the locating solve: a case with a prior (the finished lower loads of its angle, in
//! a sweep) takes its box and mesh from the predicted patch; so does a case with a fixed cell
//! size (`--cell-size-m`), from the Hertz approach, on cells of a fixed lattice. Either is
//! solved once unless pressure reaches the box edge. [`CaseSolution::solves`] counts them.

use crate::error::ContactError;
use crate::geometry::{ContactGeometry, RigidTouch};
use crate::hertz::HertzContact;
use crate::influence::InfluenceKernel;
use crate::mesh::{BoundingBox, Grid, MeshSettings};
use crate::problem::{ContactProblem, ContactSolution, ContactSolver};
use serde::{Deserialize, Serialize};
use tables::{CaseResult, Geometry};

/// Settings of the adaptive case solve. Every field has a documented default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CaseSettings {
    /// The mesh rule.
    pub mesh: MeshSettings,
    /// Most box enlargements before giving up. Default 8.
    pub max_enlargements: u32,
    /// Most re-meshes of an under-resolved patch. Default 3.
    pub max_remesh: u32,
    /// A cell is in contact when its pressure exceeds this fraction of the peak. Default 1e-6
    /// (the interior-point solution leaves ~1e-9 p_max on cells out of contact).
    pub contact_threshold: f64,
}

impl Default for CaseSettings {
    fn default() -> Self {
        CaseSettings {
            mesh: MeshSettings::default(),
            max_enlargements: 8,
            max_remesh: 3,
            contact_threshold: 1e-6,
        }
    }
}

impl CaseSettings {
    /// Check every field before any work.
    pub fn validate(&self) -> Result<(), ContactError> {
        self.mesh.validate()?;
        if self.max_enlargements > 64 {
            return Err(ContactError::invalid(
                "case.max_enlargements",
                format!("{}; allowed 0 to 64 (default 8)", self.max_enlargements),
            ));
        }
        if self.max_remesh > 64 {
            return Err(ContactError::invalid(
                "case.max_remesh",
                format!("{}; allowed 0 to 64 (default 3)", self.max_remesh),
            ));
        }
        if !(self.contact_threshold > 0.0 && self.contact_threshold < 0.1) {
            return Err(ContactError::invalid(
                "case.contact_threshold",
                format!("{}; allowed (0, 0.1)", self.contact_threshold),
            ));
        }
        Ok(())
    }
}

/// What the finished lower loads of the same angle say about a case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CasePrior {
    /// Predicted elastic approach (m).
    pub approach_m: f64,
    /// The loaded patch at the previous load, and the load ratio F / F_prev (>= 1).
    pub previous_patch: Option<(BoundingBox, f64)>,
}

/// Everything one case produced: the last problem and solution, and the table record.
#[derive(Clone, Debug)]
pub struct CaseSolution {
    /// The rigid first touch.
    pub touch: RigidTouch,
    /// The final contact problem.
    pub problem: ContactProblem,
    /// Its solution.
    pub solution: ContactSolution,
    /// The record stored in the table.
    pub result: CaseResult,
    /// Solves performed (locating, enlargements, re-meshes, final).
    pub solves: u32,
}

/// Largest Hertz semi-axis, as a fraction of the radius of curvature along it, for which a
/// load is accepted: the half-space model (and Hertz's) assumes a patch small against the
/// bodies' radii (Johnson, *Contact Mechanics*, §4.1).
pub const MAX_PATCH_TO_RADIUS: f64 = 0.1;

/// The wheel–rail pair, ready to solve cases: rigid geometry, Hertz data and contact modulus.
#[derive(Clone, Debug)]
pub struct ContactModel {
    geometry: ContactGeometry,
    hertz: HertzContact,
    effective_modulus: f64,
    /// Radii of curvature along x (the wheel's) and across (the smaller of the rail crown's
    /// and the wheel's transverse radius), m.
    radii: (f64, f64),
}

/// Cells in contact and their extent, from a solution.
struct Patch {
    bbox: BoundingBox,
    cells_x: usize,
    cells_y: usize,
    touches_boundary: [bool; 4], // x min, x max, y min, y max
}

impl ContactModel {
    /// Check `geometry` and prepare it.
    pub fn new(geometry: &Geometry) -> Result<Self, ContactError> {
        for (what, m) in [
            ("wheel", &geometry.wheel_material),
            ("rail", &geometry.rail_material),
        ] {
            if !(m.young_pa > 0.0 && m.young_pa.is_finite()) {
                return Err(ContactError::invalid(
                    "--young-pa",
                    format!(
                        "{what} Young's modulus {} Pa; must be > 0, e.g. 210e9",
                        m.young_pa
                    ),
                ));
            }
            if !(m.poisson > -1.0 && m.poisson < 0.5) {
                return Err(ContactError::invalid(
                    "--poisson",
                    format!("{what} Poisson's ratio {}; allowed (-1, 0.5)", m.poisson),
                ));
            }
        }
        let contact_geometry = ContactGeometry::new(geometry)?;
        // The ranges a table is checked against on reading: a sweep must not compute a table
        // that cannot be read.
        tables::validate::validate_geometry(geometry).map_err(|e| {
            let detail = match e {
                tables::TableError::Invalid(m) => m,
                other => other.to_string(),
            };
            let flag = [
                ("geometry.wheel_radius_m", "--wheel-radius-m"),
                (
                    "geometry.wheel_transverse_radius_m",
                    "--wheel-transverse-radius-m",
                ),
                ("geometry.rail_crown_radius_m", "--rail-crown-radius-m"),
                ("geometry.wheel_material.young_pa", "--young-pa"),
                ("geometry.wheel_material.poisson", "--poisson"),
                ("geometry.rail_material.young_pa", "--rail-young-pa"),
                ("geometry.rail_material.poisson", "--rail-poisson"),
                ("geometry.surface.Profile", "--profile-csv"),
                ("geometry.surface.RoundedFlat.depth_m", "--flat-depth-m"),
                ("geometry.surface", "--flat-length-m"),
            ]
            .iter()
            .find(|(key, _)| detail.starts_with(key))
            .map_or("geometry", |(_, flag)| flag);
            ContactError::invalid(flag, detail)
        })?;
        Ok(ContactModel {
            geometry: contact_geometry,
            hertz: HertzContact::for_round_wheel(geometry),
            effective_modulus: geometry.effective_modulus(),
            radii: (
                geometry.wheel_radius_m,
                geometry
                    .rail_crown_radius_m
                    .min(geometry.wheel_transverse_radius_m),
            ),
        })
    }

    /// The rigid geometry.
    pub fn geometry(&self) -> &ContactGeometry {
        &self.geometry
    }

    /// Hertz data of the round wheel.
    pub fn hertz(&self) -> &HertzContact {
        &self.hertz
    }

    /// Check that `load_n` is a load the half-space model can carry on this geometry: finite,
    /// positive, and small enough that the round wheel's Hertz patch stays within
    /// [`MAX_PATCH_TO_RADIUS`] of the radii of curvature (the wheel radius along x; the rail
    /// crown and the wheel's transverse radius across).
    pub fn check_load(&self, load_n: f64) -> Result<(), ContactError> {
        if !(load_n > 0.0 && load_n.is_finite()) {
            return Err(ContactError::invalid(
                "--load-n",
                format!("{load_n} N; the load must be > 0"),
            ));
        }
        let h = self.hertz.solve(load_n)?;
        let (along, across) = self.radii;
        let (fx, fy) = (h.semi_axis_x_m / along, h.semi_axis_y_m / across);
        if fx > MAX_PATCH_TO_RADIUS || fy > MAX_PATCH_TO_RADIUS {
            let (axis, semi, radius, name) = if fx >= fy {
                ("a", h.semi_axis_x_m, along, "the wheel radius")
            } else {
                (
                    "b",
                    h.semi_axis_y_m,
                    across,
                    "the rail crown (or transverse) radius",
                )
            };
            // F scales as a^3: the largest load with semi / radius = MAX_PATCH_TO_RADIUS.
            let largest = load_n * (MAX_PATCH_TO_RADIUS * radius / semi).powi(3);
            return Err(ContactError::invalid(
                "--load-n",
                format!(
                    "{load_n} N: the Hertz patch would have a semi-axis {axis} = {:.1} mm, {:.0} % \
                     of {name} {radius} m; the half-space model holds only while the patch is \
                     small against the radii (at most {:.0} %), i.e. up to about {largest:.3e} N \
                     on this geometry",
                    semi * 1e3,
                    100.0 * semi / radius,
                    100.0 * MAX_PATCH_TO_RADIUS
                ),
            ));
        }
        Ok(())
    }

    /// The contact problem on `grid` for the wheel at `touch` under `load_n`.
    pub fn problem(
        &self,
        touch: &RigidTouch,
        grid: Grid,
        load_n: f64,
        approach_scale_m: f64,
    ) -> ContactProblem {
        ContactProblem::new(
            grid,
            self.geometry.gap_on(touch, &grid),
            InfluenceKernel::new(&grid, self.effective_modulus),
            load_n,
            approach_scale_m,
        )
    }

    /// The patch expected for `prior` (for the cell size) and the box that should contain it.
    ///
    /// The patch is the rigid interpenetration at half the predicted approach (exact for
    /// Hertz, a^2 = R delta), joined with the previous load's patch grown as a Hertz patch,
    /// by (F/F_prev)^(1/3). The box also allows the faster growth of a line contact's width,
    /// (F/F_prev)^(1/2).
    fn predicted_patch(&self, touch: &RigidTouch, prior: &CasePrior) -> (BoundingBox, BoundingBox) {
        let rigid = self
            .geometry
            .interpenetration_box(touch, 0.5 * prior.approach_m);
        match prior.previous_patch {
            Some((previous, ratio)) if ratio >= 1.0 => (
                rigid.union(&previous.scaled(ratio.cbrt())),
                rigid.union(&previous.scaled(ratio.sqrt())),
            ),
            _ => (rigid, rigid),
        }
    }

    /// Solve the case (alpha rad, load N) with `solver`, from no prior knowledge.
    pub fn solve_case(
        &self,
        solver: &dyn ContactSolver,
        settings: &CaseSettings,
        alpha: f64,
        load_n: f64,
    ) -> Result<CaseSolution, ContactError> {
        self.solve_case_from(solver, settings, alpha, load_n, None)
    }

    /// Solve the case with what the finished lower loads of the same angle say about it
    /// (`prior`): the box and mesh come straight from the predicted patch, without the coarse
    /// locating solve, and the solver starts from the matching pressure. With `None` the case
    /// is located from the Hertz approach by a coarse solve first.
    ///
    /// With a fixed cell size (`mesh.cell_size_m`) the mesh does not depend on the patch, so a
    /// case without a prior is located from the Hertz approach of the round wheel for the same
    /// load instead (the patch is the rigid interpenetration at half of it, exact for Hertz),
    /// and solved once; the guard re-solves on an enlarged box only if pressure reaches its
    /// edge. Its cells lie on a fixed lattice ([`Grid::aligned_on_lattice`]), so the answer
    /// is that of [`ContactModel::solve_case_by_locating`] to the solver's tolerance.
    pub fn solve_case_from(
        &self,
        solver: &dyn ContactSolver,
        settings: &CaseSettings,
        alpha: f64,
        load_n: f64,
        prior: Option<&CasePrior>,
    ) -> Result<CaseSolution, ContactError> {
        self.check_load(load_n)?;
        let hertz_prior;
        let prior = match prior.filter(|p| p.approach_m > 0.0 && p.approach_m.is_finite()) {
            None if settings.mesh.cell_size_m.is_some() => {
                hertz_prior = CasePrior {
                    approach_m: self.hertz.solve(load_n)?.approach_m,
                    previous_patch: None,
                };
                Some(&hertz_prior)
            }
            other => other,
        };
        self.search_and_solve(solver, settings, alpha, load_n, prior)
    }

    /// Solve the case with the reference box search, whatever the mesh: a first solve on the
    /// rigid interpenetration box at the Hertz approach locates the patch, then the final
    /// mesh is solved (two solves at least). [`ContactModel::solve_case`] does the same for
    /// the automatic mesh, and locates a fixed-size mesh without that first solve.
    pub fn solve_case_by_locating(
        &self,
        solver: &dyn ContactSolver,
        settings: &CaseSettings,
        alpha: f64,
        load_n: f64,
    ) -> Result<CaseSolution, ContactError> {
        self.check_load(load_n)?;
        self.search_and_solve(solver, settings, alpha, load_n, None)
    }

    /// The adaptive box and mesh loop of [`ContactModel::solve_case_from`] (module docs).
    fn search_and_solve(
        &self,
        solver: &dyn ContactSolver,
        settings: &CaseSettings,
        alpha: f64,
        load_n: f64,
        prior: Option<&CasePrior>,
    ) -> Result<CaseSolution, ContactError> {
        if !alpha.is_finite() {
            return Err(ContactError::invalid(
                "--angle-deg",
                "the angle must be finite",
            ));
        }
        let touch = self.geometry.rigid_touch(alpha);
        let mesh = &settings.mesh;
        let edges = self.geometry.sharp_edges_x(&touch);
        let prior = prior.filter(|p| p.approach_m > 0.0 && p.approach_m.is_finite());
        let (mut grid, mut final_mesh, mut approach) = match prior {
            Some(prior) => {
                let (patch, bbox) = self.predicted_patch(&touch, prior);
                let (dx, dy) = mesh.final_cell_size(patch.extents(), holds_edge(&patch, &edges));
                let bbox = symmetric_in_y(&bbox.grown(mesh.margin, dx, dy));
                (
                    grid_of(mesh, &bbox, (dx, dy), &edges, &touch),
                    true,
                    prior.approach_m,
                )
            }
            None => {
                let d = self.hertz.solve(load_n)?.approach_m;
                let located = self.geometry.interpenetration_box(&touch, d);
                let (dx, dy) = mesh.coarse_cell_size(located.extents());
                (grid_of(mesh, &located, (dx, dy), &edges, &touch), false, d)
            }
        };
        let mut warm = prior.is_some();
        let (mut enlargements, mut remeshes, mut solves) = (0, 0, 0);
        loop {
            check_grid(&grid, solver, alpha, load_n)?;
            let problem = self.problem(&touch, grid, load_n, approach);
            let start = warm.then(|| start_pressure(&problem, approach));
            let solution = solver.solve(&problem, start.as_deref()).map_err(|f| {
                ContactError::SolverFailed {
                    solver: solver.kind().name(),
                    failure: f,
                    angle_deg: alpha.to_degrees(),
                    load_n,
                    cells: grid.len(),
                }
            })?;
            solves += 1;
            // Later solves of this case start from what this one found.
            approach = solution.approach_m;
            warm = true;
            let patch = patch_of(&grid, &solution.pressure_pa, settings.contact_threshold);
            if patch.touches_boundary.iter().any(|&t| t) {
                enlargements += 1;
                if enlargements > settings.max_enlargements {
                    return Err(ContactError::BoxDidNotSettle {
                        angle_deg: alpha.to_degrees(),
                        load_n,
                        attempts: enlargements as usize - 1,
                        cells: grid.len(),
                    });
                }
                grid = grid_of(
                    mesh,
                    &enlarged(&grid.bounds(), &patch.touches_boundary),
                    (grid.dx, grid.dy),
                    &edges,
                    &touch,
                );
                continue;
            }
            // Re-mesh a patch that came out narrower than planned by more than 15 %.
            let at_edge = holds_edge(&patch.bbox, &edges);
            let wanted = mesh.across(at_edge) as f64;
            let under_resolved = mesh.cell_size_m.is_none()
                && ((patch.cells_x.min(patch.cells_y)) as f64) < 0.85 * wanted;
            if !final_mesh || (under_resolved && remeshes < settings.max_remesh) {
                if final_mesh {
                    remeshes += 1;
                }
                final_mesh = true;
                let (dx, dy) = mesh.final_cell_size(patch.bbox.extents(), at_edge);
                let bbox = patch.bbox.grown(mesh.margin, dx, dy);
                grid = grid_of(mesh, &symmetric_in_y(&bbox), (dx, dy), &edges, &touch);
                continue;
            }
            let result = case_result(
                &problem,
                &solution,
                &touch,
                &patch,
                settings.contact_threshold,
            );
            return Ok(CaseSolution {
                touch,
                problem,
                solution,
                result,
                solves,
            });
        }
    }
}

/// The grid of cells of about `cell` covering `bbox`, with boundaries on the sharp `edges`:
/// for the automatic mesh centred on the box ([`Grid::aligned`]); for a fixed cell size on
/// the lattice through the rigid contact point ([`Grid::aligned_on_lattice`]).
fn grid_of(
    mesh: &MeshSettings,
    bbox: &BoundingBox,
    (dx, dy): (f64, f64),
    edges: &[f64],
    touch: &RigidTouch,
) -> Grid {
    if mesh.cell_size_m.is_some() {
        Grid::aligned_on_lattice(bbox, dx, dy, edges, (touch.x, 0.0))
    } else {
        Grid::aligned(bbox, dx, dy, edges)
    }
}

/// Refuse a grid with more cells than the solver takes (or that is not a grid at all) before
/// anything of its size is allocated.
fn check_grid(
    grid: &Grid,
    solver: &dyn ContactSolver,
    alpha: f64,
    load_n: f64,
) -> Result<(), ContactError> {
    let limit = solver.max_cells();
    let cells = grid.nx.checked_mul(grid.ny);
    let sane = grid.dx > 0.0 && grid.dy > 0.0 && grid.x0.is_finite() && grid.y0.is_finite();
    if sane && cells.is_some_and(|n| n <= limit) {
        return Ok(());
    }
    let count = cells.map_or_else(|| format!("{} x {}", grid.nx, grid.ny), |n| n.to_string());
    Err(ContactError::GridTooLarge {
        solver: solver.kind().name(),
        cells: count,
        dx: grid.dx,
        dy: grid.dy,
        limit,
        angle_deg: alpha.to_degrees(),
        load_n,
    })
}

/// A starting pressure for an approach `delta`: sqrt(max(0, delta/2 - h)), scaled by the
/// solver to the load. For Hertz contact this is the exact solution's shape (the patch is the
/// rigid interpenetration at delta/2, and p^2 is a paraboloid); elsewhere it is close.
fn start_pressure(problem: &ContactProblem, delta: f64) -> Vec<f64> {
    problem
        .gap_m
        .iter()
        .map(|h| (0.5 * delta - h).max(0.0).sqrt())
        .collect()
}

/// Whether one of the sharp-edge positions `edges` (x, m) lies in `patch`, or within a
/// tenth of its length of it.
fn holds_edge(patch: &BoundingBox, edges: &[f64]) -> bool {
    let pad = 0.1 * (patch.x[1] - patch.x[0]);
    edges
        .iter()
        .any(|&x| x >= patch.x[0] - pad && x <= patch.x[1] + pad)
}

/// The geometry is symmetric about y = 0: keep boxes symmetric so the rows are too.
fn symmetric_in_y(b: &BoundingBox) -> BoundingBox {
    let y = b.y[0].abs().max(b.y[1].abs());
    BoundingBox { x: b.x, y: [-y, y] }
}

/// Grow the sides the pressure reached by half the box extent.
fn enlarged(b: &BoundingBox, touching: &[bool; 4]) -> BoundingBox {
    let (ex, ey) = b.extents();
    let mut out = *b;
    if touching[0] {
        out.x[0] -= 0.5 * ex;
    }
    if touching[1] {
        out.x[1] += 0.5 * ex;
    }
    if touching[2] || touching[3] {
        out.y = [b.y[0] - 0.5 * ey, b.y[1] + 0.5 * ey];
    }
    out
}

fn patch_of(grid: &Grid, pressure: &[f64], threshold: f64) -> Patch {
    let pmax = pressure.iter().fold(0.0f64, |m, &p| m.max(p));
    let (mut ix0, mut ix1, mut iy0, mut iy1) = (usize::MAX, 0, usize::MAX, 0);
    for iy in 0..grid.ny {
        for ix in 0..grid.nx {
            if pressure[iy * grid.nx + ix] > threshold * pmax {
                ix0 = ix0.min(ix);
                ix1 = ix1.max(ix);
                iy0 = iy0.min(iy);
                iy1 = iy1.max(iy);
            }
        }
    }
    Patch {
        bbox: BoundingBox {
            x: [grid.x(ix0) - 0.5 * grid.dx, grid.x(ix1) + 0.5 * grid.dx],
            y: [grid.y(iy0) - 0.5 * grid.dy, grid.y(iy1) + 0.5 * grid.dy],
        },
        cells_x: ix1 + 1 - ix0,
        cells_y: iy1 + 1 - iy0,
        touches_boundary: [ix0 == 0, ix1 + 1 == grid.nx, iy0 == 0, iy1 + 1 == grid.ny],
    }
}

fn case_result(
    problem: &ContactProblem,
    solution: &ContactSolution,
    touch: &RigidTouch,
    patch: &Patch,
    contact_threshold: f64,
) -> CaseResult {
    let grid = &problem.grid;
    let p = &solution.pressure_pa;
    let pmax = p.iter().fold(0.0f64, |m, &v| m.max(v));
    let threshold = contact_threshold * pmax;
    let (mut sum, mut sx, mut sy, mut loaded) = (0.0, 0.0, 0.0, 0usize);
    for iy in 0..grid.ny {
        for ix in 0..grid.nx {
            let v = p[iy * grid.nx + ix];
            sum += v;
            sx += v * grid.x(ix);
            sy += v * grid.y(iy);
            if v > threshold {
                loaded += 1;
            }
        }
    }
    CaseResult {
        elastic_approach_m: solution.approach_m,
        total_approach_m: touch.rigid_drop + solution.approach_m,
        pressure_centre_x_m: sx / sum,
        pressure_centre_y_m: sy / sum,
        contact_area_m2: loaded as f64 * grid.cell_area(),
        max_pressure_pa: pmax,
        patch_x_m: patch.bbox.x,
        patch_y_m: patch.bbox.y,
        cells: grid.len() as u32,
        cell_size_m: [grid.dx, grid.dy],
        iterations: solution.iterations,
        complementarity_violation: problem.complementarity_violation(solution),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{CgSettings, CgSolver, QpSettings, QpSolver};
    use tables::WheelSurface;

    /// The clarabel tests run on the coarse mesh rule.
    fn qp_settings() -> CaseSettings {
        CaseSettings {
            mesh: MeshSettings::coarse(),
            ..CaseSettings::default()
        }
    }

    fn model(surface: WheelSurface) -> ContactModel {
        let mut g = Geometry::paper();
        g.surface = surface;
        ContactModel::new(&g).unwrap()
    }

    /// Semi-axes from the pressure's second moments: for p0 sqrt(1 - x^2/a^2 - y^2/b^2),
    /// the pressure-weighted mean of x^2 is a^2/5 (and of y^2, b^2/5).
    fn moment_semi_axes(case: &CaseSolution) -> (f64, f64) {
        let g = &case.problem.grid;
        let p = &case.solution.pressure_pa;
        let (cx, cy) = (
            case.result.pressure_centre_x_m,
            case.result.pressure_centre_y_m,
        );
        let (mut s, mut sxx, mut syy) = (0.0, 0.0, 0.0);
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let v = p[iy * g.nx + ix];
                s += v;
                sxx += v * (g.x(ix) - cx).powi(2);
                syy += v * (g.y(iy) - cy).powi(2);
            }
        }
        ((5.0 * sxx / s).sqrt(), (5.0 * syy / s).sqrt())
    }

    /// Differences of the pressures of two solutions of one case on grids of the same
    /// lattice: [largest, relative to the peak; summed, relative to the summed pressure]. A
    /// cell of `a` outside `b`'s grid counts against zero.
    fn pressure_difference(a: &CaseSolution, b: &CaseSolution) -> [f64; 2] {
        let (ga, gb) = (&a.problem.grid, &b.problem.grid);
        let (pa, pb) = (&a.solution.pressure_pa, &b.solution.pressure_pa);
        let at_b = |x: f64, y: f64| {
            let (jx, jy) = (((x - gb.x0) / gb.dx).round(), ((y - gb.y0) / gb.dy).round());
            let inside = jx >= 0.0 && jy >= 0.0 && jx < gb.nx as f64 && jy < gb.ny as f64;
            if inside {
                pb[jy as usize * gb.nx + jx as usize]
            } else {
                0.0
            }
        };
        let pmax = pa.iter().fold(0.0f64, |m, &p| m.max(p));
        let (mut worst, mut sum) = (0.0f64, 0.0);
        for iy in 0..ga.ny {
            for ix in 0..ga.nx {
                let d = (pa[iy * ga.nx + ix] - at_b(ga.x(ix), ga.y(iy))).abs();
                worst = worst.max(d / pmax);
                sum += d;
            }
        }
        [worst, sum / pa.iter().sum::<f64>()]
    }

    #[test]
    fn predicted_box_gives_the_located_pressures_for_hertz_and_flat_edges() {
        // Fixed cells: locating the box from the Hertz approach (one solve) and by a locating
        // solve (two) solve the same cells, so they agree to the solver's tolerance.
        let cg = CgSolver {
            settings: CgSettings {
                tolerance: 1e-10,
                ..CgSettings::default()
            },
        };
        let mut s = CaseSettings::default();
        s.mesh.cell_size_m = Some([2.5e-4, 2e-4]);
        let flat = WheelSurface::FreshFlat { length_m: 0.0927 };
        for (surface, alpha_deg, load) in [
            (WheelSurface::Round, 0.0, 1e5),
            (flat.clone(), 0.0, 5e4),
            (flat.clone(), 3.0, 1e5),
            (flat, 5.3, 2e5),
        ] {
            let m = model(surface.clone());
            let alpha = f64::to_radians(alpha_deg);
            let new = m.solve_case(&cg, &s, alpha, load).unwrap();
            let old = m.solve_case_by_locating(&cg, &s, alpha, load).unwrap();
            let (dn, dl) = (new.solution.approach_m, old.solution.approach_m);
            let [dp, dp1] = pressure_difference(&new, &old);
            let [dq, dq1] = pressure_difference(&old, &new);
            let (dp, dp1) = (dp.max(dq), dp1.max(dq1));
            println!(
                "{surface:?} {alpha_deg} deg {load} N: {} vs {} solves, {} vs {} cells, \
                 delta {:.1e}, p max {dp:.1e}, p sum {dp1:.1e}",
                new.solves,
                old.solves,
                new.result.cells,
                old.result.cells,
                dn / dl - 1.0,
            );
            assert!(new.solves <= old.solves, "{} vs {}", new.solves, old.solves);
            assert!((dn / dl - 1.0).abs() < 1e-7, "approach {dn} vs {dl}");
            assert!(
                dp < 2e-5 && dp1 < 3e-6,
                "pressures differ by {dp} of the peak, {dp1} in sum"
            );
        }
        // The round wheel (Hertz) takes one solve instead of two.
        let m = model(WheelSurface::Round);
        assert_eq!(m.solve_case(&cg, &s, 0.0, 1e5).unwrap().solves, 1);
    }

    #[test]
    fn round_wheel_matches_hertz_within_1pct_at_100kn() {
        let m = model(WheelSurface::Round);
        let hertz = m.hertz().solve(1e5).unwrap();
        let case = m
            .solve_case(&QpSolver::default(), &qp_settings(), 0.0, 1e5)
            .unwrap();
        let (a, b) = moment_semi_axes(&case);
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        println!(
            "Hertz 100 kN, {} cells: delta {:+.3} %, a {:+.3} %, b {:+.3} %, p0 {:+.3} %",
            case.result.cells,
            100.0 * (case.result.elastic_approach_m / hertz.approach_m - 1.0),
            100.0 * (a / hertz.semi_axis_x_m - 1.0),
            100.0 * (b / hertz.semi_axis_y_m - 1.0),
            100.0 * (case.result.max_pressure_pa / hertz.max_pressure_pa - 1.0)
        );
        assert!(
            rel(case.result.elastic_approach_m, hertz.approach_m) < 0.01,
            "{:?}",
            case.result
        );
        assert!(
            rel(a, hertz.semi_axis_x_m) < 0.01,
            "a = {a}, Hertz {}",
            hertz.semi_axis_x_m
        );
        assert!(
            rel(b, hertz.semi_axis_y_m) < 0.01,
            "b = {b}, Hertz {}",
            hertz.semi_axis_y_m
        );
        assert!(rel(case.result.max_pressure_pa, hertz.max_pressure_pa) < 0.01);
    }

    #[test]
    fn crowned_tread_on_a_softer_rail_matches_hertz_within_1pct() {
        // A transverse wheel radius and two materials change A, B and E*; Hertz follows.
        let mut g = Geometry::paper();
        g.surface = WheelSurface::Round;
        g.wheel_transverse_radius_m = 0.4;
        g.rail_material = tables::Material {
            young_pa: 180e9,
            poisson: 0.27,
        };
        let m = ContactModel::new(&g).unwrap();
        let hertz = m.hertz().solve(6e4).unwrap();
        let case = m
            .solve_case(&QpSolver::default(), &qp_settings(), 0.0, 6e4)
            .unwrap();
        let (a, b) = moment_semi_axes(&case);
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        assert!(rel(case.result.elastic_approach_m, hertz.approach_m) < 0.01);
        assert!(rel(a, hertz.semi_axis_x_m) < 0.01 && rel(b, hertz.semi_axis_y_m) < 0.01);
        assert!(rel(case.result.max_pressure_pa, hertz.max_pressure_pa) < 0.01);
    }

    #[test]
    fn pressures_carry_the_load_and_satisfy_complementarity() {
        let m = model(WheelSurface::FreshFlat { length_m: 0.0927 });
        for &(alpha_deg, load) in &[(0.0, 5e4), (2.5, 1e5), (-4.0, 2e4), (7.0, 1.5e5)] {
            let case = m
                .solve_case(
                    &QpSolver::default(),
                    &qp_settings(),
                    f64::to_radians(alpha_deg),
                    load,
                )
                .unwrap();
            let area = case.problem.grid.cell_area();
            let total: f64 = case.solution.pressure_pa.iter().map(|p| p * area).sum();
            assert!(
                (total / load - 1.0).abs() < 1e-8,
                "equilibrium at {alpha_deg} deg: {total} N"
            );
            assert!(case.solution.pressure_pa.iter().all(|&p| p >= 0.0));
            assert!(
                case.result.complementarity_violation < 1e-4,
                "{:?}",
                case.result
            );
            assert!(case.result.elastic_approach_m > 0.0);
        }
    }

    #[test]
    fn fresh_flat_results_are_mirror_symmetric_in_alpha() {
        let m = model(WheelSurface::FreshFlat { length_m: 0.0927 });
        let s = qp_settings();
        let a = m
            .solve_case(&QpSolver::default(), &s, 3f64.to_radians(), 8e4)
            .unwrap()
            .result;
        let b = m
            .solve_case(&QpSolver::default(), &s, (-3f64).to_radians(), 8e4)
            .unwrap()
            .result;
        assert!((a.elastic_approach_m / b.elastic_approach_m - 1.0).abs() < 1e-8);
        assert!((a.pressure_centre_x_m + b.pressure_centre_x_m).abs() < 1e-9);
        assert!(a.pressure_centre_y_m.abs() < 1e-12 && b.pressure_centre_y_m.abs() < 1e-12);
    }

    #[test]
    fn halving_the_round_wheel_mesh_changes_the_approach_by_under_half_a_percent() {
        let m = model(WheelSurface::Round);
        let mut s = qp_settings();
        s.mesh.cells_across = 8;
        let coarse = m
            .solve_case(&QpSolver::default(), &s, 0.0, 1e5)
            .unwrap()
            .result;
        s.mesh.cells_across = 16;
        let fine = m
            .solve_case(&QpSolver::default(), &s, 0.0, 1e5)
            .unwrap()
            .result;
        let change = (coarse.elastic_approach_m / fine.elastic_approach_m - 1.0).abs();
        println!(
            "round wheel 100 kN, 8 -> 16 cells across: delta changes {:.3} %",
            100.0 * change
        );
        assert!(change < 0.005, "{change}");
    }

    #[test]
    fn the_narrowest_patch_dimension_gets_the_requested_cells() {
        let m = model(WheelSurface::FreshFlat { length_m: 0.0927 });
        let case = m
            .solve_case(&QpSolver::default(), &qp_settings(), 0.0, 1e5)
            .unwrap();
        let r = case.result;
        let across_y = ((r.patch_y_m[1] - r.patch_y_m[0]) / r.cell_size_m[1]).round() as u32;
        assert!(
            across_y + 1 >= 16,
            "{across_y} cells across the 2b of a flat in full contact"
        );
    }

    #[test]
    fn a_solver_that_stops_early_is_an_error_naming_the_status() {
        let m = model(WheelSurface::Round);
        let solver = QpSolver {
            settings: QpSettings {
                max_iter: 2,
                ..QpSettings::default()
            },
        };
        let e = m.solve_case(&solver, &qp_settings(), 0.0, 1e5).unwrap_err();
        assert!(e.to_string().contains("MaxIterations (2)"), "{e}");
        let shown = crate::hints::render(&e, crate::hints::Front::CommandLine);
        assert!(shown.contains("raise qp.max_iter"), "{shown}");
    }
}
