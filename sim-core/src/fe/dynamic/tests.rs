use super::storage::CsrPair;
use super::*;
use crate::contact::irregularity::CorrugationSettings;
use crate::fe::beam::timoshenko_beam;
use crate::fe::eigen::{eigenvector, lowest_eigenvalues};
use crate::fe::track::{RailLoad, TrackFe};
use crate::integrate::hht::Hht;
use crate::numeric::band::{Ldlt, RowLdlt, SymBandMatrix};
use crate::run::scenario::Scenario;
use crate::track::railpad::RailpadLaw;
use crate::track::TrackSettings;
use tables::FlatKind;

/// The benchmark scenario without a flat, the wheelset's front at `start`.
fn level(start: f64) -> Scenario {
    let mut s = Scenario::benchmark();
    s.irregularity.flat.kind = FlatKind::None;
    s.run.start_m = Some(start);
    s
}

/// Upward zero crossings of a sampled signal (linear interpolation), in sample units.
fn upward_crossings(x: &[f64]) -> Vec<f64> {
    (1..x.len())
        .filter(|&i| x[i - 1] < 0.0 && x[i] >= 0.0)
        .map(|i| (i - 1) as f64 + x[i - 1] / (x[i - 1] - x[i]))
        .collect()
}

/// Free vibration of a free-free Timoshenko FE beam (2 m of rail, 20 elements) in its
/// first flexural mode, 40 steps per period: the average-acceleration rule oscillates at
/// ω̄ = (2/h) atan(ω h / 2) (the rule's exact period elongation, Hughes 1987 §9.3) with ω
/// the FE eigenfrequency — measured within 1e-5 — which is 0.2 % below ω; HHT-α with
/// α = −0.1 decays at the same frequency to within 0.1 %.
#[test]
fn free_vibration_has_the_fe_frequency_with_the_schemes_period_elongation() {
    let rail = TrackSettings::default().rail;
    let beam = timoshenko_beam(&rail, 2.0, 20).unwrap();
    let n = beam.dofs();
    let lambda = lowest_eigenvalues(&beam.stiffness, &beam.mass, 3, 1e-14).unwrap()[2];
    let omega = lambda.sqrt();
    let phi = eigenvector(&beam.stiffness, &beam.mass, lambda);
    let h = 2.0 * std::f64::consts::PI / omega / 40.0;
    let zero = SymBandMatrix::zeros(n, 3);
    let load = vec![0.0; n];
    for alpha in [0.0, -0.1] {
        let hht = Hht::new(alpha, h).unwrap();
        let ops = BandOperators::new(&beam.stiffness, &beam.mass, &zero, &hht).unwrap();
        let mut stepper = Stepper::new(hht, ops);
        let mut st = Kinematics::at_rest(phi.clone());
        st.a = phi.iter().map(|p| -lambda * p).collect();
        let mut tip = vec![st.u[0]];
        for _ in 0..400 {
            stepper.step(&mut st, &load, &load);
            tip.push(st.u[0]);
        }
        let c = upward_crossings(&tip);
        let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64 * h;
        let measured = 2.0 * std::f64::consts::PI / period;
        let expected = 2.0 / h * (omega * h / 2.0).atan();
        println!(
            "alpha {alpha}: omega FE {omega:.4} rad/s, scheme {expected:.4}, measured \
             {measured:.4} ({:+.2e}); final amplitude {:.4} of the initial",
            measured / expected - 1.0,
            tip.iter()
                .rev()
                .take(40)
                .fold(0.0f64, |m, x| m.max(x.abs()))
                / tip[0].abs()
        );
        let tol = if alpha == 0.0 { 1e-5 } else { 1e-3 };
        assert!(
            (measured / expected - 1.0).abs() < tol,
            "{measured} vs {expected}"
        );
        assert!(
            measured / omega - 1.0 < -1e-3,
            "the period elongation is visible"
        );
    }
}

/// The energy ½ vᵀMv + ½ uᵀKu of an undamped FE track (7 sleepers, pads and ballast
/// without dashpots) released from a static deflection is conserved by the
/// average-acceleration rule to 1e-9 over 2000 steps, and dissipated by HHT-α.
#[test]
fn undamped_average_acceleration_conserves_energy() {
    let mut t = TrackSettings {
        sleepers: 7,
        ..TrackSettings::default()
    };
    t.railpad.damping_n_s_per_m = 0.0;
    t.ballast.damping_n_s_per_m2 = 0.0;
    let fe = TrackFe::new(&t, 4).unwrap();
    let n = fe.dofs();
    let load = RailLoad {
        rail: 0,
        x_m: 1.71,
        load_n: 50e3,
    };
    let u0 = fe.static_solve(&[load]).unwrap().displacements().to_vec();
    // Released: M a0 = −K u0.
    let mut a0 = vec![0.0; n];
    fe.stiffness().mul_vec(&u0, &mut a0);
    a0.iter_mut().for_each(|a| *a = -*a);
    Ldlt::factor(fe.mass()).unwrap().solve_in_place(&mut a0);
    let energy = |st: &Kinematics| {
        let (mut mv, mut ku) = (vec![0.0; n], vec![0.0; n]);
        fe.mass().mul_vec(&st.v, &mut mv);
        fe.stiffness().mul_vec(&st.u, &mut ku);
        0.5 * (0..n)
            .map(|i| st.v[i] * mv[i] + st.u[i] * ku[i])
            .sum::<f64>()
    };
    let zero = vec![0.0; n];
    for alpha in [0.0, -0.05] {
        let hht = Hht::new(alpha, 2e-5).unwrap();
        let ops = BandOperators::new(fe.stiffness(), fe.mass(), fe.damping(), &hht).unwrap();
        let mut stepper = Stepper::new(hht, ops);
        let mut st = Kinematics {
            u: u0.clone(),
            v: vec![0.0; n],
            a: a0.clone(),
        };
        let e0 = energy(&st);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            stepper.step(&mut st, &zero, &zero);
            worst = worst.max((energy(&st) / e0 - 1.0).abs());
        }
        let e1 = energy(&st);
        println!(
            "alpha {alpha}: E0 {e0:.6e} J, after 2000 steps {e1:.6e} J, largest drift {worst:.2e}"
        );
        if alpha == 0.0 {
            assert!(worst < 1e-9, "energy drift {worst}");
        } else {
            assert!(e1 < e0 * (1.0 - 1e-4), "HHT-alpha dissipates: {e1} vs {e0}");
        }
    }
}

/// The static equilibrium carries the weight (1e-8) and its rail displacement under each
/// wheel is the FE static solve's ([`crate::fe::track::TrackStatic::rail_displacement`],
/// clamped-element part included) for its contact forces; a wheelset mid-element and a
/// bogie.
#[test]
fn static_equilibrium_is_the_fe_static_solve_and_carries_the_weight() {
    for kind in ["wheelset", "bogie"] {
        let mut s = level(16.26);
        if kind == "bogie" {
            s.vehicle.kind = crate::vehicle::VehicleKind::Bogie;
            s.run.start_m = Some(18.0);
        }
        let mut sim = FeSimulation::new(&s).unwrap();
        let st = sim.static_equilibrium().unwrap();
        let f = &st.forces;
        let p0 = sim.vehicle().static_wheel_load_n();
        let total: f64 = f.contact_n.iter().sum();
        let weight = p0 * sim.wheel_count() as f64;
        println!(
            "{kind}: {} iterations, forces {:?} N, rail z {:?} m",
            st.iterations, f.contact_n, f.rail_z_m
        );
        assert!((total / weight - 1.0).abs() < 1e-8, "{total} vs {weight}");
        let loads: Vec<RailLoad> = (0..sim.wheel_count())
            .map(|w| RailLoad {
                rail: sim.vehicle().wheels()[w].rail,
                x_m: f.contact_x_m[w],
                load_n: f.contact_n[w],
            })
            .collect();
        let fs = sim.track().static_solve(&loads).unwrap();
        for (w, l) in loads.iter().enumerate() {
            let want = fs.rail_displacement(l.rail, l.x_m);
            assert!(
                (f.rail_z_m[w] / want - 1.0).abs() < 1e-10,
                "{kind} wheel {w}: {} vs {want}",
                f.rail_z_m[w]
            );
            assert!((f.contact_n[w] / p0 - 1.0).abs() < 2e-3);
        }
    }
}

/// Stepping from the static equilibrium at a creeping speed stays there: the static
/// state is an equilibrium of the discrete equations (zero initial accelerations).
#[test]
fn the_static_equilibrium_is_a_fixed_point_of_the_step() {
    let mut s = level(16.26);
    s.run.speed_kmh = 1e-6;
    let mut sim = FeSimulation::new(&s).unwrap();
    let f0 = sim.static_equilibrium().unwrap().forces.contact_n;
    for _ in 0..100 {
        sim.step().unwrap();
    }
    for (f, g) in sim.contact_forces().iter().zip(&f0) {
        assert!((f / g - 1.0).abs() < 1e-9, "{f} vs {g}");
    }
    assert!(sim.stats().contact_sweeps <= 3 * 100, "{:?}", sim.stats());
}

/// A corrugation of 2 mm peak to peak and 0.15 m wavelength at 100 km/h throws the wheels
/// off the rail: the contact force is exactly 0 in flight, contact is made again, and the
/// state stays finite.
#[test]
fn loss_of_contact_passes_cleanly() {
    let mut s = level(15.0);
    s.irregularity.corrugation.push(CorrugationSettings {
        wavelength_m: 0.15,
        amplitude_m: 2e-3,
        from_m: 15.05,
        to_m: 16.0,
        ..CorrugationSettings::default()
    });
    let mut sim = FeSimulation::new(&s).unwrap();
    sim.static_equilibrium().unwrap();
    let (mut flight, mut landed_after_flight, mut peak) = (0, false, 0.0f64);
    for _ in 0..1500 {
        sim.step().unwrap();
        let f = sim.contact_forces()[0];
        assert!(f.is_finite() && f >= 0.0);
        if f == 0.0 {
            flight += 1;
        } else if flight > 0 {
            landed_after_flight = true;
        }
        peak = peak.max(f);
    }
    println!(
        "steps in flight {flight}, peak {peak:.0} N, {:?}",
        sim.stats()
    );
    assert!(flight > 10 && landed_after_flight, "flight {flight}");
    assert!(peak > 1.5 * sim.vehicle().static_wheel_load_n());
}

/// What the FE model does not represent is refused, naming the key.
#[test]
fn unrepresented_features_are_refused_naming_the_key() {
    let mut s = level(16.0);
    s.track.rail_damping_ratio = 0.01;
    let e = FeSimulation::new(&s).err().unwrap().to_string();
    assert!(e.contains("track.rail_damping_ratio"), "{e}");
    let mut s = level(16.0);
    s.track.ballast.tension_less = true;
    let e = FeSimulation::new(&s).err().unwrap().to_string();
    assert!(e.contains("track.ballast.tension_less"), "{e}");
    let mut s = level(16.0);
    s.track.railpad.law = RailpadLaw::TensionLess;
    let e = FeSimulation::new(&s).err().unwrap().to_string();
    assert!(e.contains("track.railpad.law"), "{e}");
    let mut s = level(16.0);
    s.fe.hht_alpha = -0.5;
    let e = FeSimulation::new(&s).err().unwrap().to_string();
    assert!(e.contains("fe.hht_alpha"), "{e}");
}

/// The row-stored factor solves like [`Ldlt`] (1e-12) and the compressed-row product
/// is the banded one, on the benchmark track's effective matrix.
#[test]
fn row_band_factor_and_sparse_product_match_the_band_ones() {
    let fe = TrackFe::new(&TrackSettings::default(), 16).unwrap();
    let n = fe.dofs();
    let a = SymBandMatrix::linear_combination(1.0, fe.mass(), 1e-9, fe.stiffness());
    let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let (mut x, mut y) = (rhs.clone(), rhs.clone());
    RowLdlt::factor(&a).unwrap().solve_in_place(&mut x);
    Ldlt::factor(&a).unwrap().solve_in_place(&mut y);
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (p, q) in x.iter().zip(&y) {
        assert!((p - q).abs() < 1e-12 * scale, "{p} vs {q}");
    }
    let csr = CsrPair::new(fe.damping(), fe.stiffness());
    let z: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
    let mut out = vec![0.0; n];
    csr.apply(&rhs, &z, &mut out);
    let (mut c, mut k) = (vec![0.0; n], vec![0.0; n]);
    fe.damping().mul_vec(&rhs, &mut c);
    fe.stiffness().mul_vec(&z, &mut k);
    let scale = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..n {
        assert!((out[i] - c[i] - k[i]).abs() < 1e-12 * scale);
    }
    println!(
        "benchmark track: {n} DOFs, {} non-zeros in K and C together (band: {})",
        csr.col.len(),
        n * (2 * fe.half_bandwidth() + 1)
    );
}

/// The step divides the output interval.
#[test]
fn the_step_divides_the_output_interval() {
    assert_eq!(FeSimulation::step_for_output(5e-5, 2e-5).1, 3);
    assert_eq!(FeSimulation::step_for_output(4e-5, 2e-5).1, 2);
    assert_eq!(FeSimulation::step_for_output(1e-5, 2e-5).1, 1);
    let (h, n) = FeSimulation::step_for_output(5e-5, 2e-5);
    assert!((h * n as f64 - 5e-5).abs() < 1e-18);
}
