//! Separable filtering over the 'valid' region (every window fully inside the image), the
//! building block of the windowed statistics of UQI and SSIM: the five moments
//! `x, y, x², y², xy` of every window are filtered in one fused pass, rows in parallel, with
//! running sums when the kernel is uniform, and reduced band by band of output rows, so no
//! moment image of the whole is stored. A reference image scored against many others keeps its
//! own two moments `x, x²` filtered once ([`Windowed`]); each image against it then filters
//! three (`y, y², xy`), the same values bit for bit.

use rayon::prelude::*;

/// Rows per parallel task: enough work to outweigh the scheduling.
const ROWS_PER_TASK: usize = 16;

/// Images of fewer pixels are filtered on the calling thread: a thumbnail's few row bands cost
/// less than waking the pool (a 48-pixel thumbnail's quality index spent most of its time in
/// the pool's scheduling). The bands and their order are the same either way, so is the result.
const PARALLEL_PIXELS: usize = 128 * 128;

/// Filters `M` per-pixel quantities of a `w × h` image (`quantities` of a row index fills the
/// row's `M` planes of `w` values, side by side) by the separable kernel `k ⊗ k` over the valid
/// windows, and hands each band of at most
/// [`ROWS_PER_TASK`] output rows to `g`: its first output row and its values, row by row, each
/// row the `M` planes of `w − n + 1` values side by side. The bands' results, in order.
///
/// The horizontal pass stores the `M` filtered rows of every input row; the vertical pass
/// filters the bands (in parallel for large images). The caller ensures `n ≤ w, h`.
fn bands<const M: usize, T: Send>(
    (w, h): (usize, usize),
    k: &[f64],
    quantities: impl Fn(usize, &mut [f64]) + Sync,
    g: impl Fn(usize, &[f64]) -> T + Sync,
) -> Vec<T> {
    let n = k.len();
    let (ow, oh) = (w + 1 - n, h + 1 - n);
    let uniform = k.iter().all(|&c| c == k[0]);
    // Horizontal pass: per input row, the M filtered quantities side by side.
    let mut horizontal = vec![0.0; M * ow * h];
    let parallel = w * h >= PARALLEL_PIXELS;
    let row_pass = |(chunk, out): (usize, &mut [f64])| {
        let mut q = vec![0.0; M * w];
        for (r, row_out) in out.chunks_mut(M * ow).enumerate() {
            quantities(chunk * ROWS_PER_TASK + r, &mut q);
            for m in 0..M {
                let src = &q[m * w..(m + 1) * w];
                let dst = &mut row_out[m * ow..(m + 1) * ow];
                if uniform {
                    let mut s: f64 = src[..n].iter().sum();
                    dst[0] = s * k[0];
                    for i in 1..ow {
                        s += src[i + n - 1] - src[i - 1];
                        dst[i] = s * k[0];
                    }
                } else {
                    dst.fill(0.0);
                    for (t, &c) in k.iter().enumerate() {
                        for (o, &p) in dst.iter_mut().zip(&src[t..t + ow]) {
                            *o += c * p;
                        }
                    }
                }
            }
        }
    };
    if parallel {
        horizontal.par_chunks_mut(M * ow * ROWS_PER_TASK).enumerate().for_each(row_pass);
    } else {
        horizontal.chunks_mut(M * ow * ROWS_PER_TASK).enumerate().for_each(row_pass);
    }
    let src = |yy: usize| &horizontal[yy * M * ow..(yy + 1) * M * ow];
    let scale = if uniform { k[0] } else { 1.0 };
    // Vertical pass per band of output rows.
    let band_pass = |band: usize| {
        let first = band * ROWS_PER_TASK;
        let rows = ROWS_PER_TASK.min(oh - first);
        let mut s = vec![0.0; M * ow];
        let mut out = vec![0.0; rows * M * ow];
        for (r, row) in out.chunks_mut(M * ow).enumerate() {
            if uniform {
                if r == 0 {
                    for t in 0..n {
                        s.iter_mut().zip(src(first + t)).for_each(|(a, &b)| *a += b);
                    }
                } else {
                    let (add, sub) = (src(first + r + n - 1), src(first + r - 1));
                    s.iter_mut().zip(add).zip(sub).for_each(|((a, &p), &m)| *a += p - m);
                }
            } else {
                s.fill(0.0);
                for (t, &c) in k.iter().enumerate() {
                    s.iter_mut().zip(src(first + r + t)).for_each(|(a, &b)| *a += c * b);
                }
            }
            row.iter_mut().zip(&s).for_each(|(o, &v)| *o = v * scale);
        }
        g(first, &out)
    };
    let count = oh.div_ceil(ROWS_PER_TASK);
    if parallel { (0..count).into_par_iter().map(band_pass).collect() } else { (0..count).map(band_pass).collect() }
}

/// Sums per-band partial reductions in order (so that the result does not depend on the thread
/// count); `None` when a band's is.
fn total<const K: usize>(partial: Vec<Option<[f64; K]>>) -> Option<[f64; K]> {
    let mut total = [0.0; K];
    for p in partial {
        total.iter_mut().zip(p?).for_each(|(a, b)| *a += b);
    }
    Some(total)
}

/// Reduces every valid window of `x` and `y` (both `w × h`, offset by `offset`) to `f` of its
/// five moments `[Σx, Σy, Σx², Σy², Σxy]` weighted by the separable kernel `k ⊗ k`, and sums
/// the results over the `(w − n + 1) × (h − n + 1)` windows (`n = k.len()`). `None` from `f`
/// makes the whole reduction `None`. The caller ensures `n ≤ w, h`.
pub(crate) fn reduce_windows<const K: usize>(
    x: &[f64],
    y: &[f64],
    (w, h): (usize, usize),
    offset: f64,
    k: &[f64],
    f: impl Fn([f64; 5]) -> Option<[f64; K]> + Sync,
) -> Option<[f64; K]> {
    let ow = w + 1 - k.len();
    let quantities = |r: usize, q: &mut [f64]| {
        let (xr, yr) = (&x[r * w..(r + 1) * w], &y[r * w..(r + 1) * w]);
        let (qx, rest) = q.split_at_mut(w);
        let (qy, rest) = rest.split_at_mut(w);
        let (qxx, rest) = rest.split_at_mut(w);
        let (qyy, qxy) = rest.split_at_mut(w);
        for i in 0..w {
            let (a, b) = (xr[i] - offset, yr[i] - offset);
            (qx[i], qy[i], qxx[i], qyy[i], qxy[i]) = (a, b, a * a, b * b, a * b);
        }
    };
    total(bands::<5, _>((w, h), k, quantities, |_, band| {
        let mut acc = [0.0; K];
        for s in band.chunks(5 * ow) {
            for i in 0..ow {
                let v = f([s[i], s[ow + i], s[2 * ow + i], s[3 * ow + i], s[4 * ow + i]])?;
                acc.iter_mut().zip(v).for_each(|(a, b)| *a += b);
            }
        }
        Some(acc)
    }))
}

/// A reference image's own two moments `[Σx, Σx²]` (offset) filtered over every valid window
/// by one kernel, for [`Windowed::reduce`] against many images.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Windowed {
    /// The kernel.
    k: Vec<f64>,
    offset: f64,
    /// Per output row, the two planes side by side.
    planes: Vec<f64>,
    size: (usize, usize),
}

impl Windowed {
    /// The moments of `x` (`w × h`); the caller ensures `k.len() ≤ w, h`.
    pub(crate) fn new(x: &[f64], size: (usize, usize), offset: f64, k: Vec<f64>) -> Self {
        let w = size.0;
        let quantities = |r: usize, q: &mut [f64]| {
            let (qx, qxx) = q.split_at_mut(w);
            for ((a, aa), &p) in qx.iter_mut().zip(qxx).zip(&x[r * w..(r + 1) * w]) {
                *a = p - offset;
                *aa = *a * *a;
            }
        };
        let planes = bands::<2, _>(size, &k, quantities, |_, band| band.to_vec()).concat();
        Self { k, offset, planes, size }
    }

    /// The side of the window (the kernel's taps).
    pub(crate) fn side(&self) -> usize {
        self.k.len()
    }

    /// The number of valid windows.
    pub(crate) fn windows(&self) -> f64 {
        let n = self.k.len();
        ((self.size.0 + 1 - n) * (self.size.1 + 1 - n)) as f64
    }

    /// [`reduce_windows`] of the reference `x` (the image these moments are of) and `y`, the
    /// same bit for bit, filtering only `y`'s three moments. The caller ensures `y` is of the
    /// reference's size.
    pub(crate) fn reduce<const K: usize>(
        &self,
        x: &[f64],
        y: &[f64],
        f: impl Fn([f64; 5]) -> Option<[f64; K]> + Sync,
    ) -> Option<[f64; K]> {
        let (w, offset) = (self.size.0, self.offset);
        let ow = w + 1 - self.k.len();
        let quantities = |r: usize, q: &mut [f64]| {
            let (xr, yr) = (&x[r * w..(r + 1) * w], &y[r * w..(r + 1) * w]);
            let (qy, rest) = q.split_at_mut(w);
            let (qyy, qxy) = rest.split_at_mut(w);
            for i in 0..w {
                let (a, b) = (xr[i] - offset, yr[i] - offset);
                (qy[i], qyy[i], qxy[i]) = (b, b * b, a * b);
            }
        };
        total(bands::<3, _>(self.size, &self.k, quantities, |first, band| {
            let mut acc = [0.0; K];
            for (r, s) in band.chunks(3 * ow).enumerate() {
                let own = &self.planes[(first + r) * 2 * ow..(first + r + 1) * 2 * ow];
                for i in 0..ow {
                    let v = f([own[i], s[i], own[ow + i], s[ow + i], s[2 * ow + i]])?;
                    acc.iter_mut().zip(v).for_each(|(a, b)| *a += b);
                }
            }
            Some(acc)
        }))
    }
}

/// The normalised Gaussian kernel of `n` taps and standard deviation `sigma`.
pub(crate) fn gaussian(n: usize, sigma: f64) -> Vec<f64> {
    let c = (n as f64 - 1.0) / 2.0;
    let k: Vec<f64> = (0..n).map(|i| (-((i as f64 - c).powi(2)) / (2.0 * sigma * sigma)).exp()).collect();
    let s: f64 = k.iter().sum();
    k.into_iter().map(|v| v / s).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_reductions_match_direct_window_sums() {
        // A small image (filtered on the calling thread) and one large enough for the pool.
        for (w, h) in [(41, 37), (131, 129)] {
            window_reductions_of(w, h);
        }
    }

    fn window_reductions_of(w: usize, h: usize) {
        assert_eq!(w * h >= PARALLEL_PIXELS, w > 100, "{w} × {h}");
        let x: Vec<f64> = (0..w * h).map(|i| ((i * 37) % 11) as f64).collect();
        let y: Vec<f64> = (0..w * h).map(|i| ((i * 13) % 7) as f64 - 2.0).collect();
        for k in [vec![1.0; 3], vec![0.25, 0.5, 0.25], gaussian(5, 1.0), vec![0.125; 8]] {
            let n = k.len();
            let quantity = |m: usize, i: usize| {
                let (a, b) = (x[i] - 1.5, y[i] - 1.5);
                [a, b, a * a, b * b, a * b][m]
            };
            // Sum over windows of each moment, and of its square (a nonlinear reduction).
            let got = reduce_windows(&x, &y, (w, h), 1.5, &k, |m| {
                Some([m[0], m[1], m[2], m[3], m[4], m[0] * m[0] + m[4] * m[4]])
            })
            .expect("defined");
            let mut want = [0.0; 6];
            for r in 0..h - n + 1 {
                for c in 0..w - n + 1 {
                    let mut mo = [0.0; 5];
                    for (q, slot) in mo.iter_mut().enumerate() {
                        for j in 0..n {
                            for i in 0..n {
                                *slot += k[i] * k[j] * quantity(q, (r + j) * w + c + i);
                            }
                        }
                    }
                    for q in 0..5 {
                        want[q] += mo[q];
                    }
                    want[5] += mo[0] * mo[0] + mo[4] * mo[4];
                }
            }
            for q in 0..6 {
                assert!(
                    (got[q] - want[q]).abs() < 1e-9 * want[q].abs().max(1.0),
                    "reduction {q}: {} vs {}",
                    got[q],
                    want[q]
                );
            }
            assert!(reduce_windows(&x, &y, (w, h), 0.0, &k, |_| None::<[f64; 1]>).is_none());
            // A reference's own moments kept: the same sums, bit for bit.
            let reference = Windowed::new(&x, (w, h), 1.5, k.clone());
            let f = |m: [f64; 5]| Some([m[0], m[1], m[2], m[3], m[4], m[0] * m[0] + m[4] * m[4]]);
            assert_eq!(reference.reduce(&x, &y, f), Some(got), "{w} × {h}, {n} taps");
            assert!(reference.reduce(&x, &y, |_| None::<[f64; 1]>).is_none());
        }
    }
}
