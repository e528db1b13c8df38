//! GMRES with right preconditioning and no restart (Saad & Schultz, "GMRES: a generalized
//! minimal residual algorithm for solving nonsymmetric linear systems", SIAM J. Sci. Stat.
//! Comput. 7 (1986) 856–869; the flexible form of Saad 1993, which keeps the preconditioned
//! basis vectors so that the solution costs no further preconditioner solve). For systems
//! whose preconditioner leaves a few dozen iterations, such as the static equilibrium's Newton
//! steps ([`crate::model::Model::static_equilibrium`]).

/// The solution of A x = b, with `apply(v, out)` writing A v and `precondition(v, out)` an
/// approximation of A⁻¹ v, when the residual ‖b − A x‖₂ falls to `rtol` ‖b‖₂ within
/// `max_iterations` (and the iterations taken); None otherwise. The basis is orthogonalised
/// by modified Gram–Schmidt, twice.
pub fn gmres(
    b: &[f64],
    rtol: f64,
    max_iterations: usize,
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&[f64], &mut [f64]),
) -> Option<(Vec<f64>, usize)> {
    let n = b.len();
    let beta = norm(b);
    if beta == 0.0 {
        return Some((vec![0.0; n], 0));
    }
    if !beta.is_finite() {
        return None;
    }
    let mut v: Vec<Vec<f64>> = vec![b.iter().map(|x| x / beta).collect()];
    let mut z: Vec<Vec<f64>> = Vec::new();
    // The columns of the Hessenberg matrix, reduced to upper triangular by the rotations.
    let mut r: Vec<Vec<f64>> = Vec::new();
    let (mut cs, mut sn): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let mut g = vec![beta];
    for j in 0..max_iterations {
        let mut zj = vec![0.0; n];
        precondition(&v[j], &mut zj);
        let mut w = vec![0.0; n];
        apply(&zj, &mut w);
        z.push(zj);
        let mut col = vec![0.0; j + 2];
        for _ in 0..2 {
            for (i, vi) in v.iter().enumerate() {
                let hij = dot(vi, &w);
                col[i] += hij;
                w.iter_mut().zip(vi).for_each(|(w, v)| *w -= hij * v);
            }
        }
        let hn = norm(&w);
        col[j + 1] = hn;
        for i in 0..j {
            let t = cs[i] * col[i] + sn[i] * col[i + 1];
            col[i + 1] = -sn[i] * col[i] + cs[i] * col[i + 1];
            col[i] = t;
        }
        let d = col[j].hypot(col[j + 1]);
        if !(d > 0.0) || !d.is_finite() {
            return None;
        }
        let (c, s) = (col[j] / d, col[j + 1] / d);
        col[j] = d;
        col[j + 1] = 0.0;
        cs.push(c);
        sn.push(s);
        g.push(-s * g[j]);
        g[j] *= c;
        r.push(col);
        if g[j + 1].abs() <= rtol * beta || hn == 0.0 {
            return Some((solution(&r, &g, &z, n), j + 1));
        }
        v.push(w.iter().map(|x| x / hn).collect());
    }
    None
}

/// x = Z y with R y = g (R upper triangular, stored by columns).
fn solution(r: &[Vec<f64>], g: &[f64], z: &[Vec<f64>], n: usize) -> Vec<f64> {
    let m = r.len();
    let mut y = g[..m].to_vec();
    for i in (0..m).rev() {
        for k in i + 1..m {
            y[i] -= r[k][i] * y[k];
        }
        y[i] /= r[i][i];
    }
    let mut x = vec![0.0; n];
    for (yk, zk) in y.iter().zip(z) {
        x.iter_mut().zip(zk).for_each(|(x, z)| *x += yk * z);
    }
    x
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    crate::numeric::kernels::dot(a, b)
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A nonsymmetric, diagonally weighted test matrix: 4 on the diagonal, a band of ±1 and
    /// a few far entries.
    fn matrix(n: usize) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = 4.0 + (i % 7) as f64;
            if i + 1 < n {
                a[i * n + i + 1] = -1.0;
                a[(i + 1) * n + i] = 0.5;
            }
            a[i * n + (i * 13 + 5) % n] += 0.3;
        }
        a
    }

    /// max |a_i − b_i|.
    fn max_difference(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    }

    fn multiply(a: &[f64], n: usize, x: &[f64], out: &mut [f64]) {
        for i in 0..n {
            out[i] = dot(&a[i * n..(i + 1) * n], x);
        }
    }

    #[test]
    fn solves_to_the_tolerance_and_a_perfect_preconditioner_takes_one_iteration() {
        let n = 60;
        let a = matrix(n);
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 0.1).collect();
        let mut b = vec![0.0; n];
        multiply(&a, n, &x_true, &mut b);
        // Jacobi preconditioner.
        let diag: Vec<f64> = (0..n).map(|i| a[i * n + i]).collect();
        let (x, iterations) = gmres(
            &b,
            1e-13,
            n,
            |v, out| multiply(&a, n, v, out),
            |v, out| {
                out.iter_mut()
                    .zip(v)
                    .zip(&diag)
                    .for_each(|((o, v), d)| *o = v / d)
            },
        )
        .expect("converges within n iterations");
        let mut ax = vec![0.0; n];
        multiply(&a, n, &x, &mut ax);
        let res: f64 = ax
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(res <= 1e-12 * norm(&b), "residual {res:e}");
        let err = max_difference(&x, &x_true);
        assert!(err < 1e-11, "error {err:e} after {iterations} iterations");
        assert!(iterations < n / 2, "{iterations} iterations");
        // With A⁻¹ itself as the preconditioner (here: the known solution's direction), one
        // iteration: the Krylov space of A A⁻¹ b = b holds the answer.
        let (x1, it1) = gmres(
            &b,
            1e-13,
            n,
            |v, out| multiply(&a, n, v, out),
            |v, out| {
                let s = dot(v, &b) / dot(&b, &b);
                out.iter_mut().zip(&x_true).for_each(|(o, x)| *o = s * x);
            },
        )
        .unwrap();
        assert_eq!(it1, 1);
        let err = max_difference(&x1, &x_true);
        assert!(err < 1e-12, "{err:e}");
    }

    #[test]
    fn gives_up_when_the_iterations_are_too_few() {
        let n = 40;
        let a = matrix(n);
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let none = gmres(
            &b,
            1e-14,
            2,
            |v, out| multiply(&a, n, v, out),
            |v, out| out.copy_from_slice(v),
        );
        assert!(none.is_none());
        assert_eq!(
            gmres(&vec![0.0; n], 1e-14, 2, |_, _| {}, |_, _| {}),
            Some((vec![0.0; n], 0))
        );
    }
}
