//! The finite-element reference model of the whole track (SPEC §6: "an FE reference model of
//! the same track (Timoshenko beam elements, 16 per sleeper bay)"): what users would otherwise
//! build, against which the modal model is validated (SPEC §7).
//!
//! # Model
//! - **Rails**: both rails of length L_r ([`TrackSettings::rail_length_m`]), free at both ends,
//!   meshed with IIE Timoshenko elements ([`element::timoshenko_stiffness`],
//!   [`element::timoshenko_mass`]): `elements_per_bay` equal elements between neighbouring
//!   sleepers, so that every sleeper position x = b_s is a node, and, if the track has an
//!   overhang, ⌈overhang / (D_s / elements_per_bay)⌉ equal elements beyond the first and the
//!   last sleeper. Both rails share the node positions.
//! - **Sleepers**: Euler–Bernoulli Hermite elements on the consistent Winkler foundation
//!   k_w ∫NᵀN ([`element::euler_stiffness`], [`element::winkler_foundation`]; k_w =
//!   `track.ballast.stiffness_n_per_m2`, along the whole sleeper as in
//!   [`crate::track::sleeper_modes`]), `sleeper_elements` in all (default 12), split over the three
//!   segments [−L_s/2, −d_r], [−d_r, d_r], [d_r, L_s/2] in proportion to their lengths (at least
//!   one each) so that both rail seats y = ∓d_r are nodes. y is measured from the sleeper's
//!   centre, rail 0 (the right rail) sits at y = −d_r, rail 1 at y = +d_r.
//! - **Railpads**: linear springs k_p (and dashpots c_p in C) between the rail's node at
//!   x = b_s and the sleeper's node at its rail seat: (k_p, c_p) = [`Railpad::linear_coefficients`],
//!   i.e. the tangent about the unloaded pad. Nonlinear pad and ballast laws are not represented
//!   (a caller who needs them adds them as external forces, as the modal model does).
//! - **Damping matrix** C: the pad dashpots plus the consistent distributed ballast damping
//!   c_w ∫NᵀN on every sleeper. The rail's modal damping ratio `track.rail_damping_ratio` has no
//!   FE counterpart and is not represented (Table 1 gives 0).
//!
//! # DOF ordering and solver
//! Every node has two DOFs (w, θ), w positive up. The DOFs are numbered along x, one rail
//! station (node position) after the other: at station i come rail 0's (w, θ) and rail 1's
//! (w, θ); at a sleeper station the sleeper's nodes are split in two halves, the half at y < 0
//! numbered just before the rail DOFs and the other half just after. A rail element then spans
//! at most half a sleeper, and the half-bandwidth stays small (19 for the benchmark with 12
//! sleeper elements, whatever the number of elements per bay): K, M and C are stored as
//! [`SymBandMatrix`] and K is factored once with the banded LDLᵀ of [`crate::numeric::band`]
//! (K is symmetric positive definite: every rail is held by several pads, every sleeper by the
//! ballast). For the benchmark (51 sleepers, 16 elements per bay) that is 4 530 DOFs and a
//! factorisation of about 0.8 M multiply-adds (n b² / 2).
//!
//! # Static solve and the displacement under a load
//! [`TrackFe::static_solve`] solves K u = F for vertical point loads at arbitrary rail positions
//! ([`RailLoad`]; loads between nodes are distributed with the element's IIE shape functions, the
//! work-equivalent load vector). Because the rail carries no distributed load between its nodes
//! and the IIE element solves the homogeneous static Timoshenko equations exactly, the nodal
//! values are exact for the rail whatever the number of elements; only the field *inside* an
//! element that carries a point load is not a homogeneous solution. [`TrackStatic::rail_displacement`]
//! therefore adds to the shape-function interpolation the exact response of that element,
//! clamped at both ends, to its point load (two IIE sub-elements meeting at the load, which is
//! also exact): the rail deflection under a load is then exact for the Timoshenko rail on
//! this support, independently of the rail mesh. The plain interpolation is available as
//! [`TrackStatic::rail_displacement_interpolated`]. The remaining discretisation error is the
//! sleepers' (Hermite elements with a consistent foundation), measured in the tests.
//!
//! # Against the modal model (SPEC §7, measured)
//! Benchmark track, one wheelset at rest with P₀ = 74.6 kN per wheel, FE with 16 elements per
//! bay and 12 per sleeper: the FE rail deflection under the wheel is 0.7098 mm mid-bay (between
//! sleepers 26 and 27) and 0.6704 mm above sleeper 26. The modal model with the benchmark's 90
//! rail modes and its static correction ([`crate::model::residual_flexibility`], the default) is
//! within 0.039 % at 11 points across the bay (the 5 sleeper modes' truncation, 0.031 % with 7;
//! with 10 rail modes too). Without the correction (`track.rail_static_correction = false`, the paper's
//! plain modal rail) it gives 0.6807 mm (−4.09 %) and 0.6646 mm (−0.86 %): the rail's shear
//! deflection under a point load converges like 1/N in the modal series (174 modes, all
//! those below the Timoshenko critical frequency: −1.19 % / −0.46 %; a shear-stiff rail:
//! −0.78 % / −0.11 % at 90 modes); see the tests `modal_truncation_study` and
//! `modal_static_deflection_matches_fe_across_a_bay`.
//!
//! # For the dynamic use
//! K, M and C are assembled for a time-domain or frequency-domain reference; a moving wheel
//! between nodes uses the same clamped-element correction for its contact-point displacement
//! (the element's internal static flexibility, [`TrackFe::clamped_element_response`]), or the
//! FE contact point is stiffer than the rail (−0.57 % in the deflection mid-element with 15
//! elements per bay). The time-domain model is [`crate::fe::dynamic`].

use crate::error::{NumericalFailure, Stage};
use crate::fe::element::{self, ElementMatrix};
use crate::numeric::band::{Ldlt, SymBandMatrix};
use crate::run::scenario::DEFAULT_SLEEPER_ELEMENTS;
use crate::track::beam::BeamSection;
use crate::track::railpad::Railpad;
use crate::track::TrackSettings;
use crate::SimError;

/// A vertical point load on a rail: a wheel at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailLoad {
    /// Rail 0 (right, y = −d_r) or 1 (left, y = +d_r).
    pub rail: usize,
    /// Position along the rail, 0 ≤ x ≤ L_r (m).
    pub x_m: f64,
    /// Load pressing the rail **down** (N): a wheel's contact force F_c ≥ 0 (the sign of the
    /// modal model's `Forces::contact_n`). The force on the rail is −load_n in z-up terms.
    pub load_n: f64,
}

/// A point of a rail in the FE mesh ([`TrackFe::rail_point`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailPoint {
    /// Rail element index (along x).
    pub element: usize,
    /// Local coordinate ξ ∈ [0, 1] in the element.
    pub xi: f64,
    /// The element's DOFs (w₁, θ₁, w₂, θ₂).
    pub dofs: [usize; 4],
    /// The IIE displacement shape functions at ξ.
    pub shape: [f64; 4],
}

/// The assembled FE track: K, M, C and the factored K.
#[derive(Clone, Debug)]
pub struct TrackFe {
    rail: BeamSection,
    sleeper: BeamSection,
    sleeper_count: usize,
    elements_per_bay: usize,
    /// Rail node positions x (m), shared by both rails.
    rail_x: Vec<f64>,
    /// Station (rail node index) of each sleeper.
    sleeper_station: Vec<usize>,
    /// Sleeper node positions y (m, from the centre).
    sleeper_y: Vec<f64>,
    /// Sleeper node index of rail r's seat.
    seat_node: [usize; 2],
    /// w DOF of rail r at station i: `rail_dof[2 i + r]` (θ is the next DOF).
    rail_dof: Vec<usize>,
    /// w DOF of node j of sleeper s: `sleeper_dof[s n + j]` (θ is the next DOF).
    sleeper_dof: Vec<usize>,
    pad_stiffness: f64,
    pad_damping: f64,
    ballast_stiffness: f64,
    ballast_damping: f64,
    stiffness: SymBandMatrix,
    mass: SymBandMatrix,
    damping: SymBandMatrix,
    factor: Ldlt,
}

/// An element's DOFs and kind, for the bandwidth scan and the assembly.
enum Piece {
    Rail { dofs: [usize; 4], length: f64 },
    Sleeper { dofs: [usize; 4], length: f64 },
    Pad { rail_w: usize, seat_w: usize },
}

impl TrackFe {
    /// The FE model of `track` with `elements_per_bay` rail elements per sleeper bay
    /// ([`DEFAULT_ELEMENTS_PER_BAY`](crate::run::scenario::DEFAULT_ELEMENTS_PER_BAY) = 16) and
    /// [`DEFAULT_SLEEPER_ELEMENTS`] per sleeper.
    pub fn new(track: &TrackSettings, elements_per_bay: usize) -> Result<Self, SimError> {
        Self::with_sleeper_elements(track, elements_per_bay, DEFAULT_SLEEPER_ELEMENTS)
    }

    /// As [`TrackFe::new`] with `sleeper_elements` (≥ 3) elements per sleeper.
    pub fn with_sleeper_elements(
        track: &TrackSettings,
        elements_per_bay: usize,
        sleeper_elements: usize,
    ) -> Result<Self, SimError> {
        track.validate()?;
        if !(1..=1000).contains(&elements_per_bay) {
            return Err(SimError::invalid(
                "fe elements per sleeper bay",
                format!("{elements_per_bay}; allowed 1 to 1000 (the paper's FE model: 16)"),
            ));
        }
        if !(3..=1000).contains(&sleeper_elements) {
            return Err(SimError::invalid(
                "fe elements per sleeper",
                format!(
                    "{sleeper_elements}; allowed 3 to 1000 (the rail seats must be nodes: at \
                     least one element outside each seat and one between them)"
                ),
            ));
        }
        let (k_pad, c_pad) = Railpad::new(&track.railpad)?.linear_coefficients();
        let rail_x = rail_nodes(track, elements_per_bay);
        let n_overhang = rail_x
            .iter()
            .take_while(|&&x| x < track.overhang_m * (1.0 - 1e-12))
            .count();
        let sleeper_station: Vec<usize> = (0..track.sleepers)
            .map(|s| n_overhang + s * elements_per_bay)
            .collect();
        let (sleeper_y, seat_node) = sleeper_nodes(track, sleeper_elements);

        // DOF numbering (module docs): along x, sleeper halves around the rail DOFs.
        let n_st = rail_x.len();
        let n_sn = sleeper_y.len();
        let split = sleeper_y.iter().take_while(|&&y| y < 0.0).count();
        let mut rail_dof = vec![0; 2 * n_st];
        let mut sleeper_dof = vec![0; track.sleepers * n_sn];
        let mut next = 0;
        let mut s_next = 0;
        for i in 0..n_st {
            let here = (s_next < track.sleepers && sleeper_station[s_next] == i).then_some(s_next);
            if let Some(s) = here {
                for j in 0..split {
                    sleeper_dof[s * n_sn + j] = next;
                    next += 2;
                }
            }
            for r in 0..2 {
                rail_dof[2 * i + r] = next;
                next += 2;
            }
            if let Some(s) = here {
                for j in split..n_sn {
                    sleeper_dof[s * n_sn + j] = next;
                    next += 2;
                }
                s_next += 1;
            }
        }
        let n = next;

        let mut pieces = Vec::new();
        for r in 0..2 {
            for e in 0..n_st - 1 {
                let (a, b) = (rail_dof[2 * e + r], rail_dof[2 * (e + 1) + r]);
                pieces.push(Piece::Rail {
                    dofs: [a, a + 1, b, b + 1],
                    length: rail_x[e + 1] - rail_x[e],
                });
            }
        }
        for s in 0..track.sleepers {
            for j in 0..n_sn - 1 {
                let (a, b) = (sleeper_dof[s * n_sn + j], sleeper_dof[s * n_sn + j + 1]);
                pieces.push(Piece::Sleeper {
                    dofs: [a, a + 1, b, b + 1],
                    length: sleeper_y[j + 1] - sleeper_y[j],
                });
            }
            for (r, &seat) in seat_node.iter().enumerate() {
                pieces.push(Piece::Pad {
                    rail_w: rail_dof[2 * sleeper_station[s] + r],
                    seat_w: sleeper_dof[s * n_sn + seat],
                });
            }
        }
        let span = |d: &[usize]| d.iter().max().unwrap() - d.iter().min().unwrap();
        let bw = pieces
            .iter()
            .map(|p| match p {
                Piece::Rail { dofs, .. } | Piece::Sleeper { dofs, .. } => span(dofs),
                Piece::Pad { rail_w, seat_w } => span(&[*rail_w, *seat_w]),
            })
            .max()
            .unwrap_or(0);

        let (k_w, c_w) = (
            track.ballast.stiffness_n_per_m2,
            track.ballast.damping_n_s_per_m2,
        );
        let sl = &track.sleeper;
        let mut kk = SymBandMatrix::zeros(n, bw);
        let mut mm = SymBandMatrix::zeros(n, bw);
        let mut cc = SymBandMatrix::zeros(n, bw);
        for p in &pieces {
            match *p {
                Piece::Rail { dofs, length } => {
                    kk.add_element(&dofs, &element::timoshenko_stiffness(&track.rail, length));
                    mm.add_element(&dofs, &element::timoshenko_mass(&track.rail, length));
                }
                Piece::Sleeper { dofs, length } => {
                    let ke = add(
                        element::euler_stiffness(sl.bending_stiffness(), length),
                        element::winkler_foundation(k_w, length),
                    );
                    kk.add_element(&dofs, &ke);
                    mm.add_element(&dofs, &element::euler_mass(sl.mass_per_length(), length));
                    cc.add_element(&dofs, &element::winkler_foundation(c_w, length));
                }
                Piece::Pad { rail_w, seat_w } => {
                    let d = [rail_w, seat_w];
                    kk.add_element(&d, &[[k_pad, -k_pad], [-k_pad, k_pad]]);
                    cc.add_element(&d, &[[c_pad, -c_pad], [-c_pad, c_pad]]);
                }
            }
        }
        let factor = Ldlt::factor(&kk).map_err(|e| {
            SimError::numerical(
                Stage::FeTrack,
                NumericalFailure::NotPositiveDefinite {
                    pivot: Some(e.index),
                },
                format!(
                    "the stiffness matrix is not positive definite (pivot {}); the track \
                     must be supported (positive pad and ballast stiffness)",
                    e.index
                ),
            )
        })?;
        Ok(TrackFe {
            rail: track.rail.clone(),
            sleeper: track.sleeper.clone(),
            sleeper_count: track.sleepers,
            elements_per_bay,
            rail_x,
            sleeper_station,
            sleeper_y,
            seat_node,
            rail_dof,
            sleeper_dof,
            pad_stiffness: k_pad,
            pad_damping: c_pad,
            ballast_stiffness: k_w,
            ballast_damping: c_w,
            stiffness: kk,
            mass: mm,
            damping: cc,
            factor,
        })
    }

    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.stiffness.dim()
    }

    /// Half-bandwidth of K, M and C.
    pub fn half_bandwidth(&self) -> usize {
        self.stiffness.half_bandwidth()
    }

    /// Number of sleepers.
    pub fn sleeper_count(&self) -> usize {
        self.sleeper_count
    }

    /// Rail elements per sleeper bay.
    pub fn elements_per_bay(&self) -> usize {
        self.elements_per_bay
    }

    /// Stiffness matrix K.
    pub fn stiffness(&self) -> &SymBandMatrix {
        &self.stiffness
    }

    /// Consistent mass matrix M.
    pub fn mass(&self) -> &SymBandMatrix {
        &self.mass
    }

    /// Damping matrix C: pad dashpots and distributed ballast damping (module docs).
    pub fn damping(&self) -> &SymBandMatrix {
        &self.damping
    }

    /// The LDLᵀ factor of K.
    pub fn stiffness_factor(&self) -> &Ldlt {
        &self.factor
    }

    /// Linear railpad stiffness and damping (k_p, c_p) used.
    pub fn railpad_coefficients(&self) -> (f64, f64) {
        (self.pad_stiffness, self.pad_damping)
    }

    /// Ballast (Winkler) modulus and damping (k_w, c_w) used, per unit sleeper length.
    pub fn ballast_coefficients(&self) -> (f64, f64) {
        (self.ballast_stiffness, self.ballast_damping)
    }

    /// The rail's cross-section and material.
    pub fn rail_section(&self) -> &BeamSection {
        &self.rail
    }

    /// Rail node positions x (m), shared by both rails.
    pub fn rail_node_x(&self) -> &[f64] {
        &self.rail_x
    }

    /// Sleeper node positions y (m, from the sleeper's centre).
    pub fn sleeper_node_y(&self) -> &[f64] {
        &self.sleeper_y
    }

    /// Rail node index (station) at sleeper `s` (0-based).
    pub fn sleeper_station(&self, s: usize) -> usize {
        self.sleeper_station[s]
    }

    /// Sleeper node index of rail `r`'s seat.
    pub fn seat_node(&self, r: usize) -> usize {
        self.seat_node[r]
    }

    /// DOF of the displacement w of rail `r` at node `node` (the rotation θ is the next DOF).
    pub fn rail_w_dof(&self, r: usize, node: usize) -> usize {
        self.rail_dof[2 * node + r]
    }

    /// DOF of the displacement w of sleeper `s` at node `node` (θ is the next DOF).
    pub fn sleeper_w_dof(&self, s: usize, node: usize) -> usize {
        self.sleeper_dof[s * self.sleeper_y.len() + node]
    }

    /// The rail element containing `x` (clamped to the rail) and the local ξ ∈ [0, 1].
    pub(crate) fn rail_element(&self, x: f64) -> (usize, f64) {
        let ne = self.rail_x.len() - 1;
        let e = self
            .rail_x
            .partition_point(|&xn| xn <= x)
            .saturating_sub(1)
            .min(ne - 1);
        let (x0, x1) = (self.rail_x[e], self.rail_x[e + 1]);
        (e, ((x - x0) / (x1 - x0)).clamp(0.0, 1.0))
    }

    /// The four DOFs of element `e` of rail `r`.
    pub(crate) fn rail_element_dofs(&self, r: usize, e: usize) -> [usize; 4] {
        let (a, b) = (self.rail_w_dof(r, e), self.rail_w_dof(r, e + 1));
        [a, a + 1, b, b + 1]
    }

    /// The IIE displacement shape functions of rail element `e` at ξ.
    fn rail_shape(&self, e: usize, xi: f64) -> [f64; 4] {
        let l = self.rail_x[e + 1] - self.rail_x[e];
        element::iie_shape_functions(element::shear_parameter(&self.rail, l), l, xi)[0]
    }

    /// Where `x` (clamped to the rail) falls on rail `r`: its element, the element's four DOFs
    /// (w, θ at both nodes) and the IIE displacement shape functions there. The work-equivalent
    /// load of a force P (z up) at `x` is P · `shape` on `dofs`, and the interpolated
    /// displacement is `shape` · `u[dofs]` ([`TrackFe::load_vector`],
    /// [`TrackStatic::rail_displacement_interpolated`]).
    pub fn rail_point(&self, r: usize, x: f64) -> RailPoint {
        let (element, xi) = self.rail_element(x);
        RailPoint {
            element,
            xi,
            dofs: self.rail_element_dofs(r, element),
            shape: self.rail_shape(element, xi),
        }
    }

    /// The clamped-element part of the rail displacement (m, z up) at `x` under a point force
    /// `force` (N, z up) at `x_load` on the same rail: the response of the loaded element,
    /// clamped at both ends, that the shape-function interpolation misses (module docs,
    /// [`TrackStatic::rail_displacement`]). Zero unless `x` and `x_load` lie in the same
    /// element.
    pub fn clamped_element_response(&self, x_load: f64, force: f64, x: f64) -> f64 {
        let (e, xi) = self.rail_element(x);
        let (el, xl) = self.rail_element(x_load);
        if e != el {
            return 0.0;
        }
        let l = self.rail_x[e + 1] - self.rail_x[e];
        clamped_point_load_response(&self.rail, l, xl, force, xi)
    }

    fn check_load(&self, load: &RailLoad) -> Result<(), SimError> {
        let len = *self.rail_x.last().unwrap();
        if load.rail > 1 {
            return Err(SimError::invalid(
                "fe rail load",
                format!("rail {}; the track has rails 0 and 1", load.rail),
            ));
        }
        if !(load.x_m >= 0.0 && load.x_m <= len) {
            return Err(SimError::invalid(
                "fe rail load",
                format!("x = {} m is off the {len} m rail", load.x_m),
            ));
        }
        if !load.load_n.is_finite() {
            return Err(SimError::invalid(
                "fe rail load",
                format!("{} N; must be finite", load.load_n),
            ));
        }
        Ok(())
    }

    /// The work-equivalent load vector F (z-up) of `loads`: each load's −load_n distributed on
    /// its element's DOFs with the IIE displacement shape functions.
    pub fn load_vector(&self, loads: &[RailLoad]) -> Result<Vec<f64>, SimError> {
        let mut f = vec![0.0; self.dofs()];
        for load in loads {
            self.check_load(load)?;
            let (e, xi) = self.rail_element(load.x_m);
            let nw = self.rail_shape(e, xi);
            for (d, n) in self.rail_element_dofs(load.rail, e).iter().zip(nw) {
                f[*d] -= load.load_n * n;
            }
        }
        Ok(f)
    }

    /// Solve K u = F for the point loads `loads` (static, linear).
    pub fn static_solve(&self, loads: &[RailLoad]) -> Result<TrackStatic<'_>, SimError> {
        let mut u = self.load_vector(loads)?;
        self.factor.solve_in_place(&mut u);
        Ok(TrackStatic {
            fe: self,
            u,
            loads: loads.to_vec(),
        })
    }
}

/// A static FE solution: the DOF vector u and the loads that produced it.
#[derive(Clone, Debug)]
pub struct TrackStatic<'a> {
    fe: &'a TrackFe,
    u: Vec<f64>,
    loads: Vec<RailLoad>,
}

impl TrackStatic<'_> {
    /// The DOF vector u (m, rad), numbered as in [`TrackFe`].
    pub fn displacements(&self) -> &[f64] {
        &self.u
    }

    /// Rail `r`'s displacement at `x` (m, z up), exact under the loads for the Timoshenko rail
    /// on this support (module docs): the IIE interpolation of the nodal values plus, in an
    /// element that carries a load, that element's clamped–clamped response to it.
    pub fn rail_displacement(&self, r: usize, x: f64) -> f64 {
        let (e, xi) = self.fe.rail_element(x);
        let l = self.fe.rail_x[e + 1] - self.fe.rail_x[e];
        let mut w = self.rail_displacement_interpolated(r, x);
        for load in self.loads.iter().filter(|p| p.rail == r) {
            let (el, xl) = self.fe.rail_element(load.x_m);
            if el == e {
                w += clamped_point_load_response(&self.fe.rail, l, xl, -load.load_n, xi);
            }
        }
        w
    }

    /// Rail `r`'s displacement at `x` (m, z up) by the IIE shape functions of the nodal values
    /// only (the FE field; inside a loaded element it misses the clamped–clamped part).
    pub fn rail_displacement_interpolated(&self, r: usize, x: f64) -> f64 {
        let (e, xi) = self.fe.rail_element(x);
        let nw = self.fe.rail_shape(e, xi);
        let d = self.fe.rail_element_dofs(r, e);
        (0..4).map(|k| nw[k] * self.u[d[k]]).sum()
    }

    /// Sleeper `s`'s displacement at `y` (m from its centre; z up), Hermite interpolation.
    pub fn sleeper_displacement(&self, s: usize, y: f64) -> f64 {
        let ys = &self.fe.sleeper_y;
        let j = ys
            .partition_point(|&yn| yn <= y)
            .saturating_sub(1)
            .min(ys.len() - 2);
        let l = ys[j + 1] - ys[j];
        let xi = ((y - ys[j]) / l).clamp(0.0, 1.0);
        let nw = element::iie_shape_functions(0.0, l, xi)[0];
        let (a, b) = (self.fe.sleeper_w_dof(s, j), self.fe.sleeper_w_dof(s, j + 1));
        let q = [self.u[a], self.u[a + 1], self.u[b], self.u[b + 1]];
        (0..4).map(|k| nw[k] * q[k]).sum()
    }

    /// Railpad force of rail `r` at sleeper `s` (N, compression positive):
    /// k_p (u_seat − v_rail(b_s)).
    pub fn railpad_force(&self, r: usize, s: usize) -> f64 {
        let fe = self.fe;
        let v = self.u[fe.rail_w_dof(r, fe.sleeper_station[s])];
        let u = self.u[fe.sleeper_w_dof(s, fe.seat_node[r])];
        fe.pad_stiffness * crate::track::railpad::pad_compression(v, u)
    }

    /// Total ballast reaction under sleeper `s` (N, pushing the sleeper up): −k_w ∫ u dy with
    /// the Hermite interpolation ([`TrackFe::sleeper_integral`]).
    pub fn ballast_force(&self, s: usize) -> f64 {
        -self.fe.ballast_stiffness * self.fe.sleeper_integral(&self.u, s)
    }

    /// Number of sleepers.
    pub fn sleeper_count(&self) -> usize {
        self.fe.sleeper_count
    }
}

/// Rail node positions: overhang elements, `per_bay` elements in every bay, overhang elements.
fn rail_nodes(track: &TrackSettings, per_bay: usize) -> Vec<f64> {
    let d = track.sleeper_spacing_m;
    let o = track.overhang_m;
    let h = d / per_bay as f64;
    let n_o = if o > 0.0 {
        (o / h - 1e-9).ceil().max(1.0) as usize
    } else {
        0
    };
    let mut x = Vec::new();
    for k in 0..n_o {
        x.push(o * k as f64 / n_o as f64);
    }
    for s in 0..track.sleepers - 1 {
        let b = track.sleeper_x_m(s);
        for k in 0..per_bay {
            x.push(b + d * k as f64 / per_bay as f64);
        }
    }
    let last = track.sleeper_x_m(track.sleepers - 1);
    x.push(last);
    for k in 1..=n_o {
        x.push(last + o * k as f64 / n_o as f64);
    }
    x
}

/// Sleeper node positions y (ascending, from −L_s/2) and the node indices of the two seats.
fn sleeper_nodes(track: &TrackSettings, elements: usize) -> (Vec<f64>, [usize; 2]) {
    let (h, dr) = (0.5 * track.sleeper_length_m, track.rail_seat_m);
    let outer = h - dr;
    let n_o = ((elements as f64 * outer / (2.0 * h)).round() as usize).clamp(1, (elements - 1) / 2);
    let n_i = elements - 2 * n_o;
    let mut y = Vec::with_capacity(elements + 1);
    for k in 0..n_o {
        y.push(-h + outer * k as f64 / n_o as f64);
    }
    for k in 0..n_i {
        y.push(-dr + 2.0 * dr * k as f64 / n_i as f64);
    }
    for k in 0..=n_o {
        y.push(dr + outer * k as f64 / n_o as f64);
    }
    (y, [n_o, n_o + n_i])
}

impl TrackFe {
    /// ∫ u dy over sleeper `s` of the field `u` (Hermite: ∫N = (l/2, l²/12, l/2, −l²/12)).
    pub fn sleeper_integral(&self, u: &[f64], s: usize) -> f64 {
        let ys = &self.sleeper_y;
        (0..ys.len() - 1)
            .map(|j| {
                let l = ys[j + 1] - ys[j];
                let (a, b) = (self.sleeper_w_dof(s, j), self.sleeper_w_dof(s, j + 1));
                0.5 * l * (u[a] + u[b]) + l * l / 12.0 * (u[a + 1] - u[b + 1])
            })
            .sum()
    }

    /// The ballast force under sleeper `s` (N, compression +): −(k_w ∫u + c_w ∫u̇) for the
    /// displacements `u` and velocities `v`.
    pub fn ballast_force_of(&self, u: &[f64], v: &[f64], s: usize) -> f64 {
        -(self.ballast_stiffness * self.sleeper_integral(u, s)
            + self.ballast_damping * self.sleeper_integral(v, s))
    }

    /// Rail `r`'s bending moment (N m, sagging +, [`crate::track::bending`]) at `x` in the field
    /// `u`, with the point forces `loads` = (x, F up) on that rail: the IIE element's
    /// M = EI dθ/dx (linear in an element) plus, for a force inside x's element, the moment of
    /// that element clamped at both ends under it (the kink the interpolation misses; as
    /// [`TrackFe::clamped_element_response`] for the displacement).
    pub fn rail_moment(&self, u: &[f64], r: usize, x: f64, loads: &[(f64, f64)]) -> f64 {
        let (e, xi) = self.rail_element(x);
        let l = self.rail_x[e + 1] - self.rail_x[e];
        let dn = element::iie_shape_functions(element::shear_parameter(&self.rail, l), l, xi)[3];
        let d = self.rail_element_dofs(r, e);
        let nodal: f64 = (0..4).map(|k| dn[k] * u[d[k]]).sum();
        let clamped: f64 = loads
            .iter()
            .filter(|(xl, _)| self.rail_element(*xl).0 == e)
            .map(|&(xl, f)| {
                clamped_point_load_moment(&self.rail, l, self.rail_element(xl).1, f, xi)
            })
            .sum();
        self.rail.bending_stiffness() * nodal + clamped
    }

    /// Sleeper `s`'s bending moment (N m, sagging +) at node `y` for the displacements `u`,
    /// velocities `v` and accelerations `a`: recovered from the element end forces
    /// K_e q + C_e q̇ + M_e q̈ (stiffness with the Winkler foundation, its damping, the mass)
    /// of the two elements at the node, averaged — much closer to the beam's moment under a
    /// point load than EI w'' of the cubic interpolation (4 % low at a rail seat on the
    /// default 12 elements). Off a node, EI w'' of the element there.
    pub fn sleeper_moment(&self, u: &[f64], v: &[f64], a: &[f64], s: usize, y: f64) -> f64 {
        let ys = &self.sleeper_y;
        let ne = ys.len() - 1;
        let (ei, rho_a) = (
            self.sleeper.bending_stiffness(),
            self.sleeper.mass_per_length(),
        );
        let q = |f: &[f64], j: usize| -> [f64; 4] {
            let (p, r) = (self.sleeper_w_dof(s, j), self.sleeper_w_dof(s, j + 1));
            [f[p], f[p + 1], f[r], f[r + 1]]
        };
        // The end moment of element j at its end `row` (1: left, with a minus; 3: right).
        let end = |j: usize, row: usize| -> f64 {
            let l = ys[j + 1] - ys[j];
            let k = element::euler_stiffness(ei, l);
            let kw = element::winkler_foundation(self.ballast_stiffness, l);
            let cw = element::winkler_foundation(self.ballast_damping, l);
            let m = element::euler_mass(rho_a, l);
            let (qu, qv, qa) = (q(u, j), q(v, j), q(a, j));
            let f: f64 = (0..4)
                .map(|c| (k[row][c] + kw[row][c]) * qu[c] + cw[row][c] * qv[c] + m[row][c] * qa[c])
                .sum();
            if row == 1 {
                -f
            } else {
                f
            }
        };
        let node = ys
            .iter()
            .position(|&yn| (yn - y).abs() < 1e-9 * (1.0 + y.abs()));
        match node {
            Some(0) => end(0, 1),
            Some(j) if j == ne => end(ne - 1, 3),
            Some(j) => 0.5 * (end(j - 1, 3) + end(j, 1)),
            None => {
                let j = ys
                    .partition_point(|&yn| yn <= y)
                    .saturating_sub(1)
                    .min(ne - 1);
                let l = ys[j + 1] - ys[j];
                let dn = element::iie_shape_functions(0.0, l, ((y - ys[j]) / l).clamp(0.0, 1.0))[3];
                let qu = q(u, j);
                ei * (0..4).map(|k| dn[k] * qu[k]).sum::<f64>()
            }
        }
    }

    /// x of sleeper `s` (m).
    pub fn sleeper_x(&self, s: usize) -> f64 {
        self.rail_x[self.sleeper_station[s]]
    }

    /// y of rail `r`'s seat (m from the sleeper's centre).
    pub fn seat_y(&self, r: usize) -> f64 {
        self.sleeper_y[self.seat_node[r]]
    }
}

/// The loaded element of length `l`, clamped at both ends, under `force` (z up) at local
/// ξ_p: the two sub-elements' lengths (a, b) and the load point's (w, θ); `None` at a node.
fn clamped_point_load(
    section: &BeamSection,
    l: f64,
    xi_p: f64,
    force: f64,
) -> Option<(f64, f64, f64, f64)> {
    if !(xi_p > 1e-9 && xi_p < 1.0 - 1e-9) {
        return None;
    }
    let (a, b) = (xi_p * l, (1.0 - xi_p) * l);
    let (k1, k2) = (
        element::timoshenko_stiffness(section, a),
        element::timoshenko_stiffness(section, b),
    );
    let (k11, k12, k22) = (
        k1[2][2] + k2[0][0],
        k1[2][3] + k2[0][1],
        k1[3][3] + k2[1][1],
    );
    let det = k11 * k22 - k12 * k12;
    Some((a, b, force * k22 / det, -force * k12 / det))
}

/// The clamped loaded element's bending moment (N m, sagging +) at local ξ
/// ([`clamped_point_load`]): EI dθ/dx of the sub-element there.
fn clamped_point_load_moment(section: &BeamSection, l: f64, xi_p: f64, force: f64, xi: f64) -> f64 {
    let Some((a, b, w, t)) = clamped_point_load(section, l, xi_p, force) else {
        return 0.0;
    };
    let ei = section.bending_stiffness();
    if xi <= xi_p {
        let dn =
            element::iie_shape_functions(element::shear_parameter(section, a), a, xi * l / a)[3];
        ei * (dn[2] * w + dn[3] * t)
    } else {
        let dn =
            element::iie_shape_functions(element::shear_parameter(section, b), b, (xi * l - a) / b)
                [3];
        ei * (dn[0] * w + dn[1] * t)
    }
}

/// Displacement at local ξ of a Timoshenko element of length `l`, clamped at both ends, under a
/// point force `force` (z up) at local ξ_p: two IIE sub-elements of lengths a = ξ_p l and
/// b = l − a joined at the load (exact for the unloaded segments), their shared (w, θ) from the
/// condensed 2 × 2 system, interpolated back at ξ. Zero when the load is at a node.
fn clamped_point_load_response(
    section: &BeamSection,
    l: f64,
    xi_p: f64,
    force: f64,
    xi: f64,
) -> f64 {
    let Some((a, b, w, t)) = clamped_point_load(section, l, xi_p, force) else {
        return 0.0;
    };
    if xi <= xi_p {
        let n =
            element::iie_shape_functions(element::shear_parameter(section, a), a, xi * l / a)[0];
        n[2] * w + n[3] * t
    } else {
        let n =
            element::iie_shape_functions(element::shear_parameter(section, b), b, (xi * l - a) / b)
                [0];
        n[0] * w + n[1] * t
    }
}

fn add(mut a: ElementMatrix, b: ElementMatrix) -> ElementMatrix {
    for (ra, rb) in a.iter_mut().zip(b) {
        ra.iter_mut().zip(rb).for_each(|(x, y)| *x += y);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::scenario::DEFAULT_ELEMENTS_PER_BAY;

    fn wheelset(x: f64, load: [f64; 2]) -> [RailLoad; 2] {
        [
            RailLoad {
                rail: 0,
                x_m: x,
                load_n: load[0],
            },
            RailLoad {
                rail: 1,
                x_m: x,
                load_n: load[1],
            },
        ]
    }

    /// Mesh layout: sleepers on nodes, seats on sleeper nodes, the documented bandwidth.
    #[test]
    fn mesh_puts_pads_on_nodes() {
        let t = TrackSettings::default();
        let fe = TrackFe::new(&t, 16).unwrap();
        assert_eq!(fe.rail_node_x().len(), 50 * 16 + 1);
        for s in 0..t.sleepers {
            assert!((fe.rail_node_x()[fe.sleeper_station(s)] - t.sleeper_x_m(s)).abs() < 1e-12);
        }
        for r in 0..2 {
            assert!((fe.sleeper_node_y()[fe.seat_node(r)] - t.rail_y_m(r)).abs() < 1e-12);
        }
        assert_eq!(fe.dofs(), 2 * 2 * 801 + 51 * 2 * 13);
        println!(
            "benchmark FE track: {} DOFs, half-bandwidth {}",
            fe.dofs(),
            fe.half_bandwidth()
        );
        assert_eq!(fe.half_bandwidth(), 19);
        let over = TrackSettings {
            overhang_m: 0.3,
            ..t
        };
        let fo = TrackFe::new(&over, 8).unwrap();
        let x = fo.rail_node_x();
        assert!((x[x.len() - 1] - over.rail_length_m()).abs() < 1e-12);
        for s in 0..over.sleepers {
            assert!((x[fo.sleeper_station(s)] - over.sleeper_x_m(s)).abs() < 1e-12);
        }
    }

    fn benchmark_fe(per_bay: usize, sleeper_elements: usize) -> TrackFe {
        TrackFe::with_sleeper_elements(&TrackSettings::default(), per_bay, sleeper_elements)
            .unwrap()
    }

    /// Statics: the pads of each rail carry that rail's loads, the ballast carries everything
    /// (1e-9 relative), and a symmetric wheelset loads both rails alike.
    #[test]
    fn static_solution_is_in_equilibrium() {
        let fe = benchmark_fe(16, 12);
        let t = TrackSettings::default();
        let loads = [
            RailLoad {
                rail: 0,
                x_m: 10.123,
                load_n: 80e3,
            },
            RailLoad {
                rail: 1,
                x_m: 10.123,
                load_n: 60e3,
            },
            RailLoad {
                rail: 0,
                x_m: 12.5,
                load_n: 70e3,
            },
        ];
        let st = fe.static_solve(&loads).unwrap();
        for (r, want) in [(0, 150e3), (1, 60e3)] {
            let pads: f64 = (0..t.sleepers).map(|s| st.railpad_force(r, s)).sum();
            assert!(
                (pads / want - 1.0).abs() < 1e-9,
                "rail {r}: pads {pads} vs {want}"
            );
        }
        let ballast: f64 = (0..t.sleepers).map(|s| st.ballast_force(s)).sum();
        assert!((ballast / 210e3 - 1.0).abs() < 1e-9, "ballast {ballast}");
        let sym = fe.static_solve(&wheelset(16.4, [70e3, 70e3])).unwrap();
        for x in [15.0, 16.4, 16.5, 18.0] {
            let (a, b) = (sym.rail_displacement(0, x), sym.rail_displacement(1, x));
            assert!((a - b).abs() < 1e-12 * a.abs(), "x {x}: {a} vs {b}");
        }
        let (l, r) = (
            sym.sleeper_displacement(25, -0.9),
            sym.sleeper_displacement(25, 0.9),
        );
        assert!((l - r).abs() < 1e-12 * l.abs());
    }

    /// The clamped-element correction makes the deflection under a load exact whatever the rail
    /// mesh: with 15 elements per bay the mid-bay load sits inside an element, with 16 and 32 on
    /// a node, and all three agree to 1e-9; the plain interpolation with 15 does not. The
    /// sleeper mesh (12 vs 24 elements) changes the deflection by < 0.1 %.
    #[test]
    fn deflection_under_the_load_is_mesh_independent_for_the_rail_and_converged_for_the_sleepers() {
        let x = 16.575; // mid-bay between sleepers 26 and 27 (1-based)
        let loads = wheelset(x, [74.6e3, 74.6e3]);
        let w = |per_bay, se| {
            let fe = benchmark_fe(per_bay, se);
            let st = fe.static_solve(&loads).unwrap();
            (
                st.rail_displacement(0, x),
                st.rail_displacement_interpolated(0, x),
            )
        };
        let (w16, w16i) = w(16, 12);
        let (w15, w15i) = w(15, 12);
        let (w32, _) = w(32, 12);
        let (w16s24, _) = w(16, 24);
        let (w16s48, _) = w(16, 48);
        println!("mid-bay deflection under 74.6 kN per wheel:");
        println!("  16/bay: {w16:.6e} m (interpolated {w16i:.6e})");
        println!(
            "  15/bay: {w15:.6e} m (interpolated {w15i:.6e}, {:+.3} %)",
            100.0 * (w15i / w16 - 1.0)
        );
        println!("  32/bay: {w32:.6e} m ({:+.2e} rel)", w32 / w16 - 1.0);
        println!("  sleeper 12 -> 24 -> 48 elements: {w16:.6e} {w16s24:.6e} {w16s48:.6e} m ({:+.2e}, {:+.2e} rel)",
            w16s24 / w16 - 1.0, w16s48 / w16 - 1.0);
        assert!(
            (w16i - w16).abs() < 1e-12 * w16.abs(),
            "load on a node: no correction"
        );
        assert!(
            (w15 / w16 - 1.0).abs() < 1e-9,
            "15 vs 16 per bay: {w15} vs {w16}"
        );
        assert!(
            (w32 / w16 - 1.0).abs() < 1e-9,
            "32 vs 16 per bay: {w32} vs {w16}"
        );
        assert!(
            (w15i / w16 - 1.0).abs() > 1e-6,
            "interpolation alone should miss the kink"
        );
        assert!(
            (w16s24 / w16 - 1.0).abs() < 1e-3,
            "sleeper mesh: {w16s24} vs {w16}"
        );
    }

    /// Against the Euler beam on a smeared Winkler foundation, w = P β / (2k) with
    /// β = (k / 4EI)^{1/4}: a long track (301 sleepers) whose supports approach the smeared
    /// limit — sleepers 0.1 m apart with pad and ballast scaled to keep the paper's support
    /// per metre, rigid sleepers (E × 10⁴) and a shear-stiff rail (κ × 10⁴) — matches it within
    /// 0.1 % (measured: 0.001 %), above a sleeper and mid-bay (k = k_eff / D_s, k_eff the pad in series with the
    /// rigid sleeper's seat k_w L_s / 2); with the real rail shear stiffness it matches the
    /// Timoshenko beam on the same foundation (wavenumber integral) within 0.1 % — an
    /// independent check of the rail's shear flexibility. For the benchmark track itself the
    /// Euler formula is
    /// only indicative (discrete supports, shear, flexible sleepers): printed, not asserted.
    #[test]
    fn smeared_support_limit_is_the_winkler_beam_closed_form() {
        let p = 74.6e3;
        let closed = |t: &TrackSettings| {
            let k_seat = t.ballast.stiffness_n_per_m2 * t.sleeper_length_m / 2.0;
            let k_pad = t.railpad.stiffness_n_per_m;
            let k = 1.0 / (1.0 / k_pad + 1.0 / k_seat) / t.sleeper_spacing_m;
            let beta = (k / (4.0 * t.rail.bending_stiffness())).powf(0.25);
            p * beta / (2.0 * k)
        };
        let mut t = TrackSettings::default();
        let scale = 0.1 / t.sleeper_spacing_m;
        t.sleepers = 301;
        t.sleeper_spacing_m = 0.1;
        t.railpad.stiffness_n_per_m *= scale;
        t.ballast.stiffness_n_per_m2 *= scale;
        t.sleeper.young_pa *= 1e4;
        let timoshenko = t.clone();
        t.rail.shear_coefficient *= 1e4;
        let fe = TrackFe::new(&t, 4).unwrap();
        let want = closed(&t);
        for x in [15.0, 15.05] {
            let st = fe.static_solve(&wheelset(x, [p, p])).unwrap();
            let w = -st.rail_displacement(0, x);
            println!(
                "smeared limit, shear-stiff rail, x = {x} m: FE {w:.5e} m, Winkler beam {want:.5e} m ({:+.4} %)",
                100.0 * (w / want - 1.0)
            );
            assert!((w / want - 1.0).abs() < 1e-3, "{w} vs {want}");
        }
        // The Timoshenko rail on the smeared foundation k: in wavenumber ξ the static
        // compliance is (1 + EIξ²/κGA) / (EIξ⁴ + k + k EIξ²/κGA), so
        // w(0) = (P/π) ∫₀^∞ that dξ (ξ = a tan τ, a = (k/EI)^{1/4}; quadrature).
        let t = timoshenko;
        let fe = TrackFe::new(&t, 4).unwrap();
        let k_seat = t.ballast.stiffness_n_per_m2 * t.sleeper_length_m / 2.0;
        let k = 1.0 / (1.0 / t.railpad.stiffness_n_per_m + 1.0 / k_seat) / t.sleeper_spacing_m;
        let (ei, gs) = (t.rail.bending_stiffness(), t.rail.shear_stiffness());
        let a = (k / ei).powf(0.25);
        let g = |tau: f64| {
            let xi = a * tau.tan();
            let c = (1.0 + ei * xi * xi / gs) / (ei * xi.powi(4) + k + k * ei * xi * xi / gs);
            c * a / tau.cos().powi(2)
        };
        let want = p / std::f64::consts::PI
            * crate::numeric::quadrature::integrate(g, 0.0, 0.5 * std::f64::consts::PI, 64, 8);
        for x in [15.0, 15.05] {
            let st = fe.static_solve(&wheelset(x, [p, p])).unwrap();
            let w = -st.rail_displacement(0, x);
            println!(
                "smeared limit, Timoshenko rail, x = {x} m: FE {w:.5e} m, Timoshenko beam on Winkler {want:.5e} m ({:+.4} %)",
                100.0 * (w / want - 1.0)
            );
            assert!((w / want - 1.0).abs() < 1e-3, "{w} vs {want}");
        }
        let t = TrackSettings::default();
        let fe = benchmark_fe(16, 12);
        for x in [16.25, 16.575] {
            let st = fe.static_solve(&wheelset(x, [p, p])).unwrap();
            let w = -st.rail_displacement(0, x);
            let c = closed(&t);
            println!(
                "benchmark, x = {x} m: FE {w:.4e} m, smeared Winkler beam {c:.4e} m ({:+.2} %)",
                100.0 * (w / c - 1.0)
            );
        }
    }

    /// A wheel at rest in the modal model: (rail, x_c, F_c, v(x_c)).
    type Wheel = (usize, f64, f64, f64);

    /// The modal model's static equilibrium (benchmark scenario, no flat, one wheelset at
    /// `x`, `rail_modes` elastic modes per rail): per wheel (rail, x_c, F_c, v(x_c)).
    fn modal_static(x: f64, rail_modes: usize) -> Vec<Wheel> {
        modal_static_on(&TrackSettings::default(), x, rail_modes).0
    }

    /// As [`modal_static`] on `track`, also returning the railpad forces `[r N_s + s]`.
    fn modal_static_on(track: &TrackSettings, x: f64, rail_modes: usize) -> (Vec<Wheel>, Vec<f64>) {
        let mut sc = crate::run::scenario::Scenario::benchmark();
        sc.track = track.clone();
        sc.irregularity.flat.kind = tables::FlatKind::None;
        sc.run.start_m = Some(x);
        sc.track.rail_modes = rail_modes.into();
        let mut m = crate::model::Model::new(&sc).unwrap();
        let st = m.static_equilibrium().unwrap();
        let f = &st.forces;
        let wheels = (0..m.wheel_count())
            .map(|w| {
                (
                    m.vehicle.wheels()[w].rail,
                    f.contact_x_m[w],
                    f.contact_n[w],
                    f.rail_z_m[w],
                )
            })
            .collect();
        (wheels, f.railpad_n.clone())
    }

    /// FE rail deflection under each wheel for point loads equal to the modal contact forces.
    fn fe_under_wheels(fe: &TrackFe, wheels: &[Wheel]) -> Vec<f64> {
        let loads: Vec<RailLoad> = wheels
            .iter()
            .map(|&(rail, x_m, load_n, _)| RailLoad { rail, x_m, load_n })
            .collect();
        let st = fe.static_solve(&loads).unwrap();
        wheels
            .iter()
            .map(|&(r, x, _, _)| st.rail_displacement(r, x))
            .collect()
    }

    /// Modal (benchmark scenario, 90 rail modes) vs FE rail deflection under each wheel of a
    /// wheelset at rest at `x`, printed; returns the largest relative difference.
    fn compare_modal_with_fe(name: &str, x: f64) -> f64 {
        let t = TrackSettings::default();
        let fe = TrackFe::new(&t, DEFAULT_ELEMENTS_PER_BAY).unwrap();
        let wheels = modal_static(x, t.rail_mode_count().unwrap());
        let w_fe = fe_under_wheels(&fe, &wheels);
        let mut worst = 0.0f64;
        for (k, (&(r, xc, f, v), &u)) in wheels.iter().zip(&w_fe).enumerate() {
            let rel = v / u - 1.0;
            println!(
                "{name}: wheel {} (rail {r}) at x = {xc:.4} m, F = {f:.1} N: modal {v:.6e} m, \
                 FE {u:.6e} m, modal - FE = {:+.4e} m ({:+.3} %)",
                k + 1,
                v - u,
                100.0 * rel
            );
            worst = worst.max(rel.abs());
        }
        worst
    }

    /// SPEC §7, "static deflection under the static wheel load vs FE within 1 %": a wheelset
    /// at rest at 11 positions across the middle bay (sleeper 26 to 27, 1-based), the modal
    /// model with the benchmark's 90 rail modes and its static correction
    /// ([`crate::model::residual_flexibility`]). Measured: −0.039 % above a sleeper, −0.036 %
    /// mid-bay (what is left is the 5 sleeper modes' truncation, see
    /// [`modal_truncation_study`]); without the correction −0.86 % and −4.09 %.
    #[test]
    fn modal_static_deflection_matches_fe_across_a_bay() {
        let t = TrackSettings::default();
        let mut worst = 0.0f64;
        for k in 0..=10 {
            let x = t.sleeper_x_m(25) + 0.1 * t.sleeper_spacing_m * k as f64;
            let at = format!("{:.1} of the bay", 0.1 * k as f64);
            worst = worst.max(compare_modal_with_fe(&at, x));
        }
        println!("worst {:.4} %", 100.0 * worst);
        assert!(
            worst < 0.01,
            "modal vs FE static deflection: {:.3} %",
            100.0 * worst
        );
    }

    /// Why the plain modal deflection mid-bay is too small: rail-mode truncation (this study
    /// switches the static correction off, then shows it on). Prints, for the wheel on rail 0,
    /// mid-bay and above a sleeper, the modal deflection against the FE with 90, 120, 150 and 174
    /// rail modes (174 = all modes below the Timoshenko critical frequency, the most
    /// [`crate::track::rail_modes`] provides), the same plus the static response of the truncated
    /// modes up to 174 (residual flexibility with the modal pad and contact forces), the same study
    /// for a shear-stiff rail (κ × 10⁴, Euler-like) and, for that rail, the effect of the sleeper
    /// modes. Measured (modal vs FE, mid-bay / above a sleeper):
    ///
    /// | rail modes | Timoshenko rail | shear-stiff rail |
    /// | --- | --- | --- |
    /// | 90 | −4.094 % / −0.862 % | −0.781 % / −0.112 % |
    /// | 120 | −1.782 % / −0.845 % | −0.159 % / −0.109 % |
    /// | 150 | −1.332 % / −0.600 % | −0.081 % / −0.065 % |
    /// | 174 | −1.190 % / −0.457 % | −0.062 % / −0.046 % |
    ///
    /// The Timoshenko error decays like 1/N — the tail of the shear part,
    /// ≈ P L_r / (π² κGA N) = 1.0 % of the deflection at N = 174 — while the shear-stiff rail's
    /// (bending only, ~1/N³) is below 0.8 % already at 90 modes; the rest (−0.03 %) is the 7
    /// sleeper modes (−0.031 % with 20, −0.030 % with 40). Asserts the error shrinks
    /// monotonically with the modes and that the shear-stiff rail is within 1 % at 90.
    #[test]
    #[ignore = "study (about 15 s): cargo test -p sim-core --lib fe::track -- --ignored --nocapture"]
    fn modal_truncation_study() {
        let base = TrackSettings {
            rail_static_correction: false,
            ..Default::default()
        };
        let mut euler = base.clone();
        euler.rail.shear_coefficient *= 1e4;
        for (label, t) in [("Timoshenko rail", &base), ("shear-stiff rail", &euler)] {
            let fe = TrackFe::new(t, DEFAULT_ELEMENTS_PER_BAY).unwrap();
            let top =
                crate::track::rail_modes::elastic_modes_below_critical(&t.rail, t.rail_length_m())
                    .unwrap()
                    .min(174);
            let modes =
                crate::track::rail_modes::RailModes::new(&t.rail, t.rail_length_m(), top).unwrap();
            let omega = modes.angular_frequencies();
            for x in [
                t.sleeper_x_m(25) + 0.5 * t.sleeper_spacing_m,
                t.sleeper_x_m(25),
            ] {
                let mut last = f64::INFINITY;
                for n in [90, 120, 150, top] {
                    let (wheels, pads) = modal_static_on(t, x, n);
                    let u = fe_under_wheels(&fe, &wheels)[0];
                    let (_, xc, p, v) = wheels[0];
                    // Static response of the truncated modes n+1..=top (index 2 + j − 1).
                    let mut corr = 0.0;
                    for (m, om) in omega.iter().enumerate().take(top + 2).skip(n + 2) {
                        let phi_c = modes.displacement(m, xc);
                        let fm: f64 = (0..t.sleepers)
                            .map(|s| pads[s] * modes.displacement(m, t.sleeper_x_m(s)))
                            .sum::<f64>()
                            - p * phi_c;
                        corr += phi_c * fm / (om * om);
                    }
                    let err = v / u - 1.0;
                    println!(
                        "{label}, x = {x:.3} m, {n:3} rail modes: modal {v:.5e} m, FE {u:.5e} m \
                         ({:+.3} %); + truncated modes to {top}: {:.5e} m ({:+.3} %)",
                        100.0 * err,
                        v + corr,
                        100.0 * ((v + corr) / u - 1.0)
                    );
                    assert!(err.abs() <= last + 1e-12, "error must shrink with modes");
                    if label == "shear-stiff rail" && n == 90 {
                        assert!(err.abs() < 0.01, "shear-stiff rail, 90 modes: {err}");
                    }
                    last = err.abs();
                }
            }
        }
        // With the static correction every mode count gives the FE deflection up to the
        // sleeper-mode truncation.
        let corrected = TrackSettings::default();
        let fe = TrackFe::new(&corrected, DEFAULT_ELEMENTS_PER_BAY).unwrap();
        let x = corrected.sleeper_x_m(25) + 0.5 * corrected.sleeper_spacing_m;
        for n in [10, 30, 90, 174] {
            let (wheels, _) = modal_static_on(&corrected, x, n);
            let u = fe_under_wheels(&fe, &wheels)[0];
            let err = wheels[0].3 / u - 1.0;
            println!(
                "with the static correction, mid-bay, {n:3} rail modes: {:+.3} %",
                100.0 * err
            );
            assert!(err.abs() < 0.01, "corrected, {n} modes: {err}");
        }
        // The remainder for the shear-stiff rail: sleeper-mode truncation (5 elastic modes).
        let x = euler.sleeper_x_m(25) + 0.5 * euler.sleeper_spacing_m;
        let fe = TrackFe::new(&euler, DEFAULT_ELEMENTS_PER_BAY).unwrap();
        for ns in [5, 7, 20, 40] {
            let mut t = euler.clone();
            t.sleeper_modes = ns.into();
            let (wheels, _) = modal_static_on(&t, x, 174);
            let u = fe_under_wheels(&fe, &wheels)[0];
            println!(
                "shear-stiff rail, x = {x:.3} m, 174 rail modes, {ns} sleeper modes: modal {:.5e} m, \
                 FE {u:.5e} m ({:+.3} %)",
                wheels[0].3,
                100.0 * (wheels[0].3 / u - 1.0)
            );
        }
    }
}
