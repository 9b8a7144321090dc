//! Separable filtering over the 'valid' region (every window fully inside the image), the
//! building block of the windowed statistics of UQI and SSIM.

use rayon::prelude::*;

/// A `w × h` plane of values, row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Plane {
    pub(crate) w: usize,
    pub(crate) h: usize,
    pub(crate) v: Vec<f64>,
}

/// Rows per parallel task: enough work to outweigh the scheduling.
const ROWS_PER_TASK: usize = 32;

/// Correlates `src` (`w × h`) with the separable kernel `k ⊗ k` over the valid region: the
/// result is `(w − n + 1) × (h − n + 1)` with `n = k.len()`, entry `(x, y)` the weighted sum of
/// the window whose top-left corner is `(x, y)`. The caller ensures `n ≤ w, h`.
pub(crate) fn valid(src: &[f64], w: usize, h: usize, k: &[f64]) -> Plane {
    let n = k.len();
    let (ow, oh) = (w + 1 - n, h + 1 - n);
    let uniform = k.iter().all(|&c| c == k[0]);
    // Horizontal pass over every row.
    let mut horizontal = vec![0.0; ow * h];
    horizontal.par_chunks_mut(ow * ROWS_PER_TASK).enumerate().for_each(|(chunk, out)| {
        for (r, row_out) in out.chunks_mut(ow).enumerate() {
            let y = chunk * ROWS_PER_TASK + r;
            let row = &src[y * w..(y + 1) * w];
            if uniform {
                // Running sum: O(1) per output pixel.
                let mut s: f64 = row[..n].iter().sum();
                row_out[0] = s * k[0];
                for x in 1..ow {
                    s += row[x + n - 1] - row[x - 1];
                    row_out[x] = s * k[0];
                }
            } else {
                row_out.fill(0.0);
                for (i, &c) in k.iter().enumerate() {
                    for (o, &p) in row_out.iter_mut().zip(&row[i..i + ow]) {
                        *o += c * p;
                    }
                }
            }
        }
    });
    // Vertical pass: whole rows at a time, which vectorises.
    let mut out = vec![0.0; ow * oh];
    out.par_chunks_mut(ow * ROWS_PER_TASK).enumerate().for_each(|(chunk, block)| {
        for (r, row_out) in block.chunks_mut(ow).enumerate() {
            let y = chunk * ROWS_PER_TASK + r;
            row_out.fill(0.0);
            for (i, &c) in k.iter().enumerate() {
                let src_row = &horizontal[(y + i) * ow..(y + i + 1) * ow];
                for (o, &p) in row_out.iter_mut().zip(src_row) {
                    *o += c * p;
                }
            }
        }
    });
    Plane { w: ow, h: oh, v: out }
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
    fn valid_filtering_matches_direct_window_sums() {
        let (w, h) = (9, 7);
        let src: Vec<f64> = (0..w * h).map(|i| ((i * 37) % 11) as f64).collect();
        for k in [vec![1.0; 3], vec![0.25, 0.5, 0.25], gaussian(5, 1.0)] {
            let p = valid(&src, w, h, &k);
            let n = k.len();
            assert_eq!((p.w, p.h), (w - n + 1, h - n + 1));
            for y in 0..p.h {
                for x in 0..p.w {
                    let mut direct = 0.0;
                    for j in 0..n {
                        for i in 0..n {
                            direct += k[i] * k[j] * src[(y + j) * w + x + i];
                        }
                    }
                    assert!((p.v[y * p.w + x] - direct).abs() < 1e-12);
                }
            }
        }
    }
}
