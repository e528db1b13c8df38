//! The influence operator applied by zero-padded 2-D FFT: u = C f in O(N log N) time and O(N)
//! memory, without forming C (the matrix-free path of the CG solver).
//!
//! C is block-Toeplitz with Toeplitz blocks (it depends on cell offsets only), so u = C f is
//! the *linear* convolution of the kernel K(di, dj), |di| < nx, |dj| < ny, with f. Embedding K
//! in a circulant of size mx x my with mx >= 2 nx - 1, my >= 2 ny - 1 and zero-padding f makes
//! the circular convolution exact for the non-periodic half-space (Liu, Wang & Liu 2000,
//! "A versatile method of discrete convolution and FFT (DC-FFT) for contact analyses",
//! Wear 243). The 2-D transform is done as real FFTs along x (realfft) then complex FFTs along
//! y (rustfft), on a transposed spectrum so that both passes run over contiguous memory.

use crate::influence::InfluenceKernel;
use crate::mesh::PARALLEL_CELLS;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// A planned convolution with one influence kernel on one grid.
#[derive(Clone)]
pub struct FftConvolution {
    nx: usize,
    ny: usize,
    mx: usize,
    my: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    fft_y: Arc<dyn Fft<f64>>,
    ifft_y: Arc<dyn Fft<f64>>,
    /// Kernel spectrum divided by mx my, transposed: `[kx * my + ky]`. The kernel is even in
    /// both offsets, so its spectrum is real.
    kernel_hat: Vec<f64>,
}

impl std::fmt::Debug for FftConvolution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FftConvolution({}x{} cells on {}x{})",
            self.nx, self.ny, self.mx, self.my
        )
    }
}

/// Work space of [`FftConvolution::apply`], reusable across calls.
#[derive(Clone, Debug, Default)]
pub struct ConvolutionScratch {
    row: Vec<f64>,
    /// BLOCK row spectra, row-major.
    block: Vec<Complex<f64>>,
    spectrum: Vec<Complex<f64>>,
    fft_scratch: Vec<Complex<f64>>,
    /// Row spectra, row-major (the parallel path).
    rows: Vec<Complex<f64>>,
}

thread_local! {
    /// FFT planners keep the plans (twiddle factors) of the sizes they have seen: one pair per
    /// thread, so a sweep plans each size once per worker.
    static PLANNERS: std::cell::RefCell<(RealFftPlanner<f64>, FftPlanner<f64>)> =
        std::cell::RefCell::new((RealFftPlanner::new(), FftPlanner::new()));
}

/// Rows transposed together: 8 complex values are two 64-byte cache lines.
const BLOCK: usize = 8;

/// Columns (or rows) one parallel task transforms: the gathers between the two passes read
/// `TASK` consecutive complex values (two cache lines) from each row (or column) at once.
const TASK: usize = 8;

/// The blocked transpose between the FFT passes: `dst` holds `dst.len() / stride` lines of
/// length `stride`, and its line c, element l is `src[l * src_stride + first + c]` for every
/// line l of `src` (`src.len() / src_stride` of them). Each line of `src` gives consecutive
/// values (whole cache lines), read once.
fn gather_block(
    src: &[Complex<f64>],
    src_stride: usize,
    first: usize,
    dst: &mut [Complex<f64>],
    stride: usize,
) {
    let count = dst.len() / stride;
    for (l, line) in src.chunks_exact(src_stride).enumerate() {
        for (c, v) in line[first..first + count].iter().enumerate() {
            dst[c * stride + l] = *v;
        }
    }
}

/// Smallest even length >= n whose prime factors are 2, 3 and 5 (fast FFT sizes).
pub(crate) fn fast_even_length(n: usize) -> usize {
    let mut m = n.max(2);
    loop {
        if m.is_multiple_of(2) {
            let mut r = m;
            for p in [2, 3, 5] {
                while r.is_multiple_of(p) {
                    r /= p;
                }
            }
            if r == 1 {
                return m;
            }
        }
        m += 1;
    }
}

impl FftConvolution {
    /// Plans for an nx x ny field on an mx x my transform (mx, my even, at least nx, ny),
    /// with no multiplier yet.
    fn plan(nx: usize, ny: usize, mx: usize, my: usize) -> Self {
        PLANNERS.with_borrow_mut(|(real, complex)| FftConvolution {
            nx,
            ny,
            mx,
            my,
            r2c: real.plan_fft_forward(mx),
            c2r: real.plan_fft_inverse(mx),
            fft_y: complex.plan_fft_forward(my),
            ifft_y: complex.plan_fft_inverse(my),
            kernel_hat: Vec::new(),
        })
    }

    /// A periodic Fourier multiplier on an nx x ny field: out = F⁻¹(m(kx, ky) · F(f)) on the
    /// smallest fast even transform of at least nx x ny (the field zero-padded to it).
    /// `symbol((kx, mx), (ky, my))` takes the wavenumbers kx in 0..=mx/2 and ky in
    /// -my/2..my/2 (cycles per transform length) with the transform lengths, and must be even
    /// in each (a real symmetric operator). Used for the CG's Fourier preconditioner.
    pub fn periodic_multiplier(
        nx: usize,
        ny: usize,
        symbol: impl Fn((f64, f64), (f64, f64)) -> f64,
    ) -> Self {
        let (mx, my) = (fast_even_length(nx), fast_even_length(ny));
        let mut op = Self::plan(nx, ny, mx, my);
        let norm = 1.0 / (mx * my) as f64;
        let half = mx / 2 + 1;
        let signed = |k: usize, m: usize| {
            if k <= m / 2 {
                k as f64
            } else {
                k as f64 - m as f64
            }
        };
        op.kernel_hat = (0..half * my)
            .map(|i| {
                let (kx, ky) = ((i / my) as f64, signed(i % my, my));
                symbol((kx, mx as f64), (ky, my as f64)) * norm
            })
            .collect();
        op
    }

    /// The operator's trace per cell, (1 / (mx my)) sum over all wavenumbers of the
    /// multiplier: the diagonal of its (circulant) matrix.
    pub fn diagonal(&self) -> f64 {
        let (half, my) = (self.mx / 2 + 1, self.my);
        self.kernel_hat
            .chunks_exact(my)
            .enumerate()
            .map(|(kx, column)| {
                // The half spectrum stores kx and mx - kx once, except 0 and mx/2.
                let weight = if kx == 0 || kx == half - 1 { 1.0 } else { 2.0 };
                weight * column.iter().sum::<f64>()
            })
            .sum()
    }

    /// The inverse operator of the same circulant embedding: multiplier 1 / K(k) (on the
    /// zero-padded transform; wavenumbers where K <= 0 get 0).
    pub fn inverse(&self) -> Self {
        let mut op = self.clone();
        let norm2 = ((self.mx * self.my) as f64).powi(2);
        op.kernel_hat = self
            .kernel_hat
            .iter()
            .map(|&k| if k > 0.0 { 1.0 / (k * norm2) } else { 0.0 })
            .collect();
        op
    }

    /// Plan the convolution with `kernel` (its grid size fixes nx, ny).
    pub fn new(kernel: &InfluenceKernel) -> Self {
        let (nx, ny) = kernel.shape();
        let (mx, my) = (fast_even_length(2 * nx - 1), fast_even_length(2 * ny - 1));
        let mut conv = Self::plan(nx, ny, mx, my);
        // Circulant embedding: offset di sits at index di (di >= 0) or mx + di (di < 0).
        let wrap = |j: usize, n: usize, m: usize| -> Option<isize> {
            if j < n {
                Some(j as isize)
            } else if j > m - n {
                Some(j as isize - m as isize)
            } else {
                None
            }
        };
        let norm = 1.0 / (mx * my) as f64;
        // Row jy of the embedded kernel (scaled by 1 / (mx my)) into `row`.
        let kernel_row = |jy: usize, row: &mut [f64]| {
            row.fill(0.0);
            if let Some(dj) = wrap(jy, ny, my) {
                for (jx, v) in row.iter_mut().enumerate() {
                    if let Some(di) = wrap(jx, nx, mx) {
                        *v = kernel.value(di, dj) * norm;
                    }
                }
            }
        };
        conv.kernel_hat = if nx * ny >= PARALLEL_CELLS && rayon::current_num_threads() > 1 {
            conv.kernel_spectrum_parallel(kernel_row)
        } else {
            conv.kernel_spectrum_serial(kernel_row)
        };
        conv
    }

    /// The transposed spectrum of the embedded kernel whose row jy `kernel_row` writes, on
    /// the calling thread: its real part (the kernel is even, so the spectrum is real).
    fn kernel_spectrum_serial(&self, kernel_row: impl Fn(usize, &mut [f64])) -> Vec<f64> {
        let mut scratch = ConvolutionScratch::default();
        self.ensure(&mut scratch);
        for jy0 in (0..self.my).step_by(BLOCK) {
            let rows = BLOCK.min(self.my - jy0);
            for r in 0..rows {
                kernel_row(jy0 + r, &mut scratch.row);
                self.forward_row(&mut scratch, r);
            }
            self.store_block(&mut scratch, jy0, rows);
        }
        self.transform_columns(&mut scratch, false);
        scratch.spectrum.iter().map(|c| c.re).collect()
    }

    /// [`Self::kernel_spectrum_serial`] on all cores, row and column transforms as there
    /// (the same values whatever the thread count).
    fn kernel_spectrum_parallel(&self, kernel_row: impl Fn(usize, &mut [f64]) + Sync) -> Vec<f64> {
        use rayon::prelude::*;
        let (half, my) = (self.mx / 2 + 1, self.my);
        let mut rows = vec![Complex::default(); my * half];
        rows.par_chunks_mut(half).enumerate().for_each_init(
            || self.task_scratch(),
            |(row, work), (jy, spec)| {
                kernel_row(jy, row);
                self.r2c
                    .process_with_scratch(row, spec, work)
                    .expect("buffer lengths match the plan");
            },
        );
        let mut spectrum = vec![Complex::default(); half * my];
        spectrum
            .par_chunks_mut(TASK * my)
            .enumerate()
            .for_each_init(
                || self.task_scratch(),
                |(_, work), (task, columns)| {
                    gather_block(&rows, half, task * TASK, columns, my);
                    for column in columns.chunks_exact_mut(my) {
                        self.fft_y.process_with_scratch(column, work);
                    }
                },
            );
        spectrum.iter().map(|c| c.re).collect()
    }

    /// Grid size (nx, ny) and padded transform size (mx, my).
    pub fn sizes(&self) -> ((usize, usize), (usize, usize)) {
        ((self.nx, self.ny), (self.mx, self.my))
    }

    fn ensure(&self, s: &mut ConvolutionScratch) {
        let half = self.mx / 2 + 1;
        s.row.resize(self.mx, 0.0);
        s.block.resize(BLOCK * half, Complex::default());
        s.spectrum.resize(half * self.my, Complex::default());
        s.fft_scratch
            .resize(self.fft_scratch_len(), Complex::default());
    }

    /// The FFT scratch every plan of this convolution needs (the largest of theirs).
    fn fft_scratch_len(&self) -> usize {
        self.r2c
            .get_scratch_len()
            .max(self.c2r.get_scratch_len())
            .max(self.fft_y.get_inplace_scratch_len())
            .max(self.ifft_y.get_inplace_scratch_len())
    }

    /// Real FFT of `s.row` into row `slot` of the block buffer.
    fn forward_row(&self, s: &mut ConvolutionScratch, slot: usize) {
        let half = self.mx / 2 + 1;
        let out = &mut s.block[slot * half..(slot + 1) * half];
        self.r2c
            .process_with_scratch(&mut s.row, out, &mut s.fft_scratch)
            .expect("buffer lengths match the plan");
    }

    /// Write the `rows` row spectra of the block buffer into columns jy0.. of the transposed
    /// spectrum (blocked, so that each write touches consecutive memory).
    fn store_block(&self, s: &mut ConvolutionScratch, jy0: usize, rows: usize) {
        let half = self.mx / 2 + 1;
        for kx in 0..half {
            let column = &mut s.spectrum[kx * self.my + jy0..kx * self.my + jy0 + rows];
            for (r, c) in column.iter_mut().enumerate() {
                *c = s.block[r * half + kx];
            }
        }
    }

    /// The reverse of [`Self::store_block`].
    fn load_block(&self, s: &mut ConvolutionScratch, jy0: usize, rows: usize) {
        let half = self.mx / 2 + 1;
        for kx in 0..half {
            let column = &s.spectrum[kx * self.my + jy0..kx * self.my + jy0 + rows];
            for (r, c) in column.iter().enumerate() {
                s.block[r * half + kx] = *c;
            }
        }
    }

    /// FFT (or inverse FFT) along y of every transposed column.
    fn transform_columns(&self, s: &mut ConvolutionScratch, inverse: bool) {
        let plan = if inverse { &self.ifft_y } else { &self.fft_y };
        for column in s.spectrum.chunks_exact_mut(self.my) {
            plan.process_with_scratch(column, &mut s.fft_scratch);
        }
    }

    /// Along y, every transposed column: zero its padding rows ny.. (the input's rows there
    /// are zero, and so are their spectra), transform, multiply by the kernel spectrum and
    /// transform back, while the column is in cache.
    fn convolve_columns(&self, s: &mut ConvolutionScratch) {
        let columns = s.spectrum.chunks_exact_mut(self.my);
        for (column, k) in columns.zip(self.kernel_hat.chunks_exact(self.my)) {
            self.convolve_column(column, k, &mut s.fft_scratch);
        }
    }

    /// One column of [`Self::convolve_columns`]: rows 0..ny hold the row spectra.
    fn convolve_column(&self, column: &mut [Complex<f64>], k: &[f64], work: &mut [Complex<f64>]) {
        column[self.ny..].fill(Complex::default());
        self.fft_y.process_with_scratch(column, work);
        for (c, &k) in column.iter_mut().zip(k) {
            *c *= k;
        }
        self.ifft_y.process_with_scratch(column, work);
    }

    /// Work space of one parallel task: a padded row and the FFT scratch.
    fn task_scratch(&self) -> (Vec<f64>, Vec<Complex<f64>>) {
        (
            vec![0.0; self.mx],
            vec![Complex::default(); self.fft_scratch_len()],
        )
    }

    /// [`Self::apply`] on all cores: the real FFTs of the rows in parallel into row-major
    /// spectra, the columns (gathered [`TASK`] at a time) convolved in parallel, then the rows
    /// gathered back and inverted in parallel. Every row and column is transformed exactly as
    /// on one thread.
    fn apply_parallel(&self, forces: &[f64], out: &mut [f64], s: &mut ConvolutionScratch) {
        use rayon::prelude::*;
        let (nx, ny, my) = (self.nx, self.ny, self.my);
        let half = self.mx / 2 + 1;
        s.rows.resize(ny * half, Complex::default());
        s.spectrum.resize(half * my, Complex::default());
        s.rows
            .par_chunks_mut(half)
            .zip(forces.par_chunks(nx))
            .for_each_init(
                || self.task_scratch(),
                |(row, work), (spec, f)| {
                    row[..nx].copy_from_slice(f);
                    row[nx..].fill(0.0);
                    self.r2c
                        .process_with_scratch(row, spec, work)
                        .expect("buffer lengths match the plan");
                },
            );
        let rows = &s.rows;
        s.spectrum
            .par_chunks_mut(TASK * my)
            .zip(self.kernel_hat.par_chunks(TASK * my))
            .enumerate()
            .for_each_init(
                || self.task_scratch(),
                |(_, work), (task, (columns, k))| {
                    gather_block(&rows[..ny * half], half, task * TASK, columns, my);
                    let columns = columns.chunks_exact_mut(my).zip(k.chunks_exact(my));
                    for (column, k) in columns {
                        self.convolve_column(column, k, work);
                    }
                },
            );
        let spectrum = &s.spectrum;
        s.rows
            .par_chunks_mut(TASK * half)
            .zip(out.par_chunks_mut(TASK * nx))
            .enumerate()
            .for_each_init(
                || self.task_scratch(),
                |(row, work), (task, (specs, out))| {
                    gather_block(spectrum, my, task * TASK, specs, half);
                    let rows = specs.chunks_exact_mut(half).zip(out.chunks_exact_mut(nx));
                    for (spec, out) in rows {
                        // A real signal has real DC and Nyquist bins; drop the round-off.
                        spec[0].im = 0.0;
                        spec[half - 1].im = 0.0;
                        self.c2r
                            .process_with_scratch(spec, row, work)
                            .expect("buffer lengths match the plan");
                        out.copy_from_slice(&row[..nx]);
                    }
                },
            );
    }

    /// out = C f, the displacement (m) at every cell for cell forces f (N); `f` and `out`
    /// have nx ny entries numbered `iy * nx + ix`. Equal to
    /// [`InfluenceKernel::apply_dense`] to round-off.
    pub fn apply(&self, forces: &[f64], out: &mut [f64], s: &mut ConvolutionScratch) {
        let (nx, ny) = (self.nx, self.ny);
        assert!(
            forces.len() == nx * ny && out.len() == nx * ny,
            "field size must match the grid"
        );
        if nx * ny >= PARALLEL_CELLS && rayon::current_num_threads() > 1 {
            self.apply_parallel(forces, out, s);
        } else {
            self.apply_serial(forces, out, s);
        }
    }

    /// [`Self::apply`] on the calling thread.
    fn apply_serial(&self, forces: &[f64], out: &mut [f64], s: &mut ConvolutionScratch) {
        let (nx, ny) = (self.nx, self.ny);
        self.ensure(s);
        let half = self.mx / 2 + 1;
        for jy0 in (0..ny).step_by(BLOCK) {
            let rows = BLOCK.min(ny - jy0);
            for r in 0..rows {
                let iy = jy0 + r;
                s.row[..nx].copy_from_slice(&forces[iy * nx..(iy + 1) * nx]);
                s.row[nx..].iter_mut().for_each(|v| *v = 0.0);
                self.forward_row(s, r);
            }
            self.store_block(s, jy0, rows);
        }
        self.convolve_columns(s);
        for jy0 in (0..ny).step_by(BLOCK) {
            let rows = BLOCK.min(ny - jy0);
            self.load_block(s, jy0, rows);
            for r in 0..rows {
                let iy = jy0 + r;
                let spec = &mut s.block[r * half..(r + 1) * half];
                // A real signal has real DC and Nyquist bins; drop the round-off.
                spec[0].im = 0.0;
                spec[half - 1].im = 0.0;
                self.c2r
                    .process_with_scratch(spec, &mut s.row, &mut s.fft_scratch)
                    .expect("buffer lengths match the plan");
                out[iy * nx..(iy + 1) * nx].copy_from_slice(&s.row[..nx]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Grid;

    fn grid(nx: usize, ny: usize) -> Grid {
        Grid {
            nx,
            ny,
            dx: 2e-4,
            dy: 1.5e-4,
            x0: 0.0,
            y0: 0.0,
        }
    }

    #[test]
    fn the_parallel_product_equals_the_serial_one_bit_for_bit() {
        // Above PARALLEL_CELLS, on an awkward (odd, non-square) grid.
        let (nx, ny) = (367, 359);
        assert!(nx * ny >= PARALLEL_CELLS);
        let k = InfluenceKernel::new(&grid(nx, ny), 1.15e11);
        let pool = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
        };
        // The kernel spectrum too: built on one thread and on three.
        let conv = pool(1).install(|| FftConvolution::new(&k));
        let conv3 = pool(3).install(|| FftConvolution::new(&k));
        assert!(
            conv.kernel_hat == conv3.kernel_hat,
            "the thread count changed the kernel"
        );
        let f: Vec<f64> = (0..nx * ny).map(|i| ((i * 7919) % 13) as f64).collect();
        let (mut serial, mut parallel) = (vec![0.0; nx * ny], vec![0.0; nx * ny]);
        conv.apply_serial(&f, &mut serial, &mut ConvolutionScratch::default());
        pool(3)
            .install(|| conv.apply_parallel(&f, &mut parallel, &mut ConvolutionScratch::default()));
        assert!(serial == parallel, "the thread count changed the product");
        // And one cell against the dense sum.
        let j = 1000;
        let dense: f64 = (0..nx * ny)
            .map(|i| {
                let (di, dj) = (
                    (i % nx) as isize - (j % nx) as isize,
                    (i / nx) as isize - (j / nx) as isize,
                );
                f[i] * k.value(di, dj)
            })
            .sum();
        assert!(
            (serial[j] / dense - 1.0).abs() < 1e-11,
            "{} vs {dense}",
            serial[j]
        );
    }

    #[test]
    fn fast_lengths_are_even_and_5_smooth() {
        assert_eq!(fast_even_length(1), 2);
        assert_eq!(fast_even_length(7), 8);
        assert_eq!(fast_even_length(511), 512);
        assert_eq!(fast_even_length(61), 64);
        assert_eq!(fast_even_length(33), 36);
    }

    #[test]
    fn fft_product_equals_the_dense_product_on_awkward_sizes() {
        // Sizes 1, 2, 3 and odd/prime ones, as faer's tests sweep awkward sizes.
        for &(nx, ny) in &[(1, 1), (2, 1), (1, 3), (3, 2), (7, 5), (13, 17), (32, 9)] {
            let g = grid(nx, ny);
            let k = InfluenceKernel::new(&g, 1.15e11);
            let conv = FftConvolution::new(&k);
            let f: Vec<f64> = (0..nx * ny)
                .map(|i| ((i * 7919) % 13) as f64 - 4.0)
                .collect();
            let (mut dense, mut fast) = (vec![0.0; nx * ny], vec![0.0; nx * ny]);
            k.apply_dense(&f, &mut dense);
            conv.apply(&f, &mut fast, &mut ConvolutionScratch::default());
            let scale = dense.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (a, b) in dense.iter().zip(&fast) {
                assert!((a - b).abs() <= 1e-12 * scale, "{nx}x{ny}: {a} vs {b}");
            }
        }
    }
}
