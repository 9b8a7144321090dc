//! Separable filtering over the 'valid' region (every window fully inside the image), the
//! building block of the windowed statistics of UQI and SSIM: the five moments
//! `x, y, x², y², xy` of every window are filtered in one fused pass, rows in parallel, with
//! running sums when the kernel is uniform, and reduced on the fly.

use rayon::prelude::*;

/// Rows per parallel task: enough work to outweigh the scheduling.
const ROWS_PER_TASK: usize = 16;

/// Images of fewer pixels are filtered on the calling thread: a thumbnail's few row bands cost
/// less than waking the pool (a 48-pixel thumbnail's quality index spent most of its time in
/// the pool's scheduling). The bands and their order are the same either way, so is the result.
const PARALLEL_PIXELS: usize = 128 * 128;

/// Reduces every valid window of `x` and `y` (both `w × h`, offset by `offset`) to `f` of its
/// five moments `[Σx, Σy, Σx², Σy², Σxy]` weighted by the separable kernel `k ⊗ k`, and sums
/// the results over the `(w − n + 1) × (h − n + 1)` windows (`n = k.len()`). `None` from `f`
/// makes the whole reduction `None`. The caller ensures `n ≤ w, h`.
///
/// The horizontal pass stores the five filtered rows of every input row; the vertical pass
/// filters bands of output rows in parallel and reduces them on the fly, so no moment image is
/// stored.
pub(crate) fn reduce_windows<const K: usize>(
    x: &[f64],
    y: &[f64],
    (w, h): (usize, usize),
    offset: f64,
    k: &[f64],
    f: impl Fn([f64; 5]) -> Option<[f64; K]> + Sync,
) -> Option<[f64; K]> {
    let n = k.len();
    let (ow, oh) = (w + 1 - n, h + 1 - n);
    let uniform = k.iter().all(|&c| c == k[0]);
    // Horizontal pass: per input row, the five filtered quantities side by side.
    let mut horizontal = vec![0.0; 5 * ow * h];
    let parallel = w * h >= PARALLEL_PIXELS;
    let row_pass = |(chunk, out): (usize, &mut [f64])| {
        let mut q = vec![0.0; 5 * w];
        for (r, row_out) in out.chunks_mut(5 * ow).enumerate() {
            let yy = chunk * ROWS_PER_TASK + r;
            let (xr, yr) = (&x[yy * w..(yy + 1) * w], &y[yy * w..(yy + 1) * w]);
            for i in 0..w {
                let (a, b) = (xr[i] - offset, yr[i] - offset);
                q[i] = a;
                q[w + i] = b;
                q[2 * w + i] = a * a;
                q[3 * w + i] = b * b;
                q[4 * w + i] = a * b;
            }
            for m in 0..5 {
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
        horizontal.par_chunks_mut(5 * ow * ROWS_PER_TASK).enumerate().for_each(row_pass);
    } else {
        horizontal.chunks_mut(5 * ow * ROWS_PER_TASK).enumerate().for_each(row_pass);
    }
    let src = |yy: usize| &horizontal[yy * 5 * ow..(yy + 1) * 5 * ow];
    let bands = oh.div_ceil(ROWS_PER_TASK);
    // Vertical pass per band of output rows, reduced on the fly.
    let band_pass = |band: usize| {
        let first = band * ROWS_PER_TASK;
        let rows = ROWS_PER_TASK.min(oh - first);
        let mut s = vec![0.0; 5 * ow];
        let mut acc = [0.0; K];
        for r in 0..rows {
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
            let scale = if uniform { k[0] } else { 1.0 };
            for i in 0..ow {
                let m = [s[i], s[ow + i], s[2 * ow + i], s[3 * ow + i], s[4 * ow + i]].map(|v| v * scale);
                let v = f(m)?;
                acc.iter_mut().zip(v).for_each(|(a, b)| *a += b);
            }
        }
        Some(acc)
    };
    let partial: Option<Vec<[f64; K]>> = if parallel {
        (0..bands).into_par_iter().map(band_pass).collect()
    } else {
        (0..bands).map(band_pass).collect()
    };
    // Bands are summed in order, so the result does not depend on the thread count.
    let mut total = [0.0; K];
    for p in partial? {
        total.iter_mut().zip(p).for_each(|(a, b)| *a += b);
    }
    Some(total)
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
        }
    }
}
