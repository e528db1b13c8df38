//! The track's two mirror symmetries, and the rail seats split by the longitudinal one.
//!
//! # Lateral
//! The track is symmetric about its centre line (the rails at y = ∓d_r on symmetric
//! sleepers), and every sleeper mode is even, ψ_n(d_r) = ψ_n(−d_r), or odd,
//! ψ_n(d_r) = −ψ_n(−d_r) (`LinearTrack::sleeper_parities`).
//!
//! # Longitudinal
//! The sleepers are symmetric about the rail's centre, b_{N−1−s} = L − b_s (the layout of
//! [`crate::track`] has the same overhang at both ends), and every free-free rail mode is even
//! or odd about it, φ_m(L − x) = ±φ_m(x) (`LinearTrack::rail_parities`). In the orthonormal
//! seat-pair coordinates (`SeatSplit`) — (v_s + v_{N−1−s})/√2 and the middle seat of an odd
//! N_s (the even class), (v_s − v_{N−1−s})/√2 (the odd class), s < N_s/2 — a seat matrix that
//! commutes with the reversal is block-diagonal, and the rail-seat products
//! Φ diag(w) Φᵀ (Φ = [φ_m(b_s)], N_s × n_r) split into
//!
//! ```text
//! Ẽ diag(w_even) Ẽᵀ  and  Õ diag(w_odd) Õᵀ,    Ẽ_s = √2 φ_even(b_s) (middle seat: φ_even),
//!                                              Õ_s = √2 φ_odd(b_s),
//! ```
//!
//! each about an eighth of the whole product's work; a solve or an inverse of such a matrix
//! costs a quarter. The parities are tested numerically (within 1e-9 of the largest entry); a
//! track where one has none (impossible with [`crate::track::rail_modes::RailModes`] and
//! [`crate::track::sleeper_modes::SleeperModes`]) is not split.

use nalgebra::DMatrix;

use crate::track::linear::LinearTrack;

/// +1 if b = a, −1 if b = −a (within 1e-9 of max |a|, max |b|), else `None`.
pub(crate) fn parity(a: &[f64], b: &[f64]) -> Option<f64> {
    let scale = a.iter().chain(b).fold(0.0f64, |m, v| m.max(v.abs()));
    let near = |sign: f64| {
        a.iter()
            .zip(b)
            .all(|(x, y)| (y - sign * x).abs() <= 1e-9 * scale)
    };
    if near(1.0) {
        Some(1.0)
    } else if near(-1.0) {
        Some(-1.0)
    } else {
        None
    }
}

impl LinearTrack {
    /// The lateral parity of every sleeper mode at the rail seats, ψ_n(d_r) = ±ψ_n(−d_r)
    /// (module docs), or `None` if one is neither.
    pub(crate) fn sleeper_parities(&self) -> Option<Vec<f64>> {
        let (a, b) = (self.seat_psi_of(0), self.seat_psi_of(1));
        a.iter()
            .zip(b)
            .map(|(&p0, &p1)| parity(&[p0], &[p1]))
            .collect()
    }

    /// The longitudinal parity of every rail mode at the sleepers, φ_m(b_{N−1−s}) = ±φ_m(b_s)
    /// (module docs), or `None` if one is neither.
    pub(crate) fn rail_parities(&self) -> Option<Vec<f64>> {
        let (nr, n_s) = (self.rail_mode_count(), self.sleeper_count());
        let at = |s: usize, m: usize| self.seat_phi[s * nr + m];
        (0..nr)
            .map(|m| {
                let a: Vec<f64> = (0..n_s).map(|s| at(s, m)).collect();
                let b: Vec<f64> = (0..n_s).rev().map(|s| at(s, m)).collect();
                parity(&a, &b)
            })
            .collect()
    }
}

/// The rail seats in the pair coordinates of the longitudinal symmetry (module docs).
#[derive(Clone, Debug)]
pub(crate) struct SeatSplit {
    n_s: usize,
    /// Seat pairs (s, N_s − 1 − s), s < `pairs`; an odd N_s has the middle seat `pairs` too.
    pairs: usize,
    middle: bool,
    /// The even and the odd rail modes (indices into the rail's modes).
    even: Vec<usize>,
    odd: Vec<usize>,
    /// Ẽ (even class × even modes) and Õ (odd class × odd modes), row-major.
    even_rows: Vec<f64>,
    odd_rows: Vec<f64>,
}

impl SeatSplit {
    /// The split of `track`'s rail seats, or `None` if a rail mode has no parity at them.
    pub(crate) fn new(track: &LinearTrack) -> Option<Self> {
        let parities = track.rail_parities()?;
        let (nr, n_s) = (track.rail_mode_count(), track.sleeper_count());
        let (pairs, middle) = (n_s / 2, n_s % 2 == 1);
        let even: Vec<usize> = (0..nr).filter(|&m| parities[m] > 0.0).collect();
        let odd: Vec<usize> = (0..nr).filter(|&m| parities[m] < 0.0).collect();
        let rows = |modes: &[usize], count: usize| -> Vec<f64> {
            let sqrt2 = std::f64::consts::SQRT_2;
            (0..count)
                .flat_map(|s| {
                    let scale = if s < pairs { sqrt2 } else { 1.0 };
                    modes
                        .iter()
                        .map(move |&m| scale * track.seat_phi[s * nr + m])
                })
                .collect()
        };
        Some(SeatSplit {
            n_s,
            pairs,
            middle,
            even_rows: rows(&even, pairs + middle as usize),
            odd_rows: rows(&odd, pairs),
            even,
            odd,
        })
    }

    /// Seat coordinates of the `even` class (the pairs' sums and the middle seat) or of the
    /// odd one (the pairs' differences).
    pub(crate) fn seats(&self, even: bool) -> usize {
        if even {
            self.pairs + self.middle as usize
        } else {
            self.pairs
        }
    }

    /// The rail modes of the `even` class or of the odd one.
    pub(crate) fn modes(&self, even: bool) -> &[usize] {
        if even {
            &self.even
        } else {
            &self.odd
        }
    }

    /// Ẽ (`even`) or Õ: the class's seats × its modes, row-major (module docs).
    pub(crate) fn rows(&self, even: bool) -> &[f64] {
        if even {
            &self.even_rows
        } else {
            &self.odd_rows
        }
    }

    /// [`SeatSplit::seat_weight`] of every seat.
    fn seat_weights(&self) -> Vec<(usize, f64, f64)> {
        (0..self.n_s).map(|a| self.seat_weight(a)).collect()
    }

    /// S v of `nodes` stacked seat vectors v (index j N_s + seat): the even class's
    /// coordinates into `even` (index j n_even + u), the odd class's into `odd`.
    pub(crate) fn seats_to_pairs(
        &self,
        v: &[f64],
        nodes: usize,
        even: &mut [f64],
        odd: &mut [f64],
    ) {
        let (n_s, ne, no) = (self.n_s, self.seats(true), self.seats(false));
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for j in 0..nodes {
            let v = &v[j * n_s..(j + 1) * n_s];
            let (e, o) = (
                &mut even[j * ne..(j + 1) * ne],
                &mut odd[j * no..(j + 1) * no],
            );
            for u in 0..self.pairs {
                let (a, b) = (v[u], v[n_s - 1 - u]);
                e[u] = h * (a + b);
                o[u] = h * (a - b);
            }
            if self.middle {
                e[self.pairs] = v[self.pairs];
            }
        }
    }

    /// Sᵀ of the pair coordinates (`even`, `odd`, as [`SeatSplit::seats_to_pairs`] writes them):
    /// the stacked seat vectors into `v`.
    pub(crate) fn seats_from_pairs(&self, even: &[f64], odd: &[f64], nodes: usize, v: &mut [f64]) {
        let (n_s, ne, no) = (self.n_s, self.seats(true), self.seats(false));
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for j in 0..nodes {
            let v = &mut v[j * n_s..(j + 1) * n_s];
            let (e, o) = (&even[j * ne..(j + 1) * ne], &odd[j * no..(j + 1) * no]);
            for u in 0..self.pairs {
                v[u] = h * (e[u] + o[u]);
                v[n_s - 1 - u] = h * (e[u] - o[u]);
            }
            if self.middle {
                v[self.pairs] = e[self.pairs];
            }
        }
    }

    /// Seat `a`'s pair coordinate u and its weights in the even and the odd class (the
    /// column a of the orthonormal transform S; the middle seat is even only).
    pub(crate) fn seat_weight(&self, a: usize) -> (usize, f64, f64) {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        if a < self.pairs {
            (a, h, h)
        } else if self.middle && a == self.pairs {
            (a, 1.0, 0.0)
        } else {
            (self.n_s - 1 - a, h, -h)
        }
    }

    /// S M Sᵀ of a matrix M on `nodes` stacked seat vectors (index j N_s + seat), S the pair
    /// transform of every node: its even block, its odd block (index j n_class + u) and the
    /// largest entry of the coupling between them relative to the largest of M (rounding
    /// for a matrix that commutes with the reversal).
    pub(crate) fn pair_blocks(&self, m: &DMatrix<f64>, nodes: usize) -> ([DMatrix<f64>; 2], f64) {
        let (n_s, ne, no) = (self.n_s, self.seats(true), self.seats(false));
        let seat = self.seat_weights();
        let mut even = DMatrix::<f64>::zeros(nodes * ne, nodes * ne);
        let mut odd = DMatrix::<f64>::zeros(nodes * no, nodes * no);
        // The two coupling blocks (even rows × odd columns, odd rows × even columns).
        let mut cross = DMatrix::<f64>::zeros(nodes * ne, nodes * no);
        let mut cross_t = DMatrix::<f64>::zeros(nodes * no, nodes * ne);
        for (j, i) in (0..nodes).flat_map(|j| (0..nodes).map(move |i| (j, i))) {
            for (a, &(ua, ea, oa)) in seat.iter().enumerate() {
                for (b, &(ub, eb, ob)) in seat.iter().enumerate() {
                    let v = m[(j * n_s + a, i * n_s + b)];
                    let (r, c) = (j * ne + ua, i * ne + ub);
                    even[(r, c)] += ea * eb * v;
                    if oa != 0.0 && ob != 0.0 {
                        odd[(j * no + ua, i * no + ub)] += oa * ob * v;
                    }
                    if ob != 0.0 {
                        cross[(r, i * no + ub)] += ea * ob * v;
                    }
                    if oa != 0.0 {
                        cross_t[(j * no + ua, c)] += oa * eb * v;
                    }
                }
            }
        }
        let scale = m.amax().max(f64::MIN_POSITIVE);
        ([even, odd], cross.amax().max(cross_t.amax()) / scale)
    }

    /// Sᵀ diag(even, odd) S, row-major: the matrix on `nodes` stacked seat vectors whose pair
    /// blocks ([`SeatSplit::pair_blocks`]) are `blocks` and whose coupling is zero.
    pub(crate) fn join_pair_blocks(&self, blocks: [&DMatrix<f64>; 2], nodes: usize) -> Vec<f64> {
        let (n_s, ne, no) = (self.n_s, self.seats(true), self.seats(false));
        let seat = self.seat_weights();
        let [even, odd] = blocks;
        let (rows_e, rows_o) = (even.nrows(), odd.nrows());
        let (even, odd) = (even.as_slice(), odd.as_slice());
        let n = nodes * n_s;
        let mut m = vec![0.0; n * n];
        for j in 0..nodes {
            for (a, &(ua, ea, oa)) in seat.iter().enumerate() {
                let row = &mut m[(j * n_s + a) * n..(j * n_s + a + 1) * n];
                // Both blocks are column-major: entry (r, c) at c · rows + r.
                let (re, ro) = (j * ne + ua, j * no + ua);
                for i in 0..nodes {
                    let out = &mut row[i * n_s..(i + 1) * n_s];
                    for (o, &(ub, eb, ob)) in out.iter_mut().zip(&seat) {
                        let mut v = ea * eb * even[(i * ne + ub) * rows_e + re];
                        if oa != 0.0 && ob != 0.0 {
                            v += oa * ob * odd[(i * no + ub) * rows_o + ro];
                        }
                        *o = v;
                    }
                }
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackSettings;
    use nalgebra::DVector;

    /// The split rows give the whole rail-seat products Φ diag(w) Φᵀ back (odd and even
    /// sleeper counts), and a matrix that commutes with the reversal is its pair blocks.
    #[test]
    fn pair_blocks_and_rows_match_the_whole_seat_matrices() {
        for sleepers in [51, 20] {
            let t = TrackSettings {
                sleepers,
                rail_modes: 60.into(),
                ..Default::default()
            };
            let lt = LinearTrack::new(&t).unwrap();
            let split = SeatSplit::new(&lt).expect("the benchmark layout is symmetric");
            let (nr, n_s) = (lt.rail_mode_count(), lt.sleeper_count());
            assert_eq!(split.modes(true).len() + split.modes(false).len(), nr);
            assert_eq!(split.seats(true) + split.seats(false), n_s);
            let w: Vec<f64> = (0..nr).map(|m| 1.0 + (m as f64 * 0.37).sin()).collect();
            let phi = DMatrix::from_row_slice(n_s, nr, &lt.seat_phi);
            let whole = &phi * DMatrix::from_diagonal(&w.clone().into()) * phi.transpose();
            let class = |even: bool| {
                let modes = split.modes(even);
                let rows =
                    DMatrix::from_row_slice(split.seats(even), modes.len(), split.rows(even));
                let wc: Vec<f64> = modes.iter().map(|&m| w[m]).collect();
                &rows * DMatrix::from_diagonal(&wc.into()) * rows.transpose()
            };
            let (ge, go) = (class(true), class(false));
            let back = DMatrix::from_row_slice(n_s, n_s, &split.join_pair_blocks([&ge, &go], 1));
            assert!((&back - &whole).amax() < 1e-12 * whole.amax());
            // The same matrix on 2 stacked nodes: its blocks, no coupling, and back.
            let mut two = DMatrix::zeros(2 * n_s, 2 * n_s);
            for (j, i) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                let f = 1.0 + (j + 2 * i) as f64;
                two.view_mut((j * n_s, i * n_s), (n_s, n_s))
                    .copy_from(&(&whole * f));
            }
            let ([be, bo], cross) = split.pair_blocks(&two, 2);
            assert!(cross < 1e-12, "coupling {cross}");
            assert!((be.view((0, 0), (ge.nrows(), ge.nrows())) - &ge).amax() < 1e-12 * ge.amax());
            let back = split.join_pair_blocks([&be, &bo], 2);
            let back = DMatrix::from_row_slice(2 * n_s, 2 * n_s, &back);
            assert!((&back - &two).amax() < 1e-12 * two.amax());
            // The matrix applied in the pair coordinates: Sᵀ diag(be, bo) S v.
            let v: Vec<f64> = (0..2 * n_s).map(|k| (k as f64 * 0.71).cos()).collect();
            let (ne, no) = (split.seats(true), split.seats(false));
            let (mut e, mut o) = (vec![0.0; 2 * ne], vec![0.0; 2 * no]);
            split.seats_to_pairs(&v, 2, &mut e, &mut o);
            let (e, o) = (&be * DVector::from_vec(e), &bo * DVector::from_vec(o));
            let mut applied = vec![0.0; 2 * n_s];
            split.seats_from_pairs(e.as_slice(), o.as_slice(), 2, &mut applied);
            let direct = &two * DVector::from_vec(v);
            let scale = direct.amax();
            for (a, b) in applied.iter().zip(direct.iter()) {
                assert!((a - b).abs() < 1e-12 * scale, "{a} {b}");
            }
        }
    }
}
