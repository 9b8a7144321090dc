//! A simulated MOTChallenge sequence: people walking through a camera's image, seen by a
//! detector that misses a share of them, jitters its boxes and raises false alarms. The
//! committed sequence `xtask/data/mot-people/` (`cargo xtask peers mot`) and the Monte Carlo
//! of the claims `gmphd.coasting.*` come from it.

use gmphd::{BoundingBox, MotRow};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal, Poisson};

/// The scene and the detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walkers {
    /// People who walk through (each enters at a random frame of the first half).
    pub people: usize,
    /// Frames (25 per second).
    pub frames: u64,
    /// The share of people the detector misses in a frame, each miss independent.
    pub miss: f64,
    /// Standard deviation of a detection's foot point, px (each axis).
    pub noise_px: f64,
    /// False detections per frame (Poisson), anywhere on the floor.
    pub false_alarms: f64,
    /// Occlusions per person and second: each hides the person from the detector for 5 to 20
    /// frames (0.2–0.8 s), misses correlated in time that the filter's `p_D` does not model.
    pub occlusions_per_s: f64,
}

impl Default for Walkers {
    /// The committed sequence's settings: 8 people over 300 frames (12 s), 35 % missed, 9 px
    /// noise, 0.3 false alarms per frame.
    fn default() -> Self {
        Self { people: 8, frames: 300, miss: 0.35, noise_px: 9.0, false_alarms: 0.3, occlusions_per_s: 0.0 }
    }
}

/// The image, in pixels: 1920 × 1080; the floor is seen between rows 450 (far) and 1050 (near).
const WIDTH: f64 = 1920.0;
const FAR: f64 = 450.0;
const NEAR: f64 = 1050.0;

/// A person's box height at foot row `y`: 140 px far away, 320 px near; width 0.4 of it.
fn size_at(y: f64) -> (f64, f64) {
    let h = 140.0 + 180.0 * ((y - FAR) / (NEAR - FAR)).clamp(0.0, 1.0);
    (0.4 * h, h)
}

fn box_at(foot: (f64, f64), (w, h): (f64, f64)) -> BoundingBox {
    BoundingBox { left: foot.0 - 0.5 * w, top: foot.1 - h, width: w, height: h }
}

impl Walkers {
    /// The ground truth and the detections, as MOTChallenge rows (`gt.txt`, `det.txt`).
    pub fn generate(&self, seed: u64) -> (Vec<MotRow>, Vec<MotRow>) {
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let jitter = Normal::new(0.0, 1.0).expect("unit normal");
        let clutter = Poisson::new(self.false_alarms.max(1e-12)).expect("a positive rate");
        let dt = 1.0 / 25.0;
        let (mut gt, mut det) = (Vec::new(), Vec::new());
        // Paths: enter at the left or right edge at a random floor row, walk across at
        // 60–160 px/s with a slowly wandering heading, some towards the camera.
        let mut paths: Vec<Vec<Option<(f64, f64)>>> = Vec::new();
        for _ in 0..self.people {
            let start = rng.random_range(0..self.frames / 2);
            let from_left = rng.random::<bool>();
            let mut x = if from_left { -20.0 } else { WIDTH + 20.0 };
            let mut y: f64 = rng.random_range(FAR + 50.0..NEAR - 50.0);
            let speed = rng.random_range(60.0..160.0);
            let mut heading: f64 = if from_left { 0.0 } else { std::f64::consts::PI } + rng.random_range(-0.4..0.4);
            let mut path = vec![None; self.frames as usize];
            for slot in path.iter_mut().skip(start as usize) {
                heading += 0.08 * jitter.sample(&mut rng);
                x += speed * heading.cos() * dt;
                y = (y + 0.5 * speed * heading.sin() * dt).clamp(FAR, NEAR);
                if !(-40.0..=WIDTH + 40.0).contains(&x) {
                    break;
                }
                *slot = Some((x, y));
            }
            paths.push(path);
        }
        let mut hidden = vec![0u32; paths.len()];
        for k in 0..self.frames {
            let frame = k + 1;
            for (i, path) in paths.iter().enumerate() {
                let Some(foot) = path[k as usize] else { continue };
                let wh = size_at(foot.1);
                let truth = box_at(foot, wh);
                // Ground truth while the box is at least half inside the image.
                if truth.left + 0.5 * truth.width < 0.0 || truth.left + 0.5 * truth.width > WIDTH {
                    continue;
                }
                gt.push(MotRow { frame, id: i as i64 + 1, bbox: truth, conf: 1.0 });
                if hidden[i] == 0 && self.occlusions_per_s > 0.0 && rng.random::<f64>() < self.occlusions_per_s * dt {
                    hidden[i] = rng.random_range(5..=20);
                }
                if hidden[i] > 0 {
                    hidden[i] -= 1;
                    continue;
                }
                if rng.random::<f64>() < self.miss {
                    continue;
                }
                let seen = (
                    foot.0 + self.noise_px * jitter.sample(&mut rng),
                    foot.1 + self.noise_px * jitter.sample(&mut rng),
                );
                let scale = 1.0 + 0.03 * jitter.sample(&mut rng);
                det.push(MotRow {
                    frame,
                    id: -1,
                    bbox: box_at(seen, (wh.0 * scale, wh.1 * scale)),
                    conf: rng.random_range(0.5..1.0),
                });
            }
            for _ in 0..clutter.sample(&mut rng) as usize {
                let foot = (rng.random_range(0.0..WIDTH), rng.random_range(FAR..NEAR));
                det.push(MotRow {
                    frame,
                    id: -1,
                    bbox: box_at(foot, size_at(foot.1)),
                    conf: rng.random_range(0.3..0.8),
                });
            }
        }
        (gt, det)
    }
}
