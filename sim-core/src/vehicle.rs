//! The vehicle of the paper's section 2.3: rigid bodies on linear suspensions,
//! eq. (7): M w_ddot + D w_dot + K w = F_ext + F_c.
//!
//! # Configurations ([`VehicleKind`])
//!
//! | kind | bodies | DOFs, in this order |
//! |------|--------|---------------------|
//! | `wheelset` | one wheelset | z_w1, theta_w1 |
//! | `bogie` | bogie frame + 2 wheelsets | z_b1, beta_b1, z_w1, theta_w1, z_w2, theta_w2 |
//! | `car` | carbody + 2 bogies + 4 wheelsets | z_c, beta_c, z_b1, beta_b1, z_b2, beta_b2, z_w1, theta_w1, ..., z_w4, theta_w4 |
//!
//! z is the bounce of a body's centre of mass (up), beta its pitch and theta its roll, both by
//! the right-hand rule (x forward, y left, z up): a pitch beta > 0 moves a point at x ahead of
//! the centre by -x beta (nose down), a roll theta > 0 moves a point at lateral y by +y theta
//! (left side up). Displacements are measured from the state with unstressed springs and the
//! wheels just touching a rigid level rail (gravity and the static load are in F_ext, so the
//! static equilibrium has w != 0); small rotations.
//!
//! # Geometry
//!
//! x offsets are measured from the front wheelset (x = 0), negative behind it: the wheelsets of a
//! bogie are L_w apart (Table 1: 2.5 m), the bogie centres of a car S apart (default 18 m, a
//! typical bogie-centre distance for a 24–26 m coach; not in Table 1). Wheels are numbered from
//! the front wheelset, right wheel first (SPEC §3): wheel 2a is wheelset a's right wheel at
//! y = -h (rail 0), wheel 2a + 1 its left wheel at y = +h (rail 1), h = 0.75 m.
//!
//! # Suspension layout (our reading of Table 1)
//!
//! * **Primary**: K_s1 = 1 MN/m and C_s1 = 10 kN s/m are the values of **one axle-box spring**;
//!   each wheelset has two, at y = +-b1 (b1 = 1.0 m, the usual half distance between the axle
//!   boxes of a standard-gauge wheelset), joining the wheelset's point (x_a, +-b1) to the
//!   bogie frame above it. A bogie thus has 4 K_s1 in bounce, and since the bogie frame has no
//!   roll DOF (it is taken as not rolling), the wheelset roll is restrained by the two springs:
//!   2 K_s1 b1² (N m/rad).
//! * **Secondary**: K_s2 = 1.4 MN/m and C_s2 = 40 kN s/m are the values of **one bogie side**;
//!   each bogie carries two, at its centre. Neither the bogie frame nor the carbody rolls, so
//!   their lateral position does not enter: the bogie–carbody connection is 2 K_s2, 2 C_s2.
//!
//! This per-axle-box / per-bogie-side convention is the one of the usual vertical
//! vehicle–track models (e.g. Zhai's, with forces 2 K_pz (...) per wheelset and 2 K_sz (...) per
//! bogie). With Table 1 it gives a 66 mm primary and an 80 mm secondary static deflection for the
//! car.
//!
//! # Inertias not in Table 1
//!
//! * Wheelset roll inertia, default 1000 kg m²: M_w r_g² with a radius of gyration r_g = 0.745 m
//!   (the wheels, carrying most of the inertia, sit at +-0.75 m), the order of the published
//!   ~1000–1100 kg m² for 1.8–1.9 t wheelsets. With I_w ~ M_w h², each wheel sees an effective
//!   unsprung mass ~M_w / 2 whether its partner is loaded or not.
//! * Carbody pitch inertia, default 2.15e6 kg m²: a uniform 24 m body, M_c L² / 12.
//!
//! # Static load
//!
//! Gravity (g = 9.81 m/s²) acts on every modelled body. The wheel–rail static load P0 (Table 1:
//! 74.6 kN per wheel) is a scenario value: the part of n_wheels P0 not carried by the modelled
//! bodies' weight is applied as a constant downward force on the topmost body's centre (the
//! wheelset for `wheelset`, the bogie frame for `bogie`, the carbody for `car`), so that in
//! static equilibrium on a rigid level rail every wheel carries exactly P0 (the vehicle is
//! symmetric fore–aft and left–right). It stands for the unmodelled upper bodies; a P0 below the
//! modelled weight per wheel is refused.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::error::{NumericalFailure, Stage};
use crate::SimError;

/// Gravitational acceleration g (m/s²).
pub const GRAVITY_M_S2: f64 = 9.81;

/// Which bodies are modelled (`vehicle.kind`, `--vehicle`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum VehicleKind {
    /// One loaded wheelset (the paper's benchmark): bounce and roll.
    #[default]
    Wheelset,
    /// A bogie frame (bounce, pitch) on two wheelsets.
    Bogie,
    /// A carbody (bounce, pitch) on two bogies.
    Car,
}

impl VehicleKind {
    /// The name used in scenarios and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            VehicleKind::Wheelset => "wheelset",
            VehicleKind::Bogie => "bogie",
            VehicleKind::Car => "car",
        }
    }
}

impl std::fmt::Display for VehicleKind {
    /// [`VehicleKind::name`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Vehicle settings (scenario table `[vehicle]`); Table 1 unless stated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSettings {
    /// Configuration [default: wheelset].
    pub kind: VehicleKind,
    /// Wheel–rail static load P0 per wheel (N) [default: 74.6e3].
    pub static_wheel_load_n: f64,
    /// Wheelset mass M_w (kg) [default: 1800].
    pub wheelset_mass_kg: f64,
    /// Wheelset roll inertia (kg m²) [default: 1000, estimate; see the module docs].
    pub wheelset_roll_inertia_kg_m2: f64,
    /// Half the lateral distance between a wheelset's contact points h (m) [default: 0.75].
    pub wheel_lateral_half_spacing_m: f64,
    /// Distance between the wheelsets of a bogie L_w (m) [default: 2.5].
    pub wheelset_spacing_m: f64,
    /// Primary stiffness K_s1 per axle box (N/m) [default: 1e6].
    pub primary_stiffness_n_per_m: f64,
    /// Primary damping C_s1 per axle box (N s/m) [default: 1e4].
    pub primary_damping_n_s_per_m: f64,
    /// Half the lateral distance between a wheelset's axle-box springs b1 (m) [default: 1.0].
    pub primary_lateral_half_spacing_m: f64,
    /// Bogie frame mass M_b (kg) [default: 4000].
    pub bogie_mass_kg: f64,
    /// Bogie frame pitch inertia I_b (kg m²) [default: 1600].
    pub bogie_pitch_inertia_kg_m2: f64,
    /// Secondary stiffness K_s2 per bogie side (N/m) [default: 1.4e6].
    pub secondary_stiffness_n_per_m: f64,
    /// Secondary damping C_s2 per bogie side (N s/m) [default: 4e4].
    pub secondary_damping_n_s_per_m: f64,
    /// Carbody mass M_c (kg) [default: 44800].
    pub carbody_mass_kg: f64,
    /// Carbody pitch inertia (kg m²) [default: 2.15e6, estimate M_c (24 m)² / 12].
    pub carbody_pitch_inertia_kg_m2: f64,
    /// Distance between the bogie centres of a car S (m) [default: 18, not in Table 1].
    pub bogie_centre_spacing_m: f64,
}

impl Default for VehicleSettings {
    fn default() -> Self {
        VehicleSettings {
            kind: VehicleKind::Wheelset,
            static_wheel_load_n: 74.6e3,
            wheelset_mass_kg: 1800.0,
            wheelset_roll_inertia_kg_m2: 1000.0,
            wheel_lateral_half_spacing_m: 0.75,
            wheelset_spacing_m: 2.5,
            primary_stiffness_n_per_m: 1e6,
            primary_damping_n_s_per_m: 1e4,
            primary_lateral_half_spacing_m: 1.0,
            bogie_mass_kg: 4000.0,
            bogie_pitch_inertia_kg_m2: 1600.0,
            secondary_stiffness_n_per_m: 1.4e6,
            secondary_damping_n_s_per_m: 4e4,
            carbody_mass_kg: 44800.0,
            carbody_pitch_inertia_kg_m2: 2.15e6,
            bogie_centre_spacing_m: 18.0,
        }
    }
}

impl VehicleSettings {
    /// Check every field (all of them, whatever the kind); messages name the scenario key.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = [
            ("static_wheel_load_n", self.static_wheel_load_n),
            ("wheelset_mass_kg", self.wheelset_mass_kg),
            (
                "wheelset_roll_inertia_kg_m2",
                self.wheelset_roll_inertia_kg_m2,
            ),
            (
                "wheel_lateral_half_spacing_m",
                self.wheel_lateral_half_spacing_m,
            ),
            ("wheelset_spacing_m", self.wheelset_spacing_m),
            ("primary_stiffness_n_per_m", self.primary_stiffness_n_per_m),
            (
                "primary_lateral_half_spacing_m",
                self.primary_lateral_half_spacing_m,
            ),
            ("bogie_mass_kg", self.bogie_mass_kg),
            ("bogie_pitch_inertia_kg_m2", self.bogie_pitch_inertia_kg_m2),
            (
                "secondary_stiffness_n_per_m",
                self.secondary_stiffness_n_per_m,
            ),
            ("carbody_mass_kg", self.carbody_mass_kg),
            (
                "carbody_pitch_inertia_kg_m2",
                self.carbody_pitch_inertia_kg_m2,
            ),
            ("bogie_centre_spacing_m", self.bogie_centre_spacing_m),
        ];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SimError::invalid(
                    format!("vehicle.{name}"),
                    format!("{v}; must be positive and finite"),
                ));
            }
        }
        let dampers = [
            ("primary_damping_n_s_per_m", self.primary_damping_n_s_per_m),
            (
                "secondary_damping_n_s_per_m",
                self.secondary_damping_n_s_per_m,
            ),
        ];
        for (name, v) in dampers {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(SimError::invalid(
                    format!("vehicle.{name}"),
                    format!("{v}; must be >= 0 and finite"),
                ));
            }
        }
        if !(self.bogie_centre_spacing_m > self.wheelset_spacing_m) {
            return Err(SimError::invalid(
                "vehicle.bogie_centre_spacing_m",
                format!(
                    "{} m; must exceed vehicle.wheelset_spacing_m = {} m (bogies may not overlap)",
                    self.bogie_centre_spacing_m, self.wheelset_spacing_m
                ),
            ));
        }
        Ok(())
    }
}

/// The name of wheel `wheel` (0-based) in outputs: `"wheelset 1 right"`, from the
/// numbering of the module docs (front wheelset first, right wheel first; wheelsets named
/// 1-based).
pub fn wheel_name(wheel: usize) -> String {
    let side = if wheel.is_multiple_of(2) {
        "right"
    } else {
        "left"
    };
    format!("wheelset {} {side}", wheel / 2 + 1)
}

/// Where a wheel is and which vehicle coordinates move it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelInfo {
    /// x offset behind the front wheelset (m): 0 for the front wheelset, negative behind.
    pub x_offset_m: f64,
    /// Lateral position y (m): -h for a right wheel, +h for a left one.
    pub y_m: f64,
    /// Wheelset number, 0-based from the front.
    pub wheelset: usize,
    /// Rail it runs on: 0 right, 1 left.
    pub rail: usize,
    /// Index of the wheelset's bounce coordinate in w.
    pub bounce_dof: usize,
    /// Index of the wheelset's roll coordinate in w.
    pub roll_dof: usize,
}

/// Static equilibrium of the vehicle on a rigid level rail.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticState {
    /// Vehicle coordinates w (m, rad).
    pub displacements: Vec<f64>,
    /// Contact force per wheel (N).
    pub wheel_forces: Vec<f64>,
    /// Contact compression per wheel (m).
    pub compressions: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
}

/// A spring–damper pair acting on the relative displacement sum_i a_i w_i.
struct Spring {
    relative: Vec<(usize, f64)>,
    stiffness: f64,
    damping: f64,
}

/// Assembles bodies and springs.
#[derive(Default)]
struct Builder {
    names: Vec<String>,
    mass: Vec<f64>,
    springs: Vec<Spring>,
    wheels: Vec<WheelInfo>,
    /// (bounce index, centre x) of each bogie frame.
    bogies: Vec<(usize, f64)>,
}

impl Builder {
    /// Add a body with a bounce and a rotation DOF; returns the bounce index.
    fn body(&mut self, name: &str, rotation: &str, mass: f64, inertia: f64) -> usize {
        let i = self.names.len();
        self.names.push(format!("{name}_z"));
        self.names.push(format!("{name}_{rotation}"));
        self.mass.extend([mass, inertia]);
        i
    }

    /// A spring–damper on the relative displacement sum_i a_i w_i.
    fn spring(&mut self, relative: Vec<(usize, f64)>, k: f64, c: f64) {
        self.springs.push(Spring {
            relative,
            stiffness: k,
            damping: c,
        });
    }

    fn matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.names.len();
        let m = DMatrix::from_diagonal(&DVector::from_vec(self.mass.clone()));
        let (mut k, mut d) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        for sp in &self.springs {
            for &(i, ai) in &sp.relative {
                for &(j, aj) in &sp.relative {
                    k[(i, j)] += sp.stiffness * ai * aj;
                    d[(i, j)] += sp.damping * ai * aj;
                }
            }
        }
        (m, k, d)
    }
}

/// A checked vehicle: the matrices of eq. (7), the loads and the wheel map.
#[derive(Clone, Debug)]
pub struct Vehicle {
    kind: VehicleKind,
    names: Vec<String>,
    mass: DMatrix<f64>,
    damping: DMatrix<f64>,
    stiffness: DMatrix<f64>,
    external: Vec<f64>,
    inv_mass: Vec<f64>,
    wheels: Vec<WheelInfo>,
    static_load: f64,
    top_load: f64,
}

impl Vehicle {
    /// Check `settings` and assemble the vehicle.
    pub fn new(settings: &VehicleSettings) -> Result<Self, SimError> {
        settings.validate()?;
        let s = settings;
        let mut b = Builder::default();
        let lw = s.wheelset_spacing_m;
        let wheelsets: Vec<f64> = match s.kind {
            VehicleKind::Wheelset => vec![0.0],
            VehicleKind::Bogie => {
                add_bogie(&mut b, s, None, 0, -0.5 * lw);
                vec![0.0, -lw]
            }
            VehicleKind::Car => {
                let sc = s.bogie_centre_spacing_m;
                let xc = -0.5 * lw - 0.5 * sc;
                let car = b.body(
                    "carbody",
                    "pitch",
                    s.carbody_mass_kg,
                    s.carbody_pitch_inertia_kg_m2,
                );
                add_bogie(&mut b, s, Some((car, xc)), 0, -0.5 * lw);
                add_bogie(&mut b, s, Some((car, xc)), 1, -0.5 * lw - sc);
                vec![0.0, -lw, -sc, -sc - lw]
            }
        };
        for (a, &x) in wheelsets.iter().enumerate() {
            add_wheelset(&mut b, s, a, x);
        }
        Self::assemble(s, b)
    }

    fn assemble(s: &VehicleSettings, b: Builder) -> Result<Self, SimError> {
        let (mass, stiffness, damping) = b.matrices();
        let n = b.names.len();
        let bodies: Vec<usize> = (0..n).step_by(2).collect();
        let weight: f64 = bodies.iter().map(|&i| b.mass[i] * GRAVITY_M_S2).sum();
        let top_load = b.wheels.len() as f64 * s.static_wheel_load_n - weight;
        if top_load < 0.0 {
            return Err(SimError::invalid(
                "vehicle.static_wheel_load_n",
                format!(
                    "{} N is less than the weight per wheel of the modelled bodies of a `{}`, \
                     {:.1} N; give at least that much",
                    s.static_wheel_load_n,
                    s.kind.name(),
                    weight / b.wheels.len() as f64
                ),
            ));
        }
        let mut external = vec![0.0; n];
        for &i in &bodies {
            external[i] = -b.mass[i] * GRAVITY_M_S2;
        }
        external[0] -= top_load;
        Ok(Vehicle {
            kind: s.kind,
            inv_mass: b.mass.iter().map(|m| 1.0 / m).collect(),
            names: b.names,
            mass,
            damping,
            stiffness,
            external,
            wheels: b.wheels,
            static_load: s.static_wheel_load_n,
            top_load,
        })
    }

    /// The configuration.
    pub fn kind(&self) -> VehicleKind {
        self.kind
    }

    /// Number of vehicle coordinates (2, 6 or 14).
    pub fn dof_count(&self) -> usize {
        self.names.len()
    }

    /// Names of the coordinates, e.g. `bogie1_pitch`, `wheelset2_roll` (1-based bodies).
    pub fn dof_names(&self) -> &[String] {
        &self.names
    }

    /// Mass matrix M (diagonal: masses and inertias).
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass
    }

    /// Viscous damping matrix D.
    pub fn damping_matrix(&self) -> &DMatrix<f64> {
        &self.damping
    }

    /// Stiffness matrix K.
    pub fn stiffness_matrix(&self) -> &DMatrix<f64> {
        &self.stiffness
    }

    /// Constant external forces F_ext (N, N m): gravity and the static load on the top body.
    pub fn external_force(&self) -> &[f64] {
        &self.external
    }

    /// The static wheel load P0 (N).
    pub fn static_wheel_load_n(&self) -> f64 {
        self.static_load
    }

    /// The constant downward force on the topmost body (N): n_wheels P0 minus the weight.
    pub fn top_body_load_n(&self) -> f64 {
        self.top_load
    }

    /// Number of wheels (2 per wheelset).
    pub fn wheel_count(&self) -> usize {
        self.wheels.len()
    }

    /// The wheels, numbered from the front wheelset, right wheel first.
    pub fn wheels(&self) -> &[WheelInfo] {
        &self.wheels
    }

    /// The map B from vehicle coordinates to wheel vertical displacements (wheels x DOFs):
    /// wheel displacement = B w; contact forces (pushing the wheels up) enter eq. (7) as
    /// B^T F_c.
    pub fn wheel_map(&self) -> DMatrix<f64> {
        let mut b = DMatrix::zeros(self.wheel_count(), self.dof_count());
        for (i, w) in self.wheels.iter().enumerate() {
            b[(i, w.bounce_dof)] = 1.0;
            b[(i, w.roll_dof)] = w.y_m;
        }
        b
    }

    /// Vertical displacement (or, given w_dot, velocity) of wheel `wheel`: row `wheel` of B w.
    pub fn wheel_displacement(&self, wheel: usize, w: &[f64]) -> f64 {
        let info = &self.wheels[wheel];
        w[info.bounce_dof] + info.y_m * w[info.roll_dof]
    }

    /// Accelerations w_ddot = M^-1 (F_ext + B^T F_c - D w_dot - K w), eq. (7), written to
    /// `out`; `contact_forces` per wheel (N, pushing the wheel up). No allocation.
    pub fn acceleration(&self, w: &[f64], w_dot: &[f64], contact_forces: &[f64], out: &mut [f64]) {
        let n = self.dof_count();
        debug_assert!(w.len() == n && w_dot.len() == n && out.len() == n);
        debug_assert_eq!(contact_forces.len(), self.wheel_count());
        out.copy_from_slice(&self.external);
        for (info, &f) in self.wheels.iter().zip(contact_forces) {
            out[info.bounce_dof] += f;
            out[info.roll_dof] += info.y_m * f;
        }
        for (i, o) in out.iter_mut().enumerate() {
            let mut s = 0.0;
            for j in 0..n {
                s += self.stiffness[(i, j)] * w[j] + self.damping[(i, j)] * w_dot[j];
            }
            *o = (*o - s) * self.inv_mass[i];
        }
    }

    /// Natural angular frequencies (rad/s, ascending) of the vehicle with the listed
    /// coordinates held fixed (e.g. the wheelsets of a bogie, for a rigidly supported frame).
    pub fn natural_frequencies_with_fixed(&self, fixed: &[usize]) -> Vec<f64> {
        let free: Vec<usize> = (0..self.dof_count())
            .filter(|i| !fixed.contains(i))
            .collect();
        let m = free.len();
        let a = DMatrix::from_fn(m, m, |i, j| {
            let (p, q) = (free[i], free[j]);
            self.stiffness[(p, q)] * (self.inv_mass[p] * self.inv_mass[q]).sqrt()
        });
        let mut w2: Vec<f64> = SymmetricEigen::new(a).eigenvalues.iter().copied().collect();
        w2.sort_by(|a, b| a.total_cmp(b));
        w2.into_iter().map(|x| x.max(0.0).sqrt()).collect()
    }

    /// Static equilibrium on a rigid level rail (no irregularity, compression delta = -B w)
    /// for a contact law `contact(delta) = (F, dF/ddelta)`, by Newton's method from the
    /// linearised solution about P0.
    pub fn static_on_rigid_rail(
        &self,
        contact: impl Fn(f64) -> (f64, f64),
    ) -> Result<StaticState, SimError> {
        let delta0 = compression_for(&contact, self.static_load)?;
        let k0 = contact(delta0).1.max(self.static_load / delta0);
        let b = self.wheel_map();
        let f_ext = DVector::from_column_slice(&self.external);
        let ones = DVector::from_element(self.wheel_count(), self.static_load - k0 * delta0);
        let lhs = &self.stiffness + k0 * b.transpose() * &b;
        let mut w = solve(lhs, &f_ext + b.transpose() * ones)?;
        let scale = self.static_load * self.wheel_count() as f64;
        for it in 0..50 {
            let delta = -(&b * &w);
            let (f, df): (Vec<f64>, Vec<f64>) = delta.iter().map(|&d| contact(d)).unzip();
            let r = &self.stiffness * &w - &f_ext - b.transpose() * DVector::from_vec(f.clone());
            if r.amax() <= 1e-12 * scale {
                return Ok(StaticState {
                    displacements: w.iter().copied().collect(),
                    wheel_forces: f,
                    compressions: delta.iter().copied().collect(),
                    iterations: it,
                });
            }
            let jac = &self.stiffness
                + b.transpose() * DMatrix::from_diagonal(&DVector::from_vec(df)) * &b;
            w -= solve(jac, r)?;
        }
        Err(SimError::numerical(
            Stage::StaticEquilibrium,
            NumericalFailure::NotConverged {
                iterations: Some(50),
                residual: None,
            },
            "Newton's method did not converge in 50 iterations on a rigid rail",
        ))
    }

    /// [`Vehicle::static_on_rigid_rail`] with Hertz contact F = k_H delta^1.5 (eq. (8)).
    pub fn static_on_rigid_rail_hertz(&self, hertz_constant: f64) -> Result<StaticState, SimError> {
        if !(hertz_constant > 0.0 && hertz_constant.is_finite()) {
            return Err(SimError::invalid(
                "hertz constant",
                format!("{hertz_constant} N/m^1.5; must be positive (Table 1: 90e9)"),
            ));
        }
        self.static_on_rigid_rail(|d| hertz(hertz_constant, d))
    }
}

/// Hertz force k delta^1.5 and its slope (0 for delta <= 0).
fn hertz(k: f64, delta: f64) -> (f64, f64) {
    if delta > 0.0 {
        let s = delta.sqrt();
        (k * delta * s, 1.5 * k * s)
    } else {
        (0.0, 0.0)
    }
}

/// The compression at which `contact` carries `load`, by bracketing and bisection.
fn compression_for(contact: &impl Fn(f64) -> (f64, f64), load: f64) -> Result<f64, SimError> {
    let mut hi = 1e-9;
    while contact(hi).0 < load {
        hi *= 2.0;
        if hi > 1.0 {
            return Err(SimError::invalid(
                "contact law",
                format!("carries less than the static load {load} N even at 1 m compression"),
            ));
        }
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if contact(mid).0 < load {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

fn solve(a: DMatrix<f64>, rhs: DVector<f64>) -> Result<DVector<f64>, SimError> {
    a.lu().solve(&rhs).ok_or_else(|| {
        SimError::numerical(
            Stage::StaticEquilibrium,
            NumericalFailure::Singular,
            "singular stiffness: some vehicle coordinate is unrestrained",
        )
    })
}

/// A bogie frame centred at `x` (m); the secondary springs (two, one per side, at the bogie
/// centre) join it to the carbody `car` = (bounce index, carbody centre x) if there is one.
/// The primary springs are added with the wheelsets.
fn add_bogie(b: &mut Builder, s: &VehicleSettings, car: Option<(usize, f64)>, i: usize, x: f64) {
    let name = format!("bogie{}", i + 1);
    let z = b.body(&name, "pitch", s.bogie_mass_kg, s.bogie_pitch_inertia_kg_m2);
    if let Some((c, xc)) = car {
        // Bogie centre minus the carbody point above it: z_c - (x - x_c) beta_c.
        let rel = vec![(z, 1.0), (c, -1.0), (c + 1, x - xc)];
        let (k, d) = (s.secondary_stiffness_n_per_m, s.secondary_damping_n_s_per_m);
        b.spring(rel, 2.0 * k, 2.0 * d);
    }
    b.bogies.push((z, x));
}

/// Wheelset `a` (0-based) at x offset `x`, its two wheels, and its two axle-box springs to
/// bogie a / 2 if there are bogies.
fn add_wheelset(b: &mut Builder, s: &VehicleSettings, a: usize, x: f64) {
    let name = format!("wheelset{}", a + 1);
    let z = b.body(
        &name,
        "roll",
        s.wheelset_mass_kg,
        s.wheelset_roll_inertia_kg_m2,
    );
    let h = s.wheel_lateral_half_spacing_m;
    for (rail, y) in [(0, -h), (1, h)] {
        b.wheels.push(WheelInfo {
            x_offset_m: x,
            y_m: y,
            wheelset: a,
            rail,
            bounce_dof: z,
            roll_dof: z + 1,
        });
    }
    if let Some(&(zb, xb)) = b.bogies.get(a / 2) {
        let b1 = s.primary_lateral_half_spacing_m;
        let (k, d) = (s.primary_stiffness_n_per_m, s.primary_damping_n_s_per_m);
        for y in [-b1, b1] {
            // Axle box (z_w + y theta_w) minus the frame point above it, z_b - (x - x_b) beta_b.
            let rel = vec![(z, 1.0), (z + 1, y), (zb, -1.0), (zb + 1, x - xb)];
            b.spring(rel, k, d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [VehicleKind; 3] = [VehicleKind::Wheelset, VehicleKind::Bogie, VehicleKind::Car];

    fn vehicle(kind: VehicleKind) -> Vehicle {
        Vehicle::new(&VehicleSettings {
            kind,
            ..VehicleSettings::default()
        })
        .unwrap()
    }

    fn eigenvalues(m: &DMatrix<f64>) -> Vec<f64> {
        SymmetricEigen::new(m.clone())
            .eigenvalues
            .iter()
            .copied()
            .collect()
    }

    #[test]
    fn configurations_have_the_documented_coordinates_and_wheels() {
        let counts = [(2, 2), (6, 4), (14, 8)];
        for (kind, (dofs, wheels)) in KINDS.into_iter().zip(counts) {
            let v = vehicle(kind);
            assert_eq!(v.dof_count(), dofs);
            assert_eq!(v.wheel_count(), wheels);
            assert_eq!(v.dof_names().len(), dofs);
        }
        let car = vehicle(VehicleKind::Car);
        let x: Vec<f64> = car.wheels().iter().map(|w| w.x_offset_m).collect();
        assert_eq!(x, [0.0, 0.0, -2.5, -2.5, -18.0, -18.0, -20.5, -20.5]);
        let y: Vec<f64> = car.wheels().iter().map(|w| w.y_m).collect();
        assert_eq!(y, [-0.75, 0.75, -0.75, 0.75, -0.75, 0.75, -0.75, 0.75]);
        assert_eq!(car.dof_names()[0], "carbody_z");
        assert_eq!(car.dof_names()[13], "wheelset4_roll");
        assert_eq!(car.wheels()[7].roll_dof, 13);
    }

    #[test]
    fn matrices_are_symmetric_and_positive() {
        for kind in KINDS {
            let v = vehicle(kind);
            for (name, m) in [
                ("M", v.mass_matrix()),
                ("K", v.stiffness_matrix()),
                ("D", v.damping_matrix()),
            ] {
                assert!(
                    (m - m.transpose()).amax() == 0.0,
                    "{kind:?} {name} not symmetric"
                );
                let lmin = eigenvalues(m).into_iter().fold(f64::INFINITY, f64::min);
                assert!(
                    lmin >= -1e-9 * m.amax(),
                    "{kind:?} {name}: eigenvalue {lmin}"
                );
            }
            assert!(eigenvalues(v.mass_matrix()).iter().all(|&l| l > 0.0));
            // Each modelled body is restrained except through the wheels: K + B^T B k_c > 0.
            let b = v.wheel_map();
            let kc = v.stiffness_matrix() + 1e9 * b.transpose() * &b;
            assert!(eigenvalues(&kc).iter().all(|&l| l > 0.0), "{kind:?}");
        }
        // A lone wheelset is free: K = 0.
        assert_eq!(
            vehicle(VehicleKind::Wheelset).stiffness_matrix().amax(),
            0.0
        );
    }

    #[test]
    fn static_equilibrium_on_a_rigid_rail_puts_p0_on_every_wheel() {
        for kind in KINDS {
            for p0 in [74.6e3, 120e3] {
                let v = Vehicle::new(&VehicleSettings {
                    kind,
                    static_wheel_load_n: p0,
                    ..VehicleSettings::default()
                })
                .unwrap();
                let st = v.static_on_rigid_rail_hertz(90e9).unwrap();
                let delta0 = (p0 / 90e9).powf(2.0 / 3.0);
                for (f, d) in st.wheel_forces.iter().zip(&st.compressions) {
                    assert!((f / p0 - 1.0).abs() < 1e-9, "{kind:?}: {f} N");
                    assert!((d / delta0 - 1.0).abs() < 1e-9);
                }
                // No roll or pitch in the symmetric equilibrium.
                for (i, name) in v.dof_names().iter().enumerate() {
                    if !name.ends_with("_z") {
                        assert!(st.displacements[i].abs() < 1e-12, "{name}");
                    }
                }
            }
        }
    }

    #[test]
    fn car_static_deflections_follow_the_spring_layout() {
        let s = VehicleSettings::default();
        let v = vehicle(VehicleKind::Car);
        let st = v.static_on_rigid_rail_hertz(90e9).unwrap();
        let w = &st.displacements;
        // Secondary: half the carbody load (weight + top load) on 2 K_s2 per bogie.
        let car_load = s.carbody_mass_kg * GRAVITY_M_S2 + v.top_body_load_n();
        let secondary = 0.5 * car_load / (2.0 * s.secondary_stiffness_n_per_m);
        assert!(((w[2] - w[0]) / secondary - 1.0).abs() < 1e-9);
        // Primary: half of (carbody share + bogie weight) on 2 K_s1 per wheelset.
        let bogie_load = 0.5 * car_load + s.bogie_mass_kg * GRAVITY_M_S2;
        let primary = 0.5 * bogie_load / (2.0 * s.primary_stiffness_n_per_m);
        assert!(((w[6] - w[2]) / primary - 1.0).abs() < 1e-9);
        assert!((primary - 0.066).abs() < 1e-3 && (secondary - 0.080).abs() < 1e-3);
    }

    #[test]
    fn symmetric_wheel_loads_excite_no_roll_or_pitch() {
        for kind in KINDS {
            let v = vehicle(kind);
            let n = v.dof_count();
            let (w, wd) = (vec![0.0; n], vec![0.0; n]);
            let forces = vec![50e3; v.wheel_count()];
            let mut acc = vec![0.0; n];
            v.acceleration(&w, &wd, &forces, &mut acc);
            for (i, name) in v.dof_names().iter().enumerate() {
                if !name.ends_with("_z") {
                    assert_eq!(acc[i], 0.0, "{kind:?} {name}");
                }
            }
        }
        // An unequal pair rolls the wheelset: theta_ddot = h (F_left - F_right) / I_w.
        let v = vehicle(VehicleKind::Wheelset);
        let mut acc = [0.0; 2];
        v.acceleration(&[0.0; 2], &[0.0; 2], &[40e3, 60e3], &mut acc);
        assert!((acc[1] - 0.75 * 20e3 / 1000.0).abs() < 1e-9);
        let load = 2.0 * 74.6e3;
        assert!((acc[0] - (100e3 - load) / 1800.0).abs() < 1e-9);
    }

    #[test]
    fn acceleration_is_eq_7() {
        // Compare the allocation-free routine with the dense M^-1 (F_ext + B^T F - D v - K w).
        let v = vehicle(VehicleKind::Car);
        let n = v.dof_count();
        let w = DVector::from_fn(n, |i, _| 1e-3 * (i as f64 - 6.0));
        let wd = DVector::from_fn(n, |i, _| 1e-2 * ((i * 7 % 5) as f64 - 2.0));
        let f = DVector::from_fn(8, |i, _| 70e3 + 1e3 * i as f64);
        let rhs = DVector::from_column_slice(v.external_force()) + v.wheel_map().transpose() * &f
            - v.damping_matrix() * &wd
            - v.stiffness_matrix() * &w;
        let expected = v.mass_matrix().clone().try_inverse().unwrap() * rhs;
        let mut acc = vec![0.0; n];
        v.acceleration(w.as_slice(), wd.as_slice(), f.as_slice(), &mut acc);
        for i in 0..n {
            assert!((acc[i] - expected[i]).abs() <= 1e-12 * expected[i].abs().max(1.0));
        }
        // Wheel displacement is the row of B.
        let bw = v.wheel_map() * &w;
        for k in 0..8 {
            assert!((v.wheel_displacement(k, w.as_slice()) - bw[k]).abs() < 1e-15);
        }
    }

    #[test]
    fn rigidly_supported_bogie_and_carbody_have_the_closed_form_frequencies() {
        let s = VehicleSettings::default();
        let (k1, k2) = (s.primary_stiffness_n_per_m, s.secondary_stiffness_n_per_m);
        let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-12;
        // Bogie frame on fixed wheelsets: bounce 4 K_s1 / M_b, pitch 4 K_s1 (L_w/2)^2 / I_b.
        let bogie = vehicle(VehicleKind::Bogie);
        let w = bogie.natural_frequencies_with_fixed(&[2, 3, 4, 5]);
        let mut exact = [
            (4.0 * k1 / s.bogie_mass_kg).sqrt(),
            (4.0 * k1 * 1.25f64.powi(2) / s.bogie_pitch_inertia_kg_m2).sqrt(),
        ];
        exact.sort_by(f64::total_cmp);
        assert!(
            close(w[0], exact[0]) && close(w[1], exact[1]),
            "{w:?} vs {exact:?}"
        );
        // A wheelset under a fixed frame: bounce 2 K_s1 / M_w, roll 2 K_s1 b1^2 / I_w.
        let w = bogie.natural_frequencies_with_fixed(&[0, 1, 4, 5]);
        let mut exact = [(2.0 * k1 / 1800.0).sqrt(), (2.0 * k1 * 1.0 / 1000.0).sqrt()];
        exact.sort_by(f64::total_cmp);
        assert!(
            close(w[0], exact[0]) && close(w[1], exact[1]),
            "{w:?} vs {exact:?}"
        );
        // Carbody on fixed bogies: bounce 4 K_s2 / M_c, pitch 4 K_s2 (S/2)^2 / I_c.
        let car = vehicle(VehicleKind::Car);
        let w = car.natural_frequencies_with_fixed(&(2..14).collect::<Vec<_>>());
        let mut exact = [
            (4.0 * k2 / s.carbody_mass_kg).sqrt(),
            (4.0 * k2 * 81.0 / s.carbody_pitch_inertia_kg_m2).sqrt(),
        ];
        exact.sort_by(f64::total_cmp);
        assert!(
            close(w[0], exact[0]) && close(w[1], exact[1]),
            "{w:?} vs {exact:?}"
        );
    }

    #[test]
    fn non_physical_settings_are_refused_with_the_key() {
        type Edit = fn(&mut VehicleSettings);
        let cases: [(Edit, &str); 5] = [
            (|s| s.wheelset_mass_kg = 0.0, "vehicle.wheelset_mass_kg"),
            (
                |s| s.primary_damping_n_s_per_m = -1.0,
                "vehicle.primary_damping_n_s_per_m",
            ),
            (
                |s| s.bogie_centre_spacing_m = 2.0,
                "vehicle.bogie_centre_spacing_m",
            ),
            (
                |s| s.static_wheel_load_n = f64::NAN,
                "vehicle.static_wheel_load_n",
            ),
            // 50 kN per wheel is less than the car's own 73.6 kN weight per wheel.
            (
                |s| {
                    s.kind = VehicleKind::Car;
                    s.static_wheel_load_n = 50e3;
                },
                "vehicle.static_wheel_load_n",
            ),
        ];
        for (edit, key) in cases {
            let mut s = VehicleSettings::default();
            edit(&mut s);
            let err = Vehicle::new(&s).expect_err(key);
            assert!(err.to_string().contains(key), "{err}");
        }
    }
}
