//! The standardised 3-D circular-motion test signal of Paper VII.
//!
//! Target `j` moves on a horizontal circle,
//! ```math
//! p_j(t) = c_j + r_j \big(\cos(\omega_j t + \varphi_j),\ \sin(\omega_j t + \varphi_j)\big),\quad z = h_j,
//! ```
//! with speed `$v_j = |\omega_j| r_j$` and centripetal acceleration `$\omega_j^2 r_j$`; a negative
//! `ω` turns clockwise. Measurements are its position plus Gaussian noise of per-axis standard
//! deviations `σ` (stereo-like: larger along the depth axis), missed with probability
//! `$1 - p_D$`, plus Poisson clutter uniform over a box.

use imss_core::nalgebra::{SVector, Vector3, Vector6};
use imss_core::{GroundTruth, TargetId, TruthStep, TruthTarget, check};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal, Poisson};
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// One target of the test signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CircularTarget {
    /// Identity.
    pub id: u64,
    /// Centre of the circle `(x, y)` (m).
    pub centre: [f64; 2],
    /// Height `z` (m).
    pub height: f64,
    /// Radius `r` (m).
    pub radius: f64,
    /// Angular velocity `ω` (rad/s; negative is clockwise).
    pub omega: f64,
    /// Phase `φ` at `t = 0` (rad).
    pub phase: f64,
    /// First time it exists (s).
    pub birth: f64,
    /// Last time it exists (s).
    pub death: f64,
}

impl CircularTarget {
    /// The state `$[x, \dot x, y, \dot y, z, \dot z]$` at `t`, or `None` outside its life.
    pub fn state(&self, t: f64) -> Option<Vector6<f64>> {
        if t < self.birth || t > self.death {
            return None;
        }
        let a = self.omega * t + self.phase;
        let (s, c) = a.sin_cos();
        let (r, w) = (self.radius, self.omega);
        Some(Vector6::new(self.centre[0] + r * c, -r * w * s, self.centre[1] + r * s, r * w * c, self.height, 0.0))
    }

    /// Speed `$v = |\omega| r$`.
    pub fn speed(&self) -> f64 {
        self.omega.abs() * self.radius
    }
}

/// A complete test: targets, sampling and the sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CircularScenario {
    /// The targets.
    pub targets: Vec<CircularTarget>,
    /// Sampling interval (s), e.g. 0.04 for 25 frames per second.
    pub dt: f64,
    /// Number of scans.
    pub steps: usize,
    /// Measurement noise standard deviations per axis (m).
    pub noise: [f64; 3],
    /// Detection probability.
    pub p_d: f64,
    /// Mean clutter count per scan.
    pub clutter_rate: f64,
    /// Clutter region, lower corner.
    pub region_lo: [f64; 3],
    /// Clutter region, upper corner.
    pub region_hi: [f64; 3],
}

/// One realisation of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct CircularRun {
    /// Scan times.
    pub times: Vec<f64>,
    /// True states per scan.
    pub truth: GroundTruth<6>,
    /// Measurements per scan (positions).
    pub measurements: Vec<Vec<SVector<f64, 3>>>,
}

impl CircularScenario {
    /// The thesis case: two targets in a 5 × 5 × 3 m room on one circle of radius `v / ω`
    /// about the room centre, turning in opposite directions (so they pass each other twice a
    /// revolution) at heights 1.2 m and 1.6 m; 25 frames per second for `duration` seconds;
    /// stereo-like noise σ = (2, 5, 2) cm, `$p_D$` = 0.95, 0.5 clutter points per scan.
    ///
    /// # Errors
    /// Non-positive `v`, `ω` or duration.
    pub fn two_targets(v: f64, omega: f64, duration: f64) -> Result<Self> {
        check::positive("v", v)?;
        check::positive("omega", omega)?;
        check::positive("duration", duration)?;
        let r = v / omega;
        let target = |id, height, omega: f64, phase| CircularTarget {
            id,
            centre: [2.5, 2.5],
            height,
            radius: r,
            omega,
            phase,
            birth: 0.0,
            death: duration,
        };
        let dt = 0.04;
        Ok(Self {
            targets: vec![target(0, 1.2, omega, 0.0), target(1, 1.6, -omega, core::f64::consts::PI)],
            dt,
            steps: (duration / dt).round() as usize,
            noise: [0.02, 0.05, 0.02],
            p_d: 0.95,
            clutter_rate: 0.5,
            region_lo: [2.5 - r - 1.0, 2.5 - r - 1.0, 0.0],
            region_hi: [2.5 + r + 1.0, 2.5 + r + 1.0, 3.0],
        })
    }

    /// Checks every field.
    ///
    /// # Errors
    /// The first bad field, by name.
    pub fn validate(&self) -> Result<()> {
        check::positive("dt", self.dt)?;
        check::positive("steps", self.steps as f64)?;
        check::probability("p_d", self.p_d)?;
        check::non_negative("clutter_rate", self.clutter_rate)?;
        for s in self.noise {
            check::non_negative("noise", s)?;
        }
        for i in 0..3 {
            check::positive("region", self.region_hi[i] - self.region_lo[i])?;
        }
        for t in &self.targets {
            check::positive("radius", t.radius)?;
            check::finite("omega", t.omega)?;
            check::finite("phase", t.phase)?;
            check::finite("height", t.height)?;
            check::all_finite("centre", t.centre.iter())?;
            check::finite("birth", t.birth)?;
            check::finite("death", t.death)?;
        }
        Ok(())
    }

    /// Generates truth and measurements with a seeded generator.
    ///
    /// # Errors
    /// As [`CircularScenario::validate`].
    pub fn generate(&self, seed: u64) -> Result<CircularRun> {
        self.validate()?;
        let mut rng = StdRng::seed_from_u64(seed);
        let normal =
            Normal::new(0.0, 1.0).map_err(|_| imss_core::Error::NonFinite { field: "noise", value: f64::NAN })?;
        let poisson = (self.clutter_rate > 0.0).then(|| Poisson::new(self.clutter_rate).ok()).flatten();
        let (mut times, mut steps, mut meas) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..self.steps {
            let t = k as f64 * self.dt;
            let mut targets = Vec::new();
            let mut zs = Vec::new();
            for tgt in &self.targets {
                let Some(x) = tgt.state(t) else { continue };
                targets.push(TruthTarget { id: TargetId(tgt.id), state: x });
                if rng.random::<f64>() < self.p_d {
                    let n = Vector3::from_fn(|i, _| self.noise[i] * normal.sample(&mut rng));
                    zs.push(Vector3::new(x[0], x[2], x[4]) + n);
                }
            }
            let n_clutter = poisson.map_or(0, |p| p.sample(&mut rng) as usize);
            for _ in 0..n_clutter {
                zs.push(Vector3::from_fn(|i, _| rng.random_range(self.region_lo[i]..self.region_hi[i])));
            }
            times.push(t);
            steps.push(TruthStep { time: t, targets });
            meas.push(zs);
        }
        Ok(CircularRun { times, truth: GroundTruth::new(steps)?, measurements: meas })
    }
}
