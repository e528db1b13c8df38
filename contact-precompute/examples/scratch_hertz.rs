use contact_precompute::case::{CaseSettings, ContactModel};
use contact_precompute::solver::QpSolver;
use tables::{Geometry, WheelSurface};
fn main() {
    let mut g = Geometry::paper();
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map(|s| s.as_str()).unwrap_or("round");
    let alpha: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let load: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(1e5);
    if kind == "round" { g.surface = WheelSurface::Round; }
    let m = ContactModel::new(&g).unwrap();
    let h = m.hertz().solve(load).unwrap();
    println!("hertz: a {:.5e} b {:.5e} p0 {:.5e} d {:.6e} k {:.5e}", h.semi_axis_x_m, h.semi_axis_y_m, h.max_pressure_pa, h.approach_m, h.hertz_constant);
    let ns: Vec<u32> = std::env::var("NS").unwrap_or("10,16,20".into()).split(",").map(|s| s.parse().unwrap()).collect();
    for &n in &ns {
        let asps: Vec<f64> = std::env::var("ASP").unwrap_or("4".into()).split(",").map(|s| s.parse().unwrap()).collect();
        for &asp in &asps {
        let mut s = CaseSettings::default();
        s.mesh.cells_across = n; s.mesh.max_aspect = asp;
        let t = std::time::Instant::now();
        let c = m.solve_case(&QpSolver::default(), &s, alpha.to_radians(), load).unwrap();
        let r = c.result;
        // semi-axes from pressure second moments: <x^2> = a^2/5
        let gr = &c.problem.grid; let p = &c.solution.pressure_pa;
        let (mut s0, mut sxx, mut syy) = (0.0,0.0,0.0);
        for iy in 0..gr.ny { for ix in 0..gr.nx { let v = p[iy*gr.nx+ix]; s0+=v; let x = gr.x(ix)-r.pressure_centre_x_m; let y = gr.y(iy); sxx += v*x*x; syy += v*y*y; } }
        let a = (5.0*sxx/s0).sqrt(); let b = (5.0*syy/s0).sqrt();
        println!("n {n:3} asp {asp:5} cells {:5} d {:.6e} ({:+.3}%) a {:+.3}% b {:+.3}% p0 {:+.3}% it {} solves {} viol {:.2e} t {:.2}s cx {:.3e} patch {:?} {:?}",
          r.cells, r.elastic_approach_m, 100.0*(r.elastic_approach_m/h.approach_m-1.0), 100.0*(a/h.semi_axis_x_m-1.0), 100.0*(b/h.semi_axis_y_m-1.0), 100.0*(r.max_pressure_pa/h.max_pressure_pa-1.0), r.iterations, c.solves, r.complementarity_violation, t.elapsed().as_secs_f64(), r.pressure_centre_x_m, r.patch_x_m, r.patch_y_m);
        }
    }
}
