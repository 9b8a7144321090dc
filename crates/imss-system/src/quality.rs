//! The quality of the camera frames (Paper VIII in the loop): degradation episodes, the
//! quality index of each pair's frames from `fdv-nn`'s network, and what a degraded frame does
//! to the detector.
//!
//! **Episodes.** Per pair, a Poisson process of `episodes_per_minute`; each episode lasts
//! `$U(\text{episode\_seconds})$` and applies one distortion kind (uniform) at one of its three
//! harsher grades of [`fdv_nn::data::levels`] (uniform). Outside episodes a frame carries only
//! the sensor's own noise (σ = 2 grey levels, drawn by [`QuantisedNoise`]: the quantised
//! Gaussian noise's own distribution, one draw a pixel).
//!
//! **Quality index.** The camera keeps a reference view of the empty room, taken when it was
//! installed (a procedural scene, `thumbnail` pixels a side, seeded per pair). A frame's
//! thumbnail is that reference as the frame's condition degrades it; its quantitative factors
//! against the reference ([`fdv_nn::data::quantitative`]: PSNR, UQI, SSIM, sharpness ratio,
//! noise, contrast ratio, brightness shift) go into the FDV network, trained once on
//! `fdv-nn`'s generated panel set with the same factors. The panel's qualitative factors are
//! not available for live frames, so this network is trained without them.
//!
//! **Clean frames** (outside every episode) differ only by the sensor's noise, so their index
//! is one of [`CLEAN_BANK`] clean thumbnails assessed once per pair (each with its own noise
//! draw), picked uniformly per assessment: the index's distribution on clean frames as an
//! empirical distribution of that many draws, at a small share of the cost of assessing
//! every frame (a third of a simulated evening's time went to assessing clean thumbnails).
//! Degraded frames are assessed one by one.
//!
//! **The detector on a degraded frame.** With the panel's latent impairment
//! `$i$` ([`fdv_nn::data::impairment`]) of the frame's condition, the detection probability
//! is `$p_D (1 - 0.6\,i)$`, the false detections `$\lambda (1 + 15\,i)$` per frame, and the
//! feature jitter `$\sigma (1 + 6\,i)$`; the detections still carry the nominal covariance, as a
//! detector that does not know its frame is poor would report.

use fdv_nn::data::{self, Reference, impairment};
use fdv_nn::distort::QuantisedNoise;
use fdv_nn::nalgebra::DMatrix;
use fdv_nn::{Distortion, Method, Network, Pattern, Regularisation, TrainingParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Exp};

use crate::error::{Error, Result};
use crate::scenario::QualitySpec;

/// The sensor's own noise on every frame (grey levels).
const SENSOR_NOISE: f64 = 2.0;

/// Raters' items in the training set per pattern.
const VARIANTS: usize = 2;

/// Clean thumbnails assessed per pair, whose indices clean frames draw from.
pub const CLEAN_BANK: usize = 256;

/// A stretch of degraded frames of one pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// What degrades the frames.
    pub distortion: Distortion,
}

/// The degradation episodes of every pair over a run, drawn from `seed`.
///
/// # Errors
/// Invalid settings (checked by the scenario).
pub fn episodes(spec: &QualitySpec, pairs: usize, duration: f64, seed: u64) -> Result<Vec<Vec<Episode>>> {
    let levels = data::levels();
    (0..pairs)
        .map(|p| {
            let mut out = Vec::new();
            if spec.episodes_per_minute <= 0.0 {
                return Ok(out);
            }
            let mut rng = ChaCha12Rng::seed_from_u64(seed ^ 0xa076_1d64_78bd_642f_u64.wrapping_mul(p as u64 + 1));
            let gap =
                Exp::new(spec.episodes_per_minute / 60.0).map_err(|e| Error::invalid("quality", e.to_string()))?;
            let mut t = gap.sample(&mut rng);
            while t < duration {
                let [lo, hi] = spec.episode_seconds;
                let length = if hi > lo { rng.random_range(lo..hi) } else { lo };
                let kind = &levels[rng.random_range(0..levels.len())];
                let distortion = kind[rng.random_range(kind.len() - 3..kind.len())];
                out.push(Episode { start: t, end: t + length, distortion });
                t += length + gap.sample(&mut rng);
            }
            Ok(out)
        })
        .collect()
}

/// The episode of a pair under way at `time`, if any (its index).
pub fn active(episodes: &[Episode], time: f64) -> Option<usize> {
    episodes.iter().position(|e| time >= e.start && time < e.end)
}

/// The FDV network and each pair's reference view.
#[derive(Debug, Clone)]
pub struct FrameQuality {
    network: Network,
    references: Vec<Reference>,
    /// The sensor's own noise, drawn as its quantised distribution.
    sensor: QuantisedNoise,
    /// Per pair, the indices of [`CLEAN_BANK`] clean thumbnails.
    clean: Vec<Vec<f64>>,
}

/// The assessment of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// The predicted quality index (1–5).
    pub qi: f64,
    /// The panel's latent impairment of the frame's condition (0 for a clean frame).
    pub impairment: f64,
}

impl FrameQuality {
    /// Trains the network on the generated panel set (`thumbnail` pixels, seeded) and renders
    /// one reference view per pair.
    ///
    /// # Errors
    /// A thumbnail below 16 pixels; training failures.
    pub fn new(spec: &QualitySpec, pairs: usize, seed: u64) -> Result<Self> {
        let set = data::generate(spec.thumbnail, VARIANTS, seed)?;
        let x = set.features.columns(0, 7).into_owned();
        // The gate's network: a fixed decay of 1 over 50 steps (the evidence's choice on this set
        // drops too few degraded frames at some seeds).
        let training = TrainingParams {
            seed,
            method: Method::LevenbergMarquardt { max_iterations: 50 },
            regularisation: Regularisation::Fixed { weight_decay: 1.0 },
            ..TrainingParams::default()
        };
        let network = training.fit(&x, &set.target)?;
        let references = (0..pairs)
            .map(|p| {
                Reference::new(&fdv_nn::procedural::render(
                    Pattern::Scene,
                    spec.thumbnail,
                    seed.wrapping_add(1000 + p as u64),
                )?)
            })
            .collect::<fdv_nn::Result<Vec<_>>>()?;
        let mut quality = Self { network, references, sensor: QuantisedNoise::new(SENSOR_NOISE)?, clean: Vec::new() };
        let mut rng = ChaCha12Rng::seed_from_u64(seed ^ 0x510e_527f_ade6_82d1);
        quality.clean = (0..pairs)
            .map(|p| (0..CLEAN_BANK).map(|_| quality.assess_thumbnail(p, None, &mut rng).map(|a| a.qi)).collect())
            .collect::<Result<_>>()?;
        Ok(quality)
    }

    /// Scores pair `pair`'s frame under `condition`: the network's QI and the latent impairment
    /// the detector suffers; a clean frame's QI is drawn from the pair's bank of assessed clean
    /// thumbnails, a degraded frame's thumbnail is assessed ([`FrameQuality::assess_thumbnail`]).
    ///
    /// # Errors
    /// A pair without a reference; metric failures.
    pub fn assess<R: Rng + ?Sized>(
        &self,
        pair: usize,
        condition: Option<Distortion>,
        rng: &mut R,
    ) -> Result<Assessment> {
        match (condition, self.clean.get(pair)) {
            (None, Some(bank)) if !bank.is_empty() => {
                Ok(Assessment { qi: bank[rng.random_range(0..bank.len())], impairment: 0.0 })
            }
            _ => self.assess_thumbnail(pair, condition, rng),
        }
    }

    /// Scores pair `pair`'s frame under `condition` from its thumbnail: the reference with the
    /// sensor's noise and the condition's distortion, its factors, the network's QI, and the
    /// latent impairment the detector suffers.
    ///
    /// # Errors
    /// A pair without a reference; metric failures.
    pub fn assess_thumbnail<R: Rng + ?Sized>(
        &self,
        pair: usize,
        condition: Option<Distortion>,
        rng: &mut R,
    ) -> Result<Assessment> {
        let reference = self.reference(pair)?;
        let x = reference.image();
        let mut y = self.sensor.apply(x, rng)?;
        let mut imp = 0.0;
        if let Some(d) = condition {
            y = d.apply(&y, rng)?;
            imp = impairment(&d, x)?;
        }
        let f = reference.quantitative(&y)?;
        let qi = self.network.predict(&DMatrix::from_row_slice(1, 7, &f))?[0];
        Ok(Assessment { qi, impairment: imp })
    }

    /// The latent impairment of `condition` on pair `pair`'s view.
    ///
    /// # Errors
    /// A pair without a reference.
    pub fn impairment(&self, pair: usize, condition: Option<Distortion>) -> Result<f64> {
        let x = self.reference(pair)?;
        Ok(match condition {
            Some(d) => impairment(&d, x.image())?,
            None => 0.0,
        })
    }

    fn reference(&self, pair: usize) -> Result<&Reference> {
        self.references.get(pair).ok_or_else(|| Error::invalid("quality", format!("no pair {pair}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two-sample Kolmogorov–Smirnov statistic.
    fn ks(a: &[f64], b: &[f64]) -> f64 {
        let (mut a, mut b) = (a.to_vec(), b.to_vec());
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        let cdf = |v: &[f64], x: f64| v.partition_point(|y| *y <= x) as f64 / v.len() as f64;
        a.iter().chain(&b).map(|&x| (cdf(&a, x) - cdf(&b, x)).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn clean_frames_draw_the_index_that_assessing_their_thumbnails_gives() {
        let quality = FrameQuality::new(&QualitySpec::default(), 2, 7).expect("trains");
        let mut rng = ChaCha12Rng::seed_from_u64(3);
        let n = CLEAN_BANK;
        // The KS statistic's 0.001 critical value for two samples of n.
        let critical = 1.95 * (2.0 / n as f64).sqrt();
        for pair in 0..2 {
            let drawn: Vec<f64> = (0..n).map(|_| quality.assess(pair, None, &mut rng).expect("assesses").qi).collect();
            let fresh: Vec<f64> =
                (0..n).map(|_| quality.assess_thumbnail(pair, None, &mut rng).expect("assesses").qi).collect();
            let d = ks(&drawn, &fresh);
            assert!(d < critical, "pair {pair}: KS {d} against {critical}");
            assert!(drawn.iter().all(|q| quality.clean[pair].contains(q)));
            // The test tells a noisier camera from it.
            let noisy: Vec<f64> = (0..n)
                .map(|_| quality.assess_thumbnail(pair, Some(Distortion::Noise(8.0)), &mut rng).expect("assesses").qi)
                .collect();
            assert!(ks(&drawn, &noisy) > critical, "pair {pair}: a noisier camera's index passes");
        }
        // A degraded frame is assessed from its thumbnail, with its impairment.
        let blurred = quality.assess(0, Some(Distortion::Blur(3.0)), &mut rng).expect("assesses");
        assert!(blurred.impairment > 0.0 && !quality.clean[0].contains(&blurred.qi));
        assert!(quality.assess(5, None, &mut rng).is_err());
    }
}
