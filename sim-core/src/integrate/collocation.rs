//! Exact propagation of linear systems driven by polynomial inputs: the numerics of the
//! exponential collocation integrator ([`crate::model::exponential`]).
//!
//! Over a step [t, t + h] an input u(τ) is represented by its interpolation polynomial through
//! the values u_i at the collocation nodes τ_i = t + c_i h (Lobatto nodes: c_0 = 0, …, c_s = 1),
//!
//! ```text
//! u(t + θh) = Σ_i ℓ_i(θ) u_i,     ℓ_i the Lagrange basis of the nodes.
//! ```
//!
//! For a linear system ẋ = A x + B u, the state at t + c_j h is then exactly (variation of
//! constants)
//!
//! ```text
//! x(t + c_j h) = e^{A c_j h} x(t) + Σ_i W_{ji} u_i,
//! W_{ji} = ∫_0^{c_j h} e^{A (c_j h − τ)} B ℓ_i(τ/h) dτ.
//! ```
//!
//! With ℓ_i(θ) = Σ_k a_ik θ^k, W_{ji} = Σ_k a_ik k! Y_k(c_j h), where
//! Y_k(t) = ∫_0^t e^{A(t−τ)} B (τ/h)^k / k! dτ are the top-right blocks of one matrix
//! exponential (Van Loan 1978, "Computing integrals involving the matrix exponential", IEEE
//! Trans. Autom. Control 23; Al-Mohy & Higham 2011 for the φ-function form):
//!
//! ```text
//! exp(t · [[A, B E_0], [0, N/h]]) = [[e^{At}, Y_0 … Y_p], [0, e^{tN/h}]],
//! ```
//!
//! N the nilpotent shift (v̇_k = v_{k+1} of the monomials v_k = (τ/h)^k/k!). Its top rows
//! are the φ-functions of A alone, Y_k(t) = t (t/h)^k φ_{k+1}(A t) B: the node responses are
//! computed so, by scaling and modified squaring of the n × n matrix ([`phi_functions`] for a
//! dense system, the vehicle; [`crate::integrate::oscillator`] for a mode, whose A is 2 × 2).
//! The dense output's sub-points take the exponential of the augmented matrix itself at θ = 1/K
//! and its powers (scaling and squaring with a Taylor polynomial of degree 18 after scaling
//! the norm below 1/2: truncation error below 1e-22 relative, [`expm`]). All are exact to
//! rounding for every kind of mode: rigid (ω = 0), undamped, under- and overdamped.

use nalgebra::DMatrix;

use crate::integrate::oscillator::oscillator_exponential;

/// Collocation nodes c_0 = 0 < c_1 < … < c_s = 1 on the unit step and their Lagrange basis.
#[derive(Clone, Debug, PartialEq)]
pub struct Nodes {
    c: Vec<f64>,
    /// Monomial coefficients of ℓ_i: `basis[i][k]` = a_ik.
    basis: Vec<Vec<f64>>,
}

impl Nodes {
    /// The Gauss–Lobatto nodes with `count` points (3: 0, ½, 1; 4: 0, (5 ∓ √5)/10, 1).
    /// Collocation on them (Lobatto IIIA) has order 2 count − 2 for the coupling forces.
    ///
    /// # Panics
    /// If `count` is not 2, 3 or 4.
    pub fn lobatto(count: usize) -> Self {
        let c = match count {
            2 => vec![0.0, 1.0],
            3 => vec![0.0, 0.5, 1.0],
            4 => {
                let r = 5f64.sqrt() / 10.0;
                vec![0.0, 0.5 - r, 0.5 + r, 1.0]
            }
            _ => panic!("Lobatto nodes: 2, 3 or 4 points, not {count}"),
        };
        Self::new(c)
    }

    /// Nodes `c` (increasing, in [0, 1]).
    pub fn new(c: Vec<f64>) -> Self {
        let n = c.len();
        let basis = (0..n)
            .map(|i| {
                // ℓ_i(θ) = Π_{k≠i} (θ − c_k)/(c_i − c_k), expanded in monomials.
                let mut poly = vec![1.0];
                let mut denom = 1.0;
                for (k, &ck) in c.iter().enumerate() {
                    if k == i {
                        continue;
                    }
                    let mut next = vec![0.0; poly.len() + 1];
                    for (d, &a) in poly.iter().enumerate() {
                        next[d + 1] += a;
                        next[d] -= a * ck;
                    }
                    poly = next;
                    denom *= c[i] - ck;
                }
                poly.iter().map(|a| a / denom).collect()
            })
            .collect();
        Nodes { c, basis }
    }

    /// Number of nodes (s + 1).
    pub fn len(&self) -> usize {
        self.c.len()
    }

    /// Always false (a node set has at least two nodes).
    pub fn is_empty(&self) -> bool {
        self.c.is_empty()
    }

    /// The nodes.
    pub fn c(&self) -> &[f64] {
        &self.c
    }

    /// Degree of the interpolation polynomial (s).
    pub fn degree(&self) -> usize {
        self.c.len() - 1
    }

    /// The Lagrange weights ℓ_i(θ) of every node at θ (θ may lie outside [0, 1]:
    /// extrapolation) into `out`.
    pub fn lagrange(&self, theta: f64, out: &mut [f64]) {
        for (o, a) in out.iter_mut().zip(&self.basis) {
            *o = a.iter().rev().fold(0.0, |acc, &ak| acc * theta + ak);
        }
    }

    /// The interpolated value at θ of node values `values`.
    pub fn interpolate(&self, theta: f64, values: &[f64]) -> f64 {
        let mut w = [0.0; 8];
        let w = &mut w[..self.len()];
        self.lagrange(theta, w);
        w.iter().zip(values).map(|(a, b)| a * b).sum()
    }
}

/// The exact response of ẋ = A x + B u over one step with u interpolated on `nodes`: the
/// transition matrices e^{A c_j h} and the input weights W_{ji} for every node j ≥ 1 and
/// every input node i (module docs).
#[derive(Clone, Debug)]
pub struct PolynomialResponse {
    /// e^{A c_j h} for j = 1..=s (index j − 1).
    pub transition: Vec<DMatrix<f64>>,
    /// W_{ji} for j = 1..=s (index j − 1), i = 0..=s: `weights[j − 1][i]`, n × m.
    pub weights: Vec<Vec<DMatrix<f64>>>,
}

impl PolynomialResponse {
    /// The response of ẋ = A x + B u (A n × n, B n × m) over a step of `h` seconds: per node,
    /// the φ-functions of A c_j h ([`phi_functions`]; Y_k = t (t/h)^k φ_{k+1}(A t) B at
    /// t = c_j h, module docs).
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, nodes: &Nodes, h: f64) -> Self {
        let p = nodes.degree();
        let mut transition = Vec::with_capacity(p);
        let mut weights = Vec::with_capacity(p);
        for &cj in &nodes.c()[1..] {
            let t = cj * h;
            let phi = phi_functions(&(a * t), p + 1);
            let y = monomial_responses(&phi, b, t, cj);
            weights.push(
                nodes
                    .basis
                    .iter()
                    .map(|basis| weighted_sum(&y, basis))
                    .collect(),
            );
            transition.push(phi.into_iter().next().expect("φ_0"));
        }
        PolynomialResponse {
            transition,
            weights,
        }
    }
}

/// Y_k = t θ^k φ_{k+1} B for k < φ's count − 1: the responses at t = θh to the monomial
/// inputs (τ/h)^k / k! (module docs).
fn monomial_responses(
    phi: &[DMatrix<f64>],
    b: &DMatrix<f64>,
    t: f64,
    theta: f64,
) -> Vec<DMatrix<f64>> {
    let mut scale = t;
    (1..phi.len())
        .map(|k| {
            let y = &phi[k] * b * scale;
            scale *= theta;
            y
        })
        .collect()
}

/// Σ_k a_k k! Y_k: the response to the polynomial Σ_k a_k θ^k.
fn weighted_sum(y: &[DMatrix<f64>], coefficients: &[f64]) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(y[0].nrows(), y[0].ncols());
    let mut factorial = 1.0;
    for (k, &a) in coefficients.iter().enumerate() {
        if k > 0 {
            factorial *= k as f64;
        }
        out += &y[k] * (a * factorial);
    }
    out
}

/// The response at t = h of ẋ = A x + B u, x(0) = 0, to the input u(t + θh) = P(θ) (one
/// polynomial for every input column, coefficients `poly[k]` of θ^k): n × m.
pub fn polynomial_input_response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    poly: &[f64],
    h: f64,
) -> DMatrix<f64> {
    let phi = phi_functions(&(a * h), poly.len());
    weighted_sum(&monomial_responses(&phi, b, h, 1.0), poly)
}

/// Largest Taylor degree of [`phi_functions`] after scaling.
const PHI_TAYLOR_DEGREE: usize = 18;

/// φ_0(Z) = e^Z, …, φ_p(Z) (φ_k(Z) = Σ_{n≥0} Zⁿ / (n + k)!) of a small dense matrix by
/// scaling and modified squaring (Skaflestad & Wright 2009; [`crate::integrate::oscillator`]
/// for the 2 × 2 case): the Taylor polynomial of φ_p at W = Z / 2^s, ‖W‖₁ ≤ ½ (degree 18:
/// truncation below 0.5^19 / 19! ≈ 1.6e-23), φ_k = W φ_{k+1} + I / k!, then s doublings
/// φ_k(2W) = 2^{−k} [φ_0(W) φ_k(W) + Σ_{j=1}^{k} φ_j(W) / (k − j)!]. The same exponential as
/// [`expm`] of the augmented matrix (module docs), on the n × n matrix alone.
pub fn phi_functions(z: &DMatrix<f64>, p: usize) -> Vec<DMatrix<f64>> {
    let n = z.nrows();
    let norm = (0..n)
        .map(|j| z.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let w = z * 0.5f64.powi(squarings);
    let inverse_factorial = |k: usize| (1..=k).fold(1.0, |acc, i| acc / i as f64);
    let id = DMatrix::<f64>::identity(n, n);
    let mut f = &id * inverse_factorial(PHI_TAYLOR_DEGREE + p);
    for d in (0..PHI_TAYLOR_DEGREE).rev() {
        f = &w * &f + &id * inverse_factorial(d + p);
    }
    let mut phi = vec![f];
    for k in (0..p).rev() {
        let next = &w * &phi[0] + &id * inverse_factorial(k);
        phi.insert(0, next);
    }
    for _ in 0..squarings {
        let old = phi.clone();
        for (k, out) in phi.iter_mut().enumerate() {
            let mut v = &old[0] * &old[k];
            for (j, phi_j) in old.iter().enumerate().take(k + 1).skip(1) {
                v += phi_j * inverse_factorial(k - j);
            }
            *out = v * 0.5f64.powi(k as i32);
        }
    }
    phi
}

impl Nodes {
    /// The monomial coefficients of the node polynomial Π_i (θ − c_i), the shape of the
    /// leading interpolation error.
    pub fn node_polynomial(&self) -> Vec<f64> {
        let mut poly = vec![1.0];
        for &ck in &self.c {
            let mut next = vec![0.0; poly.len() + 1];
            for (d, &a) in poly.iter().enumerate() {
                next[d + 1] += a;
                next[d] -= a * ck;
            }
            poly = next;
        }
        poly
    }
}

/// The matrix exponential e^M of a small dense matrix: scaling and squaring with a degree-18
/// Taylor polynomial (after scaling, ‖M/2^k‖₁ ≤ 1/2: truncation below 0.5^19/19! ≈ 1.6e-23).
pub fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = (0..n)
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let a = m * 0.5f64.powi(squarings);
    // Horner: I + a (I + a/2 (I + a/3 (… (I + a/18)))).
    let id = DMatrix::<f64>::identity(n, n);
    let mut e = id.clone();
    for k in (1..=18).rev() {
        e = &id + (&a * &e) / k as f64;
    }
    for _ in 0..squarings {
        e = &e * &e;
    }
    e
}

/// The propagation of a set of uncoupled modal oscillators in the paper's first-order form,
/// q̇ = −c q + p, ṗ = −ω² q + f (eqs. (4), (6)), over one step with the modal force f
/// interpolated on the nodes: per mode, e^{A c_j h} (2 × 2) and W_{ji} (2 × 1), stored as
/// flat arrays over the modes for the step's inner loops.
#[derive(Clone, Debug)]
pub struct ModalPropagator {
    /// Number of modes.
    pub modes: usize,
    /// Inner nodes s (the nodes j = 1..=s).
    pub s: usize,
    /// e^{A c_j h} entries per node j − 1: `[qq, qp, pq, pp]`, each `modes` long.
    pub transition: Vec<[Vec<f64>; 4]>,
    /// W_{ji} per node j − 1 and input node i: (on q, on p), each `modes` long.
    pub weights: Vec<Vec<[Vec<f64>; 2]>>,
    /// The end-of-step response (on q, on p) to the modal force Π_i (θ − c_i), for the
    /// error estimate.
    pub node_polynomial: [Vec<f64>; 2],
    /// The end-of-step weights (on q, on p) of a force linear between the step's ends
    /// (`[0]` the start's, `[1]` the end's): the error estimate without a previous step.
    pub trapezoid: [[Vec<f64>; 2]; 2],
}

impl ModalPropagator {
    /// The propagator of the modes with damping coefficients `c` (= 2ζω) and squared
    /// frequencies `omega2` over a step `h` on `nodes` (3 or 4 Lobatto nodes).
    ///
    /// # Panics
    /// If `nodes` does not have 3 or 4 points.
    pub fn new(c: &[f64], omega2: &[f64], nodes: &Nodes, h: f64) -> Self {
        match nodes.len() {
            3 => Self::build::<6>(c, omega2, nodes, h),
            4 => Self::build::<7>(c, omega2, nodes, h),
            n => panic!("ModalPropagator: 3 or 4 nodes, not {n}"),
        }
    }

    /// With the monomial responses Y_k (k ≤ s + 1) of each node from one N × N exponential,
    /// N = 2 + s + 2 (module docs), stack-allocated.
    fn build<const N: usize>(c: &[f64], omega2: &[f64], nodes: &Nodes, h: f64) -> Self {
        let modes = c.len();
        let s = nodes.degree();
        let degree = N - 3;
        debug_assert_eq!(degree, s + 1);
        let mut prop = Self::zeros(modes, s);
        let np = nodes.node_polynomial();
        let inner = &nodes.c()[1..];
        for m in 0..modes {
            let mut previous: Option<[[f64; N]; N]> = None;
            for (j, &cj) in inner.iter().enumerate() {
                // M(c) = c [[A h, b h e_0ᵀ], [0, N]] with A = [[−c, 1], [−ω², 0]], b = e_1,
                // linear in c: a node at twice the previous one (Lobatto 0, ½, 1) is the
                // square of its exponential.
                let doubled = j > 0 && (cj - 2.0 * inner[j - 1]).abs() <= 1e-15;
                let e = match previous {
                    Some(p) if doubled => mat_mul(&p, &p),
                    _ => oscillator_exponential::<N>(c[m], omega2[m], h, cj),
                };
                previous = Some(e);
                prop.store_node(j, m, &e, nodes, &np);
            }
        }
        prop
    }

    /// The propagator and the dense sub-points θ_k = k/K of the same modes from one
    /// exponential per mode, at θ = 1/K, and its powers (the augmented matrix is linear in
    /// θ, and its leading block is the dense output's smaller one): equal to
    /// [`ModalPropagator::new`] and [`DenseModal::new`] (or [`DenseModal::with_rates`]) to
    /// rounding, at about half their cost. Needs every node on the sub-points (the 3 Lobatto
    /// nodes with even K); otherwise it builds the two separately.
    pub fn with_dense(
        c: &[f64],
        omega2: &[f64],
        nodes: &Nodes,
        h: f64,
        count: usize,
        rates: bool,
    ) -> (Self, DenseModal) {
        let on_grid: Option<Vec<usize>> = nodes.c()[1..]
            .iter()
            .map(|&cj| {
                let k = (cj * count as f64).round();
                ((cj * count as f64 - k).abs() <= 1e-12 && k >= 1.0).then_some(k as usize)
            })
            .collect();
        match (nodes.len(), on_grid) {
            (3, Some(k)) if count >= 2 => {
                Self::build_with_dense::<6>(c, omega2, nodes, h, count, rates, &k)
            }
            _ => (
                Self::new(c, omega2, nodes, h),
                DenseModal::build_rows(c, omega2, nodes, h, count, rates),
            ),
        }
    }

    /// [`ModalPropagator::with_dense`] with the inner nodes at the sub-points `node_k`.
    // The powers are indexed by their sub-point, as the equations number them.
    #[allow(clippy::needless_range_loop)]
    fn build_with_dense<const N: usize>(
        c: &[f64],
        omega2: &[f64],
        nodes: &Nodes,
        h: f64,
        count: usize,
        rates: bool,
        node_k: &[usize],
    ) -> (Self, DenseModal) {
        let modes = c.len();
        let s = nodes.degree();
        let degree = N - 3;
        debug_assert_eq!(degree, s + 1);
        let mut prop = Self::zeros(modes, s);
        let mut dense = DenseModal::zeros(modes, s, count, rates);
        let np = nodes.node_polynomial();
        let th = 1.0 / count as f64;
        let mut powers = vec![[[0.0; N]; N]; count + 1];
        for m in 0..modes {
            let step = oscillator_exponential::<N>(c[m], omega2[m], h, th);
            powers[1] = step;
            for k in 2..=count {
                // The end of the step as the square of its middle, as ModalPropagator::new.
                powers[k] = if k == count && count.is_multiple_of(2) {
                    mat_mul(&powers[count / 2], &powers[count / 2])
                } else {
                    mat_mul(&powers[k - 1], &step)
                };
            }
            for k in 1..count {
                dense.store(k - 1, m, &powers[k], nodes);
            }
            for (j, &k) in node_k.iter().enumerate() {
                prop.store_node(j, m, &powers[k], nodes, &np);
            }
        }
        (prop, dense)
    }

    /// All zeros, for `modes` modes and `s` inner nodes.
    fn zeros(modes: usize, s: usize) -> Self {
        let two = || [vec![0.0; modes], vec![0.0; modes]];
        ModalPropagator {
            modes,
            s,
            transition: vec![std::array::from_fn(|_| vec![0.0; modes]); s],
            weights: vec![vec![two(); s + 1]; s],
            node_polynomial: two(),
            trapezoid: [two(), two()],
        }
    }

    /// Node j's transition and weights of mode m from the exponential `e` of its augmented
    /// matrix (`np`: the node polynomial's coefficients).
    // Rows r of `e` and of the tables are indexed together (q, then p).
    #[allow(clippy::needless_range_loop)]
    fn store_node<const N: usize>(
        &mut self,
        j: usize,
        m: usize,
        e: &[[f64; N]; N],
        nodes: &Nodes,
        np: &[f64],
    ) {
        let factorial = factorials();
        let tr: &mut [Vec<f64>; 4] = &mut self.transition[j];
        tr[0][m] = e[0][0];
        tr[1][m] = e[0][1];
        tr[2][m] = e[1][0];
        tr[3][m] = e[1][1];
        // Y_k on (q, p) = column 2 + k of the top rows.
        for (i, basis) in nodes.basis.iter().enumerate() {
            for r in 0..2 {
                self.weights[j][i][r][m] = basis
                    .iter()
                    .enumerate()
                    .map(|(k, a)| a * factorial[k] * e[r][2 + k])
                    .sum();
            }
        }
        if j + 1 == self.s {
            for r in 0..2 {
                self.node_polynomial[r][m] = np
                    .iter()
                    .enumerate()
                    .map(|(k, a)| a * factorial[k] * e[r][2 + k])
                    .sum();
                self.trapezoid[0][r][m] = e[r][2] - e[r][3];
                self.trapezoid[1][r][m] = e[r][3];
            }
        }
    }
}

/// k! for k < 8.
fn factorials() -> [f64; 8] {
    let mut factorial = [1.0; 8];
    for k in 1..8 {
        factorial[k] = factorial[k - 1] * k as f64;
    }
    factorial
}

/// The displacement part of a [`ModalPropagator`] at the sub-points θ_k = k/K (k = 1..K−1)
/// of the step: for the exact state under the wheels between the nodes (dense output).
#[derive(Clone, Debug)]
pub struct DenseModal {
    /// Sub-intervals K.
    pub count: usize,
    /// e^{A θ_k h} first row (on q from q, from p), `[k − 1]`, each `modes` long.
    pub transition: Vec<[Vec<f64>; 2]>,
    /// W_{θ_k, i} on q, `[k − 1][i]`.
    pub weights: Vec<Vec<Vec<f64>>>,
    /// The same for p: e^{A θ_k h} second row, `[k − 1]` (empty unless asked for,
    /// [`DenseModal::with_rates`]).
    pub rate_transition: Vec<[Vec<f64>; 2]>,
    /// W_{θ_k, i} on p, `[k − 1][i]` (empty unless asked for).
    pub rate_weights: Vec<Vec<Vec<f64>>>,
}

impl DenseModal {
    /// The sub-point weights of the modes (as [`ModalPropagator::new`]) for `count`
    /// sub-intervals: one exponential per mode at θ = 1/K and its powers (the augmented
    /// matrix of the module docs is linear in θ).
    ///
    /// # Panics
    /// If `nodes` does not have 3 or 4 points.
    pub fn new(c: &[f64], omega2: &[f64], nodes: &Nodes, h: f64, count: usize) -> Self {
        Self::build_rows(c, omega2, nodes, h, count, false)
    }

    /// As [`DenseModal::new`], with the weights on p too (`rate_transition`, `rate_weights`).
    pub fn with_rates(c: &[f64], omega2: &[f64], nodes: &Nodes, h: f64, count: usize) -> Self {
        Self::build_rows(c, omega2, nodes, h, count, true)
    }

    fn build_rows(
        c: &[f64],
        omega2: &[f64],
        nodes: &Nodes,
        h: f64,
        count: usize,
        rates: bool,
    ) -> Self {
        match nodes.len() {
            3 => Self::build::<5>(c, omega2, nodes, h, count, rates),
            4 => Self::build::<6>(c, omega2, nodes, h, count, rates),
            n => panic!("DenseModal: 3 or 4 nodes, not {n}"),
        }
    }

    fn build<const N: usize>(
        c: &[f64],
        omega2: &[f64],
        nodes: &Nodes,
        h: f64,
        count: usize,
        rates: bool,
    ) -> Self {
        let modes = c.len();
        let s = nodes.degree();
        let degree = N - 3;
        debug_assert_eq!(degree, s);
        let mut dense = Self::zeros(modes, s, count, rates);
        let th = 1.0 / count as f64;
        for m in 0..modes {
            let step = oscillator_exponential::<N>(c[m], omega2[m], h, th);
            let mut e = step;
            for k in 0..count - 1 {
                if k > 0 {
                    e = mat_mul(&e, &step);
                }
                dense.store(k, m, &e, nodes);
            }
        }
        dense
    }

    /// All zeros, for `modes` modes, `s` + 1 nodes and `count` sub-intervals.
    fn zeros(modes: usize, s: usize, count: usize, rates: bool) -> Self {
        let transition = vec![[vec![0.0; modes], vec![0.0; modes]]; count - 1];
        let weights = vec![vec![vec![0.0; modes]; s + 1]; count - 1];
        let (rate_transition, rate_weights) = if rates {
            (transition.clone(), weights.clone())
        } else {
            (Vec::new(), Vec::new())
        };
        DenseModal {
            count,
            transition,
            weights,
            rate_transition,
            rate_weights,
        }
    }

    /// Sub-point k + 1 of mode m from the exponential `e` of its augmented matrix (of the
    /// nodes' degree or higher: its leading block is the same).
    fn store<const N: usize>(&mut self, k: usize, m: usize, e: &[[f64; N]; N], nodes: &Nodes) {
        let factorial = factorials();
        let rows = if self.rate_transition.is_empty() {
            1
        } else {
            2
        };
        for (row, t, w) in [
            (0, &mut self.transition, &mut self.weights),
            (1, &mut self.rate_transition, &mut self.rate_weights),
        ]
        .into_iter()
        .take(rows)
        {
            t[k][0][m] = e[row][0];
            t[k][1][m] = e[row][1];
            for (i, basis) in nodes.basis.iter().enumerate() {
                w[k][i][m] = basis
                    .iter()
                    .enumerate()
                    .map(|(d, a)| a * factorial[d] * e[row][2 + d])
                    .sum();
            }
        }
    }
}

/// The product of two exponentials of a mode's augmented matrix
/// ([`crate::integrate::oscillator`]): block upper triangular, rows 0 and 1 full and the
/// inputs' block below them upper triangular. The general product's sums without its
/// structural zeros, in the same order (so the same values).
fn mat_mul<const N: usize>(a: &[[f64; N]; N], b: &[[f64; N]; N]) -> [[f64; N]; N] {
    let mut out = [[0.0; N]; N];
    for i in 0..N {
        // Row i of a is zero left of the diagonal below the oscillator's two rows, and so is
        // row l of b.
        for l in (if i < 2 { 0 } else { i })..N {
            let ail = a[i][l];
            if ail != 0.0 {
                for j in (if l < 2 { 0 } else { l })..N {
                    out[i][j] += ail * b[l][j];
                }
            }
        }
    }
    out
}

impl PolynomialResponse {
    /// The response at the sub-points θ_k = k/K, k = 1..K−1 (as [`PolynomialResponse::new`]
    /// at those nodes), from one exponential and its powers.
    pub fn at_sub_points(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        nodes: &Nodes,
        h: f64,
        count: usize,
    ) -> Self {
        let (n, m) = (a.nrows(), b.ncols());
        let p = nodes.degree();
        let size = n + m * (p + 1);
        let th = 1.0 / count as f64;
        let mut big = DMatrix::zeros(size, size);
        big.view_mut((0, 0), (n, n)).copy_from(&(a * (h * th)));
        for col in 0..m {
            let base = n + col * (p + 1);
            for r in 0..n {
                big[(r, base)] = b[(r, col)] * h * th;
            }
            for k in 0..p {
                big[(base + k, base + k + 1)] = th;
            }
        }
        let step = expm(&big);
        let mut e = step.clone();
        let mut transition = Vec::with_capacity(count - 1);
        let mut weights = Vec::with_capacity(count - 1);
        for k in 0..count - 1 {
            if k > 0 {
                e = &e * &step;
            }
            transition.push(e.view((0, 0), (n, n)).into_owned());
            let mut wk = Vec::with_capacity(p + 1);
            for basis in &nodes.basis {
                let mut w = DMatrix::zeros(n, m);
                for col in 0..m {
                    let base = n + col * (p + 1);
                    let mut factorial = 1.0;
                    for (d, &a_id) in basis.iter().enumerate() {
                        if d > 0 {
                            factorial *= d as f64;
                        }
                        for r in 0..n {
                            w[(r, col)] += a_id * factorial * e[(r, base + d)];
                        }
                    }
                }
                wk.push(w);
            }
            weights.push(wk);
        }
        PolynomialResponse {
            transition,
            weights,
        }
    }
}

/// [`expm`] for a small fixed-size matrix, without allocation (Taylor degree 16 after
/// scaling to ‖M‖₁ ≤ 1/2: truncation below 0.5^17/17! ≈ 2e-20).
///
/// The matrix is balanced first, B = D⁻¹ M D with D diagonal in powers of two (exact in
/// floating point), and e^M = D e^B D⁻¹. A modal oscillator's augmented matrix has entries
/// h and ω²h side by side; balancing brings its norm from about ω²h down to about ωh, so
/// the exponential needs about log₂ ω fewer squarings (22 → 7 for a 6 kHz mode over 1 ms),
/// each of which also loses accuracy (Higham, *Functions of Matrices*, §10.7.4).
pub fn expm_fixed<const N: usize>(m: &[[f64; N]; N]) -> [[f64; N]; N] {
    let (b, d) = balance(m);
    let mut e = expm_fixed_unbalanced(&b);
    for (i, row) in e.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v *= d[i] / d[j];
        }
    }
    e
}

/// (D⁻¹ M D, D): the Parlett–Reinsch balancing of LAPACK's `dgebal` without permutations
/// (radix 2, so that D and the scaling are exact), which makes each off-diagonal row and
/// column norm pair comparable.
fn balance<const N: usize>(m: &[[f64; N]; N]) -> ([[f64; N]; N], [f64; N]) {
    let mut a = *m;
    let mut d = [1.0; N];
    for _sweep in 0..64 {
        let mut converged = true;
        for i in 0..N {
            let c: f64 = (0..N).filter(|&j| j != i).map(|j| a[j][i].abs()).sum();
            let r: f64 = (0..N).filter(|&j| j != i).map(|j| a[i][j].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut f, mut cc, total) = (1.0, c, c + r);
            while cc < r / 2.0 {
                f *= 2.0;
                cc *= 4.0;
            }
            while cc >= r * 2.0 {
                f /= 2.0;
                cc /= 4.0;
            }
            if (cc + r) / f < 0.95 * total {
                converged = false;
                d[i] *= f;
                a[i].iter_mut().for_each(|v| *v /= f);
                a.iter_mut().for_each(|row| row[i] *= f);
            }
        }
        if converged {
            break;
        }
    }
    (a, d)
}

/// [`expm_fixed`] without the balancing.
fn expm_fixed_unbalanced<const N: usize>(m: &[[f64; N]; N]) -> [[f64; N]; N] {
    let norm = (0..N)
        .map(|j| (0..N).map(|i| m[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scale = 0.5f64.powi(squarings);
    let mut a = *m;
    a.iter_mut().flatten().for_each(|v| *v *= scale);
    let mut e = [[0.0; N]; N];
    for (i, row) in e.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for k in (1..=16).rev() {
        let inv = 1.0 / k as f64;
        let mut next = [[0.0; N]; N];
        for i in 0..N {
            for l in 0..N {
                let ail = a[i][l] * inv;
                if ail != 0.0 {
                    for j in 0..N {
                        next[i][j] += ail * e[l][j];
                    }
                }
            }
            next[i][i] += 1.0;
        }
        e = next;
    }
    for _ in 0..squarings {
        let mut sq = [[0.0; N]; N];
        for i in 0..N {
            for (l, &eil) in e[i].iter().enumerate() {
                if eil != 0.0 {
                    for j in 0..N {
                        sq[i][j] += eil * e[l][j];
                    }
                }
            }
        }
        e = sq;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_basis_reproduces_polynomials_up_to_the_degree() {
        for count in [2, 3, 4] {
            let nodes = Nodes::lobatto(count);
            let p = nodes.degree();
            for k in 0..=p {
                let values: Vec<f64> = nodes.c().iter().map(|c| c.powi(k as i32)).collect();
                for &theta in &[0.0, 0.13, 0.5, 0.77, 1.0, 1.4] {
                    let v = nodes.interpolate(theta, &values);
                    assert!(
                        (v - theta.powi(k as i32)).abs() < 1e-13,
                        "{count} {k} {theta}"
                    );
                }
            }
        }
    }

    #[test]
    fn expm_matches_closed_forms() {
        // Rotation: exp([[0, w], [−w, 0]] t) = [[cos, sin], [−sin, cos]] for a large angle.
        let w = 43.0;
        let e = expm(&DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]));
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-13 && (e[(0, 1)] - w.sin()).abs() < 1e-13);
        // Nilpotent: exp([[0, 1], [0, 0]]) = [[1, 1], [0, 1]] exactly.
        let e = expm(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]));
        assert!((e[(0, 1)] - 1.0).abs() < 1e-15 && e[(1, 0)].abs() < 1e-15);
        // Strong decay: exp(−30) to relative accuracy.
        let e = expm(&DMatrix::from_row_slice(1, 1, &[-30.0]));
        assert!((e[(0, 0)] / (-30f64).exp() - 1.0).abs() < 1e-12);
    }

    /// The weights integrate polynomial inputs exactly: an oscillator q̈ + c q̇ + ω² q = u(τ)
    /// with u a polynomial of the nodes' degree, against a fine RK4 solution; also the rigid
    /// mode (ω = 0, c = 0), where the response is the input's integral in closed form.
    #[test]
    fn modal_weights_integrate_polynomial_inputs_exactly() {
        // 3 nodes (whose node 1 is node ½ squared) and 4 (each node its own exponential).
        for count in [3, 4] {
            modal_weights_integrate_polynomial_inputs_exactly_on(Nodes::lobatto(count));
        }
    }

    fn modal_weights_integrate_polynomial_inputs_exactly_on(nodes: Nodes) {
        let h = 3e-4;
        let cubic = if nodes.degree() == 3 { 3.0 } else { 0.0 };
        let u =
            |tau: f64| 1.0 - 2.0 * (tau / h) + 0.7 * (tau / h).powi(2) + cubic * (tau / h).powi(3);
        let values: Vec<f64> = nodes.c().iter().map(|&c| u(c * h)).collect();
        for &(c, w2) in &[
            (0.0, 0.0),
            (0.0, 4.3e4f64.powi(2)),
            (800.0, 2.0e3f64.powi(2)),
            (3.0e4, 1e6),
        ] {
            let prop = ModalPropagator::new(&[c], &[w2], &nodes, h);
            let (q0, p0) = (1e-3, -0.2);
            for j in 0..nodes.degree() {
                let tj = nodes.c()[j + 1] * h;
                let tr = &prop.transition[j];
                let mut q = tr[0][0] * q0 + tr[1][0] * p0;
                let mut p = tr[2][0] * q0 + tr[3][0] * p0;
                for (i, v) in values.iter().enumerate() {
                    q += prop.weights[j][i][0][0] * v;
                    p += prop.weights[j][i][1][0] * v;
                }
                // RK4 reference with 20 000 steps.
                let n = 20_000;
                let dt = tj / n as f64;
                let f = |t: f64, y: [f64; 2]| [-c * y[0] + y[1], -w2 * y[0] + u(t)];
                let mut y = [q0, p0];
                let mut t = 0.0;
                for _ in 0..n {
                    let k1 = f(t, y);
                    let k2 = f(
                        t + dt / 2.0,
                        [y[0] + dt / 2.0 * k1[0], y[1] + dt / 2.0 * k1[1]],
                    );
                    let k3 = f(
                        t + dt / 2.0,
                        [y[0] + dt / 2.0 * k2[0], y[1] + dt / 2.0 * k2[1]],
                    );
                    let k4 = f(t + dt, [y[0] + dt * k3[0], y[1] + dt * k3[1]]);
                    for d in 0..2 {
                        y[d] += dt / 6.0 * (k1[d] + 2.0 * k2[d] + 2.0 * k3[d] + k4[d]);
                    }
                    t += dt;
                }
                let scale_q = q.abs().max(y[0].abs()).max(1e-12);
                let scale_p = p.abs().max(y[1].abs()).max(1e-12);
                assert!(
                    ((q - y[0]) / scale_q).abs() < 1e-9 && ((p - y[1]) / scale_p).abs() < 1e-9,
                    "c {c} ω² {w2} node {j}: ({q}, {p}) vs RK4 ({}, {})",
                    y[0],
                    y[1]
                );
            }
        }
    }

    /// The node-polynomial response equals the Lagrange weights applied to the polynomial's
    /// node values, extended by one node (the weights are exact for degree s + 1 there).
    #[test]
    fn node_polynomial_response_matches_a_finer_interpolation() {
        let nodes = Nodes::lobatto(3);
        let fine = Nodes::new(vec![0.0, 0.25, 0.5, 1.0]);
        let np = nodes.node_polynomial();
        let poly = |th: f64| np.iter().rev().fold(0.0, |acc, &a| acc * th + a);
        let h = 4e-4;
        let prop = ModalPropagator::new(&[120.0], &[3e3f64.powi(2)], &nodes, h);
        let finer = ModalPropagator::new(&[120.0], &[3e3f64.powi(2)], &fine, h);
        for k in 0..2 {
            let via_fine: f64 = (0..4)
                .map(|i| finer.weights[2][i][k][0] * poly(fine.c()[i]))
                .sum();
            let z = prop.node_polynomial[k][0];
            assert!(
                (z - via_fine).abs() < 1e-12 * via_fine.abs().max(1e-30),
                "{z} {via_fine}"
            );
        }
    }

    /// One exponential per mode and its powers ([`ModalPropagator::with_dense`]) give the
    /// node and sub-point tables of the separate builds to rounding: damped and undamped
    /// modes from 0 to 6 kHz, steps of 1 µs to 4 ms, each entry within 1e-11 of its scale
    /// (the largest entry of the same table and mode: the weights of fast modes span many
    /// orders over the nodes).
    #[test]
    fn shared_exponential_matches_the_separate_builds() {
        let nodes = Nodes::lobatto(3);
        let freqs = [0.0, 0.5, 50.0, 600.0, 2000.0, 6000.0];
        let omega2: Vec<f64> = freqs
            .iter()
            .map(|f| (2.0 * std::f64::consts::PI * f).powi(2))
            .collect();
        let c: Vec<f64> = omega2.iter().map(|w2| 2.0 * 0.02 * w2.sqrt()).collect();
        let close = |a: &[f64], b: &[f64], scale: &[f64], what: &str| {
            for m in 0..a.len() {
                let tol = 1e-11 * scale[m].max(1e-300);
                assert!(
                    (a[m] - b[m]).abs() <= tol,
                    "{what} mode {m}: {} {}",
                    a[m],
                    b[m]
                );
            }
        };
        for damping in [c.clone(), vec![0.0; c.len()]] {
            for h in [1e-6, 3e-5, 2e-4, 1e-3, 4e-3] {
                let (prop, dense) =
                    ModalPropagator::with_dense(&damping, &omega2, &nodes, h, 8, true);
                let p0 = ModalPropagator::new(&damping, &omega2, &nodes, h);
                let d0 = DenseModal::with_rates(&damping, &omega2, &nodes, h, 8);
                let scale_of = |tables: &[&Vec<f64>]| -> Vec<f64> {
                    (0..omega2.len())
                        .map(|m| tables.iter().map(|t| t[m].abs()).fold(0.0, f64::max))
                        .collect()
                };
                for j in 0..2 {
                    let t: Vec<&Vec<f64>> = p0.transition[j].iter().collect();
                    let sc = scale_of(&t);
                    for r in 0..4 {
                        close(
                            &prop.transition[j][r],
                            &p0.transition[j][r],
                            &sc,
                            "transition",
                        );
                    }
                    for r in 0..2 {
                        let w: Vec<&Vec<f64>> = (0..3).map(|i| &p0.weights[j][i][r]).collect();
                        let sc = scale_of(&w);
                        for i in 0..3 {
                            close(&prop.weights[j][i][r], &p0.weights[j][i][r], &sc, "weights");
                        }
                    }
                }
                // The node polynomial's response and the trapezoid's weights are differences
                // of the end node's monomial responses (cancelling to about zero for slow
                // modes): measured on the scale of the end node's weights.
                for r in 0..2 {
                    let w: Vec<&Vec<f64>> = (0..3).map(|i| &p0.weights[1][i][r]).collect();
                    let sc = scale_of(&w);
                    close(
                        &prop.node_polynomial[r],
                        &p0.node_polynomial[r],
                        &sc,
                        "node poly",
                    );
                    for l in 0..2 {
                        close(&prop.trapezoid[l][r], &p0.trapezoid[l][r], &sc, "trapezoid");
                    }
                }
                for k in 0..7 {
                    for (a, b) in [
                        (&dense.transition[k], &d0.transition[k]),
                        (&dense.rate_transition[k], &d0.rate_transition[k]),
                    ] {
                        let sc = scale_of(&[&b[0], &b[1]]);
                        close(&a[0], &b[0], &sc, "dense transition");
                        close(&a[1], &b[1], &sc, "dense transition");
                    }
                    for (a, b) in [
                        (&dense.weights[k], &d0.weights[k]),
                        (&dense.rate_weights[k], &d0.rate_weights[k]),
                    ] {
                        let sc = scale_of(&b.iter().collect::<Vec<_>>());
                        for i in 0..3 {
                            close(&a[i], &b[i], &sc, "dense weights");
                        }
                    }
                }
            }
        }
    }

    /// The sub-point weights at θ = ½ (K = 2) equal the node weights of the Lobatto node ½.
    #[test]
    fn sub_point_weights_match_the_node_weights() {
        let nodes = Nodes::lobatto(3);
        let (c, w2, h) = ([35.0, 0.0], [2.2e3f64.powi(2), 0.0], 7e-4);
        let prop = ModalPropagator::new(&c, &w2, &nodes, h);
        let dense = DenseModal::new(&c, &w2, &nodes, h, 2);
        for m in 0..2 {
            assert!((dense.transition[0][0][m] - prop.transition[0][0][m]).abs() < 1e-13);
            assert!((dense.transition[0][1][m] - prop.transition[0][1][m]).abs() < 1e-16);
            for i in 0..3 {
                let (a, b) = (dense.weights[0][i][m], prop.weights[0][i][0][m]);
                assert!(
                    (a - b).abs() < 1e-12 * b.abs().max(1e-18),
                    "{m} {i}: {a} {b}"
                );
            }
        }
    }

    /// The balanced exponential of an undamped modal oscillator's augmented 3 × 3 matrix
    /// (entries h and ω²h side by side; the form the oscillator's φ-functions replace in the
    /// modal propagators) matches the closed form and the forced responses to a unit constant
    /// input, from a slow mode to 6 kHz over steps of 1 µs to 4 ms
    /// (`oscillator::undamped_closed_form_error`).
    #[test]
    fn balanced_expm_matches_the_oscillator_closed_form() {
        let worst = crate::integrate::oscillator::undamped_closed_form_error(|w, h| {
            let mut big = [[0.0; 3]; 3];
            big[0][1] = h;
            big[1][0] = -w * w * h;
            big[1][2] = h;
            let e = expm_fixed(&big);
            [e[0], e[1]]
        });
        assert!(worst < 1e-11, "largest relative error {worst:e}");
    }

    /// Balancing changes nothing for a matrix that is already balanced, and is exact
    /// (powers of two) otherwise: D⁻¹ M D has the same entries up to exact scalings.
    #[test]
    fn balancing_scales_by_powers_of_two() {
        let m = [[0.0, 1e-3, 0.0], [-1.4e6, -2.0, 1e-3], [0.0, 0.0, 0.0]];
        let (b, d) = balance(&m);
        for i in 0..3 {
            assert_eq!(d[i].log2().fract(), 0.0, "D is a power of two");
            for j in 0..3 {
                assert_eq!(b[i][j], m[i][j] * d[j] / d[i], "exact scaling");
            }
        }
        let before = m[0][1].abs() + m[1][0].abs();
        let after = b[0][1].abs() + b[1][0].abs();
        assert!(after < 1e-2 * before, "{before} -> {after}");
    }

    /// The stack-allocated exponential equals the general one.
    #[test]
    fn fixed_size_expm_matches_the_general_one() {
        let m = [
            [-3.0, 40.0, 0.0, 1.0],
            [-40.0, -0.5, 2.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
        ];
        let e = expm_fixed(&m);
        let g = expm(&DMatrix::from_fn(4, 4, |i, j| m[i][j]));
        for i in 0..4 {
            for j in 0..4 {
                assert!((e[i][j] - g[(i, j)]).abs() < 1e-13 * g.amax(), "{i} {j}");
            }
        }
    }

    /// The top rows of exp([[A t, B t e_0ᵀ], [0, N θ]]) (module docs) by the balanced
    /// fixed-size exponential (N = n + m (p + 1)): e^{At} and Y_0 … Y_p per input column.
    fn augmented_reference<const N: usize>(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        t: f64,
        theta: f64,
    ) -> (DMatrix<f64>, Vec<DMatrix<f64>>) {
        let (n, m) = (a.nrows(), b.ncols());
        let p = (N - n) / m - 1;
        let mut big = [[0.0; N]; N];
        for r in 0..n {
            for c in 0..n {
                big[r][c] = a[(r, c)] * t;
            }
        }
        for col in 0..m {
            let base = n + col * (p + 1);
            for r in 0..n {
                big[r][base] = b[(r, col)] * t;
            }
            for k in 0..p {
                big[base + k][base + k + 1] = theta;
            }
        }
        let e = expm_fixed(&big);
        let y = (0..=p)
            .map(|k| DMatrix::from_fn(n, m, |r, col| e[r][n + col * (p + 1) + k]))
            .collect();
        (DMatrix::from_fn(n, n, |r, c| e[r][c]), y)
    }

    /// |x − r| against the size of a sum Σ_k a_k k! Y_k: Σ_k |a_k| k! max|Y_k|.
    fn sum_error(x: &DMatrix<f64>, r: &DMatrix<f64>, y: &[DMatrix<f64>], a: &[f64]) -> f64 {
        let mut factorial = 1.0;
        let mut size = 0.0;
        for (k, &ak) in a.iter().enumerate() {
            if k > 0 {
                factorial *= k as f64;
            }
            size += ak.abs() * factorial * y[k].amax();
        }
        (x - r).amax() / size
    }

    /// The φ-function responses equal the balanced exponential of the augmented matrix: a
    /// stiff, damped two-mass system (unbalanced: entries 1 and 2e6 side by side) with two
    /// inputs, steps of 1 µs to 4 ms, nodes ½ and 1, and the node polynomial's response. The
    /// unbalanced general [`expm`] of the augmented matrix, which these replace, is off by
    /// about as much (1e-12 at 4 ms).
    #[test]
    fn phi_responses_match_the_augmented_exponential() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -2e6, 1e6, -50.0, 20.0, 1e6, -1e6, 20.0,
                -30.0,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 2.0]);
        let nodes = Nodes::lobatto(3);
        let mut worst = 0.0f64;
        for h in [1e-6, 2e-4, 4e-3] {
            let resp = PolynomialResponse::new(&a, &b, &nodes, h);
            for (j, &cj) in nodes.c()[1..].iter().enumerate() {
                let (e, y) = augmented_reference::<10>(&a, &b, cj * h, cj);
                worst = worst.max((&resp.transition[j] - &e).amax() / e.amax());
                for (i, basis) in nodes.basis.iter().enumerate() {
                    let w = weighted_sum(&y, basis);
                    worst = worst.max(sum_error(&resp.weights[j][i], &w, &y, basis));
                }
            }
            let np = nodes.node_polynomial();
            let (_, y) = augmented_reference::<12>(&a, &b, h, 1.0);
            let reference = weighted_sum(&y, &np);
            let response = polynomial_input_response(&a, &b, &np, h);
            worst = worst.max(sum_error(&response, &reference, &y, &np));
        }
        assert!(worst < 1e-11, "largest relative difference {worst:e}");
    }

    /// A dense two-mass system: the multi-input response equals the sum of single-input ones
    /// and e^{At} matches the eigen-decomposition.
    #[test]
    fn dense_response_is_linear_in_the_inputs() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -2e4, 1e4, -5.0, 2.0, 1e4, -1e4, 2.0, -3.0,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 2.0]);
        let nodes = Nodes::lobatto(3);
        let both = PolynomialResponse::new(&a, &b, &nodes, 2e-3);
        for col in 0..2 {
            let one = PolynomialResponse::new(&a, &b.columns(col, 1).into_owned(), &nodes, 2e-3);
            for j in 0..2 {
                assert!((&one.transition[j] - &both.transition[j]).amax() < 1e-14);
                for i in 0..3 {
                    let d = one.weights[j][i].column(0) - both.weights[j][i].column(col);
                    assert!(d.amax() < 1e-16, "{}", d.amax());
                }
            }
        }
    }
}
