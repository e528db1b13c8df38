//! Evaluate a table's contact law at given points, for checks from other languages (the
//! Python package's tests compare its `ContactLaw` with this, bit for bit).
//!
//! `cargo run -p tables --example law_eval -- TABLE.rmct fit|raw < points.csv`
//!
//! Each input line is `alpha_rad,delta_m,force_n`; each output line is
//! `force_n,stiffness_n_per_m,pressure_centre_offset_m,rigid_drop_m` with
//! F(alpha, delta), dF/d delta (alpha, delta), e(alpha, force) and eta(alpha), in Rust's
//! shortest round-trip formatting, so parsing them gives the same `f64` bit for bit. The
//! last line is the out-of-range counts, `counts,BELOW,ABOVE,OUTSIDE`.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use tables::{ContactLaw, ForceModel};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("law_eval: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, model] = &args[..] else {
        return Err("usage: law_eval TABLE.rmct fit|raw < points.csv".into());
    };
    let model = match model.as_str() {
        "fit" => ForceModel::Fit,
        "raw" => ForceModel::Raw,
        m => return Err(format!("force model {m:?}; allowed fit or raw")),
    };
    let table = tables::read_file(path).map_err(|e| e.to_string())?;
    let law = ContactLaw::new(&table, model).map_err(|e| e.to_string())?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|e| e.to_string())?;
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{line:?}: {e}"))?;
        let [alpha, delta, force] = v[..] else {
            return Err(format!("{line:?}: expected alpha_rad,delta_m,force_n"));
        };
        let f = law.force(alpha, delta);
        let e = law.pressure_centre_offset(alpha, force);
        let eta = law.rigid_drop(alpha);
        writeln!(out, "{},{},{e},{eta}", f.force_n, f.stiffness_n_per_m)
            .map_err(|e| e.to_string())?;
    }
    let c = law.out_of_range();
    writeln!(
        out,
        "counts,{},{},{}",
        c.below_load_range, c.above_load_range, c.outside_angle_range
    )
    .map_err(|e| e.to_string())
}
