//! The independent check: every target of a plan re-verified by projecting it afresh into the
//! chosen cameras (pinhole frustum and pixel grid of `stereo-geom`, the general-pair depth
//! interval by bisection), not by reading the coverage matrix back.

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

/// Re-verifies `selected` candidates of `built` with an independent model. `slack` allows the
/// general-pair depth interval to exceed the required accuracy by that fraction (the two depth
/// models differ slightly off-axis).
///
/// # Errors
/// A camera pose that is not finite.
pub fn verify(planner: &Planner, built: &Built, selected: &[usize], slack: f64) -> Result<CheckReport> {
    let mut count = vec![0u32; built.targets.len()];
    for &s in selected {
        let c = &built.candidates[s];
        let left = c.poses.0.world_to_camera()?.retag();
        let right = c.poses.1.world_to_camera()?.retag();
        let pair = StereoPair::general(planner.camera.intrinsics, planner.camera.intrinsics, left, right)?;
        for (t, target) in built.targets.iter().enumerate() {
            let p = target.point;
            let on_sensors = pair.quantise(&p)?.is_some();
            let clear = planner.space.clear(&c.poses.0.position, &p) && planner.space.clear(&c.poses.1.position, &p);
            let in_range = [c.poses.0.position, c.poses.1.position]
                .iter()
                .all(|q| (*q - p).norm() >= planner.camera.min_range && (*q - p).norm() <= planner.camera.max_range);
            let facing = target.normal.is_none_or(|n| {
                [c.poses.0.position, c.poses.1.position]
                    .iter()
                    .all(|q| n.dot(&(q - p).normalize()) >= planner.camera.max_view_angle.cos())
            });
            let accurate = pair.depth_interval(&p)?.is_some_and(|d| d.length <= planner.accuracy * (1.0 + slack));
            if on_sensors && clear && in_range && facing && accurate {
                count[t] += 1;
            }
        }
    }
    let short: Vec<usize> = (0..built.targets.len()).filter(|&t| count[t] < built.instance.demand.of(t)).collect();
    Ok(CheckReport { covered: built.targets.len() - short.len(), targets: built.targets.len(), short })
}
