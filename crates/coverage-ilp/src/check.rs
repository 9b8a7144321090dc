//! The independent check: every target of a plan re-verified by projecting it afresh into the
//! chosen cameras (pinhole frustum and pixel grid of `stereo-geom`), not by reading the coverage
//! matrix back. Its depth test is its own: the disparity `$D = u_l - u_r$` is sampled along the
//! viewing ray from the pair's midpoint through the target, every 1/[`MARCH`] of the required
//! accuracy, until it crosses the quantised levels `$D_k = k\,p + D_0$` (pixel pitch `$p$`)
//! on either side of the target, each crossing interpolated linearly; the planner finds the same
//! step by the iso-disparity surfaces and bisection.

use imss_core::nalgebra::Point3;
use stereo_geom::StereoPair;

use crate::error::Result;
use crate::instance::{Built, Planner};

/// The outcome of the check.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckReport {
    /// Targets covered at least as often as demanded.
    pub covered: usize,
    /// All targets.
    pub targets: usize,
    /// Targets that fall short.
    pub short: Vec<usize>,
}

impl CheckReport {
    /// The covered share.
    pub fn share(&self) -> f64 {
        self.covered as f64 / self.targets.max(1) as f64
    }
}

/// Samples per required accuracy in the check's march along a viewing ray.
pub const MARCH: usize = 400;

/// The depth step of `pair` at `p` by marching along the ray from the pair's midpoint through
/// `p`, if it is at most `limit` (`None` also when `p` is not in front of both cameras).
fn marched_step(pair: &StereoPair, p: &Point3<f64>, limit: f64) -> Option<f64> {
    let o = Point3::from((pair.left_centre().coords + pair.right_centre().coords) * 0.5);
    let dir = (p - o).try_normalize(0.0)?;
    let d = |q: &Point3<f64>| pair.project_unchecked(q).map(|s| s.disparity());
    let pitch = pair.left().pixel_pitch();
    let offset = pair.disparity_offset();
    let d_p = d(p)?;
    let k = ((d_p - offset) / pitch).floor();
    let levels = [(k * pitch + offset, 1.0), ((k + 1.0) * pitch + offset, -1.0)];
    let h = limit / MARCH as f64;
    let mut span = 0.0;
    // Outwards (farther, the disparity falling to D_k) and inwards (nearer, rising to D_k+1).
    for (level, sign) in levels {
        let (mut s, mut prev) = (0.0, d_p);
        loop {
            let next = d(&(p + dir * (sign * (s + h))))?;
            let crossed = if sign > 0.0 { next <= level } else { next >= level };
            if crossed {
                let t = if next == prev { 0.0 } else { (prev - level) / (prev - next) };
                span += s + h * t.clamp(0.0, 1.0);
                break;
            }
            s += h;
            prev = next;
            if span + s > limit {
                return None;
            }
        }
    }
    (span <= limit).then_some(span)
}

/// Re-verifies `selected` candidates of `built` with an independent model. `slack` allows the
/// marched depth step to exceed the required accuracy by that fraction (the march's linear
/// interpolation against the planner's bisection: 0.01 is ample).
///
/// # Errors
/// A camera pose that is not finite; a lens outside the planner's set.
pub fn verify(planner: &Planner, built: &Built, selected: &[usize], slack: f64) -> Result<CheckReport> {
    let mut count = vec![0u32; built.targets.len()];
    for &s in selected {
        let c = &built.candidates[s];
        let model = planner.model_of(c)?;
        let pair = planner.pair(c, &model)?;
        for (t, target) in built.targets.iter().enumerate() {
            let p = target.point;
            let on_sensors = pair.quantise(&p)?.is_some();
            let clear = planner.space.clear(&c.poses.0.position, &p) && planner.space.clear(&c.poses.1.position, &p);
            let in_range = [c.poses.0.position, c.poses.1.position]
                .iter()
                .all(|q| (*q - p).norm() >= model.min_range && (*q - p).norm() <= model.max_range);
            let facing = target.normal.is_none_or(|n| {
                [c.poses.0.position, c.poses.1.position]
                    .iter()
                    .all(|q| n.dot(&(q - p).normalize()) >= model.max_view_angle.cos())
            });
            let accurate = marched_step(&pair, &p, planner.accuracy * (1.0 + slack)).is_some();
            if on_sensors && clear && in_range && facing && accurate {
                count[t] += 1;
            }
        }
    }
    let short: Vec<usize> = (0..built.targets.len()).filter(|&t| count[t] < built.instance.demand.of(t)).collect();
    Ok(CheckReport { covered: built.targets.len() - short.len(), targets: built.targets.len(), short })
}
