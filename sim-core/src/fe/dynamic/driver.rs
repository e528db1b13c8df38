//! The driver of the FE time domain: [`FeSimulation`] builds the FE track and the vehicle of
//! a scenario, finds the static equilibrium and steps the coupled system, solving the contact
//! in each step ([`super::contact`]).

use nalgebra::{DMatrix, DVector};

use crate::contact::irregularity::{compression, Irregularities};
use crate::contact::{flat_drop, wheel_angle_and_drop, WheelRailContact, ROUND_WHEEL_ANGLE};
use crate::error::{NumericalFailure, Stage};
use crate::fe::track::{RailLoad, TrackFe};
use crate::integrate::hht::Hht;
use crate::run::scenario::FeSettings;
use crate::run::scenario::{Scenario, ValidScenario};
use crate::run::{check_wheels_on_rail, start_wheel_positions, Forces};
use crate::track::bending::{near_sleepers, DesignSample, SleeperValues};
use crate::track::railpad::{pad_compression, RailpadLaw};
use crate::vehicle::Vehicle;
use crate::SimError;

use super::contact::{solve_contact, InfluenceColumns, WheelContact};
use super::stepper::{Kinematics, Stepper};
use super::storage::{BandOperators, DenseOperators};

/// Largest passes of the table's contact-point iteration x_c = x + e(α, F) per step.
const OFFSET_PASSES: usize = 6;

/// Convergence of the contact point with a table (m).
const OFFSET_TOLERANCE_M: f64 = 1e-7;

/// Work counters of an FE run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FeStats {
    /// Time steps taken.
    pub steps: u64,
    /// Back-substitutions with the factored K̂ (one per step plus four per wheel per element
    /// entered).
    pub back_substitutions: u64,
    /// Gauss–Seidel sweeps of the contact solve, summed over the steps.
    pub contact_sweeps: u64,
}

/// The static equilibrium of the FE model.
#[derive(Clone, Debug)]
pub struct FeStatic {
    /// Newton iterations on the vehicle coordinates.
    pub iterations: usize,
    /// The interaction forces (contact, rail and wheel displacements, railpads).
    pub forces: Forces,
}

/// The FE vehicle–track simulation of a [`Scenario`] (module docs). Build it, call
/// [`FeSimulation::static_equilibrium`], then [`FeSimulation::step`] repeatedly.
pub struct FeSimulation {
    settings: FeSettings,
    steps_per_output: u64,
    track: TrackFe,
    vehicle: Vehicle,
    contact: WheelRailContact,
    irregularities: Irregularities,
    speed: f64,
    rail_length: f64,
    wheel_x0: Vec<f64>,
    wheel_rail: Vec<usize>,
    /// B (wheels × vehicle DOFs).
    wheel_map: DMatrix<f64>,
    track_stepper: Stepper<BandOperators>,
    vehicle_stepper: Stepper<DenseOperators>,
    /// K̂_v⁻¹ Bᵀ (vehicle DOFs × wheels).
    vehicle_influence: DMatrix<f64>,
    /// (1 + α) β h² B K̂_v⁻¹ Bᵀ: the vehicle's part of the contact flexibility in a step.
    vehicle_flexibility: DMatrix<f64>,
    influence: Vec<InfluenceColumns>,
    time: f64,
    track_state: Kinematics,
    vehicle_state: Kinematics,
    wheels: Vec<WheelContact>,
    force: Vec<f64>,
    stats: FeStats,
    force_scale: f64,
    /// The wheels with the flat, whose design quantities are sampled (0-based).
    design_wheels: Vec<usize>,
}

impl FeSimulation {
    /// Build the FE model of `scenario` with its `[fe]` settings; the time step is the largest
    /// not above `fe.time_step_s` that divides the output interval 1 / `run.output_rate_hz`
    /// ([`FeSimulation::step_for_output`]). Refuses what the FE model does not represent,
    /// naming the key.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        Self::from_valid(&scenario.validated()?)
    }

    /// [`FeSimulation::new`] of a checked scenario (its `[fe]` settings included).
    pub fn from_valid(scenario: &ValidScenario) -> Result<Self, SimError> {
        let settings = &scenario.fe;
        check_representable(scenario)?;
        let (step_s, steps_per_output) =
            Self::step_for_output(1.0 / scenario.run.output_rate_hz, settings.time_step_s);
        let t = &scenario.track;
        let track = TrackFe::with_sleeper_elements(
            t,
            settings.elements_per_bay,
            settings.sleeper_elements,
        )?;
        let vehicle = Vehicle::new(&scenario.vehicle)?;
        let contact =
            WheelRailContact::new(&scenario.contact, scenario.irregularity.wheel_radius_m)?;
        let irregularities = Irregularities::new(&scenario.irregularity, vehicle.wheel_count())?;
        let hht = Hht::new(settings.hht_alpha, step_s)?;
        let track_stepper = Stepper::new(
            hht,
            BandOperators::new(track.stiffness(), track.mass(), track.damping(), &hht)?,
        );
        let vehicle_stepper = Stepper::new(
            hht,
            DenseOperators::new(
                vehicle.stiffness_matrix(),
                vehicle.mass_matrix(),
                vehicle.damping_matrix(),
                &hht,
            )?,
        );
        let wheel_map = vehicle.wheel_map();
        let vehicle_influence = vehicle_stepper.operators().inverse() * wheel_map.transpose();
        let vehicle_flexibility =
            &wheel_map * &vehicle_influence * ((1.0 + hht.alpha) * hht.beta_h2());
        let wheel_x0 = start_wheel_positions(scenario, &vehicle);
        let wheel_rail = vehicle.wheels().iter().map(|w| w.rail).collect();
        let nw = vehicle.wheel_count();
        let force_scale = vehicle.static_wheel_load_n();
        let mut sim = FeSimulation {
            settings: settings.clone(),
            steps_per_output,
            rail_length: t.rail_length_m(),
            speed: scenario.speed_m_s(),
            track_state: Kinematics::at_rest(vec![0.0; track.dofs()]),
            vehicle_state: Kinematics::at_rest(vec![0.0; vehicle.dof_count()]),
            track,
            vehicle,
            contact,
            irregularities,
            wheel_x0,
            wheel_rail,
            wheel_map,
            track_stepper,
            vehicle_stepper,
            vehicle_influence,
            vehicle_flexibility,
            influence: vec![InfluenceColumns::default(); nw],
            time: 0.0,
            wheels: Vec::new(),
            force: vec![0.0; nw],
            stats: FeStats::default(),
            force_scale,
            design_wheels: crate::run::impacts::flat_wheels(scenario, nw)?,
        };
        sim.check_wheels_on_the_track(0.0)?;
        sim.wheels = (0..nw).map(|w| sim.wheel_contact(w, 0.0, 0.0)).collect();
        Ok(sim)
    }

    /// The step for an output interval `interval_s` and a largest step `max_step_s`: the
    /// largest that divides the interval into whole steps, and how many per interval.
    pub fn step_for_output(interval_s: f64, max_step_s: f64) -> (f64, u64) {
        let n = (interval_s / max_step_s - 1e-9).ceil().max(1.0);
        (interval_s / n, n as u64)
    }

    /// Time steps per output interval.
    pub fn steps_per_output(&self) -> u64 {
        self.steps_per_output
    }

    /// The settings.
    pub fn settings(&self) -> &FeSettings {
        &self.settings
    }

    /// The FE track.
    pub fn track(&self) -> &TrackFe {
        &self.track
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The scheme.
    pub fn hht(&self) -> &Hht {
        self.track_stepper.hht()
    }

    /// Number of wheels.
    pub fn wheel_count(&self) -> usize {
        self.wheel_x0.len()
    }

    /// Speed (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.speed
    }

    /// x of wheel `w` at time `t` (m).
    pub fn wheel_x(&self, w: usize, t: f64) -> f64 {
        self.wheel_x0[w] + self.speed * t
    }

    /// The current time (s).
    pub fn time_s(&self) -> f64 {
        self.time
    }

    /// The work counters.
    pub fn stats(&self) -> FeStats {
        self.stats
    }

    /// States as first-order equations would count them: 2 (track DOFs + vehicle DOFs).
    pub fn states(&self) -> usize {
        2 * (self.track.dofs() + self.vehicle.dof_count())
    }

    /// The track's current displacements, velocities and accelerations.
    pub fn track_state(&self) -> &Kinematics {
        &self.track_state
    }

    /// The vehicle's current coordinates, velocities and accelerations.
    pub fn vehicle_state(&self) -> &Kinematics {
        &self.vehicle_state
    }

    /// The contact forces at the current time (N, per wheel).
    pub fn contact_forces(&self) -> &[f64] {
        &self.force
    }

    /// Every wheel must stay on the rail.
    pub fn check_wheels_on_the_track(&self, t: f64) -> Result<(), SimError> {
        let xs: Vec<f64> = (0..self.wheel_count())
            .map(|w| self.wheel_x(w, t))
            .collect();
        check_wheels_on_rail(&xs, t, self.rail_length)
    }

    /// Wheel `w`'s contact geometry at time `t` with the force `force` (for the table's
    /// pressure-centre offset).
    fn wheel_contact(&self, w: usize, t: f64, force: f64) -> WheelContact {
        let x = self.wheel_x(w, t);
        let (alpha, eta) = wheel_angle_and_drop(&self.contact, &self.irregularities, w, x);
        let mut xc = x;
        if let Some(e) = self.contact.contact_point_shift(alpha, force) {
            xc = (x + e).clamp(0.0, self.rail_length);
        }
        let r = self.wheel_rail[w];
        WheelContact {
            x,
            xc,
            point: self.track.rail_point(r, xc),
            alpha,
            eta,
            rail_irregularity: self.irregularities.rail(r, xc),
        }
    }

    /// Whether any wheel's contact point moved by more than the tolerance for `force`; the
    /// wheels are updated.
    fn update_contact_points(&mut self, t: f64) -> bool {
        let mut moved = false;
        for w in 0..self.wheel_count() {
            let c = self.wheel_contact(w, t, self.force[w]);
            moved |= (c.xc - self.wheels[w].xc).abs() > OFFSET_TOLERANCE_M;
            self.wheels[w] = c;
        }
        moved
    }

    /// The clamped-element flexibility between wheels j and k (m/N): the element-internal
    /// displacement at j per unit downward force at k, when both are in one element.
    fn clamped_flexibility(&self, j: usize, k: usize) -> f64 {
        let (a, b) = (&self.wheels[j], &self.wheels[k]);
        if self.wheel_rail[j] != self.wheel_rail[k] || a.point.element != b.point.element {
            return 0.0;
        }
        -self.track.clamped_element_response(b.xc, -1.0, a.xc)
    }

    /// The static equilibrium at t = 0 (module docs); sets the state. Returns the forces.
    pub fn static_equilibrium(&mut self) -> Result<FeStatic, SimError> {
        self.time = 0.0;
        let nw = self.wheel_count();
        let rigid = self.rigid_rail_guess()?;
        let mut w = DVector::from_vec(rigid.displacements);
        self.lower_wheelsets_on_their_flats(&mut w);
        self.force = rigid.wheel_forces;
        let scale = self.force_scale * nw as f64;
        let mut residual = self.static_residual(&w)?;
        for iteration in 0..40 {
            if residual.0.amax() <= 1e-10 * scale {
                return Ok(self.set_static_state(w, iteration));
            }
            let step = self
                .static_jacobian(&residual.1)
                .lu()
                .solve(&residual.0)
                .ok_or_else(|| {
                    SimError::numerical(
                        Stage::FeStaticEquilibrium,
                        NumericalFailure::Singular,
                        "singular Jacobian: a body is not supported (is every wheel in contact?)",
                    )
                })?;
            let mut lambda = 1.0;
            loop {
                let trial = &w - &step * lambda;
                let saved = (self.force.clone(), self.wheels.clone());
                let r = self.static_residual(&trial)?;
                if r.0.amax() < residual.0.amax() || lambda < 1e-6 {
                    (w, residual) = (trial, r);
                    break;
                }
                (self.force, self.wheels) = saved;
                lambda *= 0.5;
            }
        }
        Err(SimError::numerical(
            Stage::FeStaticEquilibrium,
            NumericalFailure::NotConverged {
                iterations: Some(40),
                residual: Some(residual.0.amax()),
            },
            format!(
                "Newton's method did not converge in 40 iterations (residual {:.3e} N); check \
                 the contact law and the track stiffness",
                residual.0.amax()
            ),
        ))
    }

    /// The vehicle on a rigid rail with the track's mean static point compliance at the wheels
    /// in series with the contact: the initial guess of the static solve.
    fn rigid_rail_guess(&self) -> Result<crate::vehicle::StaticState, SimError> {
        let nw = self.wheel_count();
        let mut c = 0.0;
        for j in 0..nw {
            c += self.static_flexibilities(j)?[j] / nw as f64;
        }
        self.vehicle
            .static_on_rigid_rail(|d| {
                let f = self.contact.force_in_series(ROUND_WHEEL_ANGLE, d, c).1;
                (f.force_n, f.stiffness_n_per_m)
            })
            .map_err(|e| match e {
                SimError::Numerical {
                    failure, detail, ..
                } => SimError::numerical(Stage::FeStaticEquilibrium, failure, detail),
                e => SimError::invalid("fe static equilibrium", e.to_string()),
            })
    }

    /// Lower each wheelset by the larger flat drop of its wheels (so that every wheel starts
    /// in contact, as in the modal model).
    fn lower_wheelsets_on_their_flats(&self, w: &mut DVector<f64>) {
        let info = self.vehicle.wheels();
        let mut lowered = Vec::new();
        for i in info {
            if lowered.contains(&i.bounce_dof) {
                continue;
            }
            lowered.push(i.bounce_dof);
            let drop = (0..self.wheel_count())
                .filter(|&v| info[v].bounce_dof == i.bounce_dof)
                .map(|v| flat_drop(&self.contact, &self.irregularities, v, self.wheel_x(v, 0.0)))
                .fold(0.0, f64::max);
            w[i.bounce_dof] -= drop;
        }
    }

    /// Static flexibilities of the FE track from wheel k to every wheel j at their contact
    /// points: the displacement at j (down positive) per unit load at k, clamped-element part
    /// included.
    fn static_flexibilities(&self, k: usize) -> Result<Vec<f64>, SimError> {
        let load = RailLoad {
            rail: self.wheel_rail[k],
            x_m: self.wheels[k].xc,
            load_n: 1.0,
        };
        let st = self.track.static_solve(&[load])?;
        Ok((0..self.wheel_count())
            .map(|j| -st.rail_displacement(self.wheel_rail[j], self.wheels[j].xc))
            .collect())
    }

    /// The static contact forces for vehicle coordinates `w` (into `self.force`, with the
    /// table's contact points iterated), and the residual K_v w − F_ext − Bᵀ F with the
    /// matrices the Jacobian needs.
    fn static_residual(
        &mut self,
        w: &DVector<f64>,
    ) -> Result<(DVector<f64>, StaticLinearisation), SimError> {
        let nw = self.wheel_count();
        let wheel_z = &self.wheel_map * w;
        let mut flex = DMatrix::zeros(nw, nw);
        for _ in 0..OFFSET_PASSES {
            for k in 0..nw {
                let column = self.static_flexibilities(k)?;
                for j in 0..nw {
                    flex[(j, k)] = column[j];
                }
            }
            let delta_star: Vec<f64> = (0..nw)
                .map(|j| {
                    let c = &self.wheels[j];
                    compression(0.0, c.rail_irregularity, wheel_z[j], c.eta)
                })
                .collect();
            let angles: Vec<f64> = self.wheels.iter().map(|c| c.alpha).collect();
            solve_contact(
                &self.contact,
                &angles,
                &delta_star,
                &flex,
                self.force_scale,
                &mut self.force,
            )?;
            if !self.update_contact_points(0.0) {
                break;
            }
        }
        let stiffness: Vec<f64> = (0..nw)
            .map(|j| {
                let delta = self.compression_with(j, &flex, &wheel_z);
                self.contact
                    .force(self.wheels[j].alpha, delta)
                    .stiffness_n_per_m
            })
            .collect();
        let f = DVector::from_column_slice(&self.force);
        let r = self.vehicle.stiffness_matrix() * w
            - DVector::from_column_slice(self.vehicle.external_force())
            - self.wheel_map.transpose() * f;
        Ok((r, StaticLinearisation { flex, stiffness }))
    }

    /// Static compression of wheel j for the current forces.
    fn compression_with(&self, j: usize, flex: &DMatrix<f64>, wheel_z: &DVector<f64>) -> f64 {
        let c = &self.wheels[j];
        let v: f64 = -(0..self.wheel_count())
            .map(|k| flex[(j, k)] * self.force[k])
            .sum::<f64>();
        compression(v, c.rail_irregularity, wheel_z[j], c.eta)
    }

    /// K_v + Bᵀ (I + k A)⁻¹ k B.
    fn static_jacobian(&self, lin: &StaticLinearisation) -> DMatrix<f64> {
        let nw = self.wheel_count();
        let k = DMatrix::from_diagonal(&DVector::from_column_slice(&lin.stiffness));
        let s = (DMatrix::identity(nw, nw) + &k * &lin.flex)
            .lu()
            .solve(&k)
            .unwrap_or_else(|| DMatrix::zeros(nw, nw));
        self.vehicle.stiffness_matrix() + self.wheel_map.transpose() * s * &self.wheel_map
    }

    /// Set the dynamic state to the static solution for vehicle coordinates `w` and the
    /// current forces.
    fn set_static_state(&mut self, w: DVector<f64>, iterations: usize) -> FeStatic {
        let loads = self.loads();
        let st = self
            .track
            .static_solve(&loads)
            .expect("contact points lie on the rail");
        self.track_state = Kinematics::at_rest(st.displacements().to_vec());
        self.vehicle_state = Kinematics::at_rest(w.iter().copied().collect());
        self.time = 0.0;
        FeStatic {
            iterations,
            forces: self.forces(),
        }
    }

    /// The contact loads on the rails.
    fn loads(&self) -> Vec<RailLoad> {
        (0..self.wheel_count())
            .map(|w| RailLoad {
                rail: self.wheel_rail[w],
                x_m: self.wheels[w].xc,
                load_n: self.force[w],
            })
            .collect()
    }

    /// The known weighted track load of a step: −α L_n (L_n = −Σ F N at the current points).
    fn track_known_load(&self) -> Vec<f64> {
        let alpha = self.hht().alpha;
        let mut f = vec![0.0; self.track.dofs()];
        for (c, &force) in self.wheels.iter().zip(&self.force) {
            for (&d, &n) in c.point.dofs.iter().zip(&c.point.shape) {
                f[d] += alpha * force * n;
            }
        }
        f
    }

    /// The known weighted vehicle load: F_ext − α Bᵀ F_n.
    fn vehicle_known_load(&self) -> Vec<f64> {
        let alpha = self.hht().alpha;
        let bf = self.wheel_map.transpose() * DVector::from_column_slice(&self.force);
        self.vehicle
            .external_force()
            .iter()
            .zip(bf.iter())
            .map(|(e, b)| e - alpha * b)
            .collect()
    }

    /// Advance one time step (module docs). On error (the contact solve failed, or the state
    /// is not finite) the state is left at the last good step.
    pub fn step(&mut self) -> Result<(), SimError> {
        let t = self.time + self.hht().step_s;
        let alpha = self.hht().alpha;
        let nw = self.wheel_count();
        let mut a_track = self.track_known_load();
        self.track_stepper.begin(&self.track_state, &mut a_track);
        let mut a_vehicle = self.vehicle_known_load();
        self.vehicle_stepper
            .begin(&self.vehicle_state, &mut a_vehicle);
        self.stats.back_substitutions += 1;
        // Vehicle: w_j = B_j (w̃ + βh² a*) + vehicle flexibility · F.
        let wheel_z0: Vec<f64> = (0..nw)
            .map(|j| {
                let info = self.vehicle.wheels()[j];
                let z = |i: usize| self.vehicle_stepper.displacement(i, a_vehicle[i]);
                z(info.bounce_dof) + info.y_m * z(info.roll_dof)
            })
            .collect();
        let saved = (self.force.clone(), self.wheels.clone());
        self.update_contact_points(t);
        for pass in 1..=OFFSET_PASSES {
            if let Err(e) = self.solve_step_contact(&a_track, &wheel_z0) {
                (self.force, self.wheels) = saved;
                let failure = match e {
                    SimError::Numerical { failure, .. } => failure,
                    _ => NumericalFailure::NotConverged {
                        iterations: None,
                        residual: None,
                    },
                };
                return Err(self.diverged(t, failure, &e.to_string()));
            }
            // With a table the contact point follows the force; Hertz is done in one pass.
            if !self.contact.has_pressure_centre_offset() || pass == OFFSET_PASSES {
                break;
            }
            let before = self.wheels.clone();
            if !self.update_contact_points(t) {
                self.wheels = before;
                break;
            }
        }
        // a = a* − (1 + α) Σ_k F_k K̂⁻¹ N_k, and the vehicle's a* + (1 + α) K̂_v⁻¹ Bᵀ F.
        for k in 0..nw {
            let f = (1.0 + alpha) * self.force[k];
            if f == 0.0 {
                continue;
            }
            let shape = self.wheels[k].point.shape;
            for (col, n) in self.influence[k].columns.iter().zip(shape) {
                let s = f * n;
                a_track.iter_mut().zip(col).for_each(|(a, c)| *a -= s * c);
            }
        }
        let fv = &self.vehicle_influence * DVector::from_column_slice(&self.force) * (1.0 + alpha);
        a_vehicle
            .iter_mut()
            .zip(fv.iter())
            .for_each(|(a, f)| *a += f);
        if !a_track.iter().chain(&a_vehicle).all(|a| a.is_finite()) {
            (self.force, self.wheels) = saved;
            let failure = NumericalFailure::NonFinite;
            return Err(self.diverged(t, failure, "the accelerations are not finite"));
        }
        self.track_stepper.end(&a_track, &mut self.track_state);
        self.vehicle_stepper
            .end(&a_vehicle, &mut self.vehicle_state);
        self.time = t;
        self.stats.steps += 1;
        Ok(())
    }

    /// The contact forces of a step at the current contact points, given a* of the track
    /// (`a_track`) and the wheels' displacements without contact force (`wheel_z0`).
    fn solve_step_contact(&mut self, a_track: &[f64], wheel_z0: &[f64]) -> Result<(), SimError> {
        let nw = self.wheel_count();
        let weight = (1.0 + self.hht().alpha) * self.hht().beta_h2();
        for j in 0..nw {
            let point = self.wheels[j].point;
            self.stats.back_substitutions +=
                self.influence[j].ensure(&self.track_stepper, self.wheel_rail[j], &point);
        }
        let mut delta_star = vec![0.0; nw];
        let mut flex = DMatrix::zeros(nw, nw);
        for j in 0..nw {
            let c = &self.wheels[j];
            let v: f64 = (0..4)
                .map(|i| {
                    let d = c.point.dofs[i];
                    c.point.shape[i] * self.track_stepper.displacement(d, a_track[d])
                })
                .sum();
            delta_star[j] = compression(v, c.rail_irregularity, wheel_z0[j], c.eta);
            for k in 0..nw {
                let track = self.influence[k].flexibility(&self.wheels[k].point.shape, &c.point);
                flex[(j, k)] = weight * track
                    + self.vehicle_flexibility[(j, k)]
                    + self.clamped_flexibility(j, k);
            }
        }
        let angles: Vec<f64> = self.wheels.iter().map(|c| c.alpha).collect();
        let sweeps = solve_contact(
            &self.contact,
            &angles,
            &delta_star,
            &flex,
            self.force_scale,
            &mut self.force,
        )?;
        self.stats.contact_sweeps += sweeps as u64;
        Ok(())
    }

    /// The step to `t` failed (`failure`, because of `why`).
    fn diverged(&self, t: f64, failure: NumericalFailure, why: &str) -> SimError {
        let detail = format!("at t = {t:.6} s: {why}");
        SimError::numerical(Stage::FeTimeIntegration, failure, detail)
    }

    /// The interaction forces at the current state, in the modal model's layout
    /// ([`Forces`]: contact force, contact point, rail displacement at it (clamped-element part
    /// included), wheel displacement, compression per wheel; every railpad force).
    pub fn forces(&self) -> Forces {
        let nw = self.wheel_count();
        let u = &self.track_state.u;
        let mut f = Forces {
            contact_n: self.force.clone(),
            ..Forces::default()
        };
        for j in 0..nw {
            let c = &self.wheels[j];
            let mut v: f64 = (0..4).map(|i| c.point.shape[i] * u[c.point.dofs[i]]).sum();
            for k in 0..nw {
                v -= self.clamped_flexibility(j, k) * self.force[k];
            }
            let wz = self.vehicle.wheel_displacement(j, &self.vehicle_state.u);
            f.contact_x_m.push(c.xc);
            f.rail_z_m.push(v);
            f.wheel_z_m.push(wz);
            f.compression_m
                .push(compression(v, c.rail_irregularity, wz, c.eta));
        }
        let n_s = self.track.sleeper_count();
        f.railpad_n = (0..2 * n_s)
            .map(|i| self.railpad_force(i / n_s, i % n_s))
            .collect();
        f.design = self
            .design_wheels
            .iter()
            .map(|&w| self.design_sample(w))
            .collect();
        f
    }

    /// The rail bending moment (N m, sagging +) at wheel `w`'s contact point
    /// ([`TrackFe::rail_moment`] with every contact force on its rail).
    pub fn rail_moment(&self, w: usize) -> f64 {
        let r = self.wheel_rail[w];
        let loads: Vec<(f64, f64)> = (0..self.wheel_count())
            .filter(|&v| self.wheel_rail[v] == r)
            .map(|v| (self.wheels[v].xc, -self.force[v]))
            .collect();
        self.track
            .rail_moment(&self.track_state.u, r, self.wheels[w].xc, &loads)
    }

    /// Wheel `w`'s design quantities ([`crate::track::bending`]) at the current state.
    fn design_sample(&self, w: usize) -> DesignSample {
        let fe = &self.track;
        let seats: Vec<f64> = (0..fe.sleeper_count()).map(|s| fe.sleeper_x(s)).collect();
        let first = near_sleepers(self.wheels[w].xc, &seats);
        let st = &self.track_state;
        let values = |s: usize| SleeperValues {
            seat_moment_nm: [0, 1].map(|r| fe.sleeper_moment(&st.u, &st.v, &st.a, s, fe.seat_y(r))),
            centre_moment_nm: fe.sleeper_moment(&st.u, &st.v, &st.a, s, 0.0),
            ballast_n: fe.ballast_force_of(&st.u, &st.v, s),
        };
        DesignSample {
            rail: self.wheel_rail[w],
            rail_moment_nm: self.rail_moment(w),
            first_sleeper: first,
            sleepers: std::array::from_fn(|k| values(first + k)),
        }
    }

    /// Railpad force of rail `r` at sleeper `s` (N, compression positive): k_p χ + c_p χ̇.
    pub fn railpad_force(&self, r: usize, s: usize) -> f64 {
        let fe = &self.track;
        let (kp, cp) = fe.railpad_coefficients();
        let rail = fe.rail_w_dof(r, fe.sleeper_station(s));
        let seat = fe.sleeper_w_dof(s, fe.seat_node(r));
        let st = &self.track_state;
        kp * pad_compression(st.u[rail], st.u[seat]) + cp * pad_compression(st.v[rail], st.v[seat])
    }
}

/// The flexibilities and contact stiffnesses of a static residual evaluation.
struct StaticLinearisation {
    flex: DMatrix<f64>,
    stiffness: Vec<f64>,
}

/// Refuse what the FE model does not represent, naming the key.
fn check_representable(scenario: &Scenario) -> Result<(), SimError> {
    let t = &scenario.track;
    if t.rail_damping_ratio != 0.0 {
        return Err(SimError::NotInFeModel {
            what: "track.rail_damping_ratio".into(),
            detail: format!(
                "{}; the FE model has no modal rail damping (Table 1 gives 0): set it to 0",
                t.rail_damping_ratio
            ),
        });
    }
    if t.railpad.law != RailpadLaw::Linear {
        return Err(SimError::NotInFeModel {
            what: "track.railpad.law".into(),
            detail: "only \"linear\" pads are in the FE model, no tension-less or curve pads"
                .into(),
        });
    }
    if t.ballast.tension_less || !t.ballast.voided_sleepers.is_empty() {
        return Err(SimError::NotInFeModel {
            what: "track.ballast.tension_less / track.ballast.voided_sleepers".into(),
            detail: "the FE model has linear ballast only, no tension-less ballast or voided \
                     sleepers"
                .into(),
        });
    }
    if (scenario.vehicle.wheel_lateral_half_spacing_m - t.rail_seat_m).abs() > 1e-9 {
        return Err(SimError::invalid(
            "vehicle.wheel_lateral_half_spacing_m",
            format!(
                "{} m; the wheels run on the rails, so it must equal track.rail_seat_m = {} m",
                scenario.vehicle.wheel_lateral_half_spacing_m, t.rail_seat_m
            ),
        ));
    }
    Ok(())
}
