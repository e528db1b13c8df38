//! The per-angle contact law F = k delta_e^gamma (the paper's eq. 9), fitted by least
//! squares in log space over the loads: ln F = ln k + gamma ln delta_e.

use crate::error::ContactError;

/// A fitted power law and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLawFit {
    /// k (N / m^gamma).
    pub k: f64,
    /// gamma (-).
    pub gamma: f64,
    /// RMS residual in log space, sqrt(mean((ln k + gamma ln delta - ln F)^2)) (-).
    pub residual: f64,
}

impl PowerLawFit {
    /// Force of the fitted law at approach `delta` (m).
    pub fn force(&self, delta: f64) -> f64 {
        self.k * delta.powf(self.gamma)
    }
}

/// Fit F = k delta^gamma through the points `(approach_m[j], force_n[j])`.
pub fn fit_power_law(approach_m: &[f64], force_n: &[f64]) -> Result<PowerLawFit, ContactError> {
    if approach_m.len() != force_n.len() || approach_m.len() < 2 {
        return Err(ContactError::invalid(
            "--loads-n",
            format!(
                "{} loads; the fit F = k delta^gamma needs at least 2 distinct loads per angle",
                force_n.len()
            ),
        ));
    }
    if let Some(d) = approach_m
        .iter()
        .chain(force_n)
        .find(|v| !(**v > 0.0 && v.is_finite()))
    {
        return Err(ContactError::invalid(
            "fit data",
            format!("approach or force {d} is not positive; every case must be in contact"),
        ));
    }
    let xs: Vec<f64> = approach_m.iter().map(|d| d.ln()).collect();
    let ys: Vec<f64> = force_n.iter().map(|f| f.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    if sxx <= 0.0 {
        return Err(ContactError::invalid(
            "fit data",
            "all approaches are equal; give loads that differ",
        ));
    }
    let gamma = sxy / sxx;
    let ln_k = my - gamma * mx;
    let ss: f64 = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (ln_k + gamma * x - y).powi(2))
        .sum();
    Ok(PowerLawFit {
        k: ln_k.exp(),
        gamma,
        residual: (ss / n).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_power_law_is_recovered_with_zero_residual() {
        let (k, g) = (9.6e10, 1.5);
        let d: Vec<f64> = (1..=8).map(|i| i as f64 * 2e-5).collect();
        let f: Vec<f64> = d.iter().map(|d| k * d.powf(g)).collect();
        let fit = fit_power_law(&d, &f).unwrap();
        assert!((fit.gamma - g).abs() < 1e-12);
        assert!((fit.k / k - 1.0).abs() < 1e-10);
        assert!(fit.residual < 1e-12);
    }

    #[test]
    fn residual_is_the_rms_log_error() {
        // Two points fit exactly; a third off the line by a factor e^0.3 in F shows up.
        let d = [1e-5, 2e-5, 4e-5];
        let f = [1.0, 2.0, 4.0 * 0.3f64.exp()];
        let fit = fit_power_law(&d, &f).unwrap();
        assert!(fit.residual > 0.05 && fit.residual < 0.3);
    }

    #[test]
    fn one_load_is_refused_with_the_flag_name() {
        let e = fit_power_law(&[1e-5], &[1e4]).unwrap_err().to_string();
        assert!(e.contains("--loads-n"), "{e}");
    }
}
