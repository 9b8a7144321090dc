//! People's motion: the circular test motion, waypoint legs with pauses (back and forth), and
//! a random walk that turns away from walls and furniture. Positions are on the floor plane.

use imss_core::Shown;
use imss_core::nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;

use crate::error::{Error, Result};
use crate::limits::MAX_SPEED;
use crate::scenario::{PathSpec, Scenario};

/// Sampling step of the random walk (s).
const WALK_STEP: f64 = 0.1;

/// A person's trajectory.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Path {
    Circle {
        centre: Vector2<f64>,
        radius: f64,
        omega: f64,
        phase: f64,
    },
    /// Knots `(time, position)` of a piecewise-linear motion repeated with period `period`.
    Knots {
        knots: Vec<(f64, Vector2<f64>)>,
        period: f64,
    },
}

fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(Error::invalid(field, format!("{} must be positive", Shown(v)))) }
}

/// A walking speed: positive and at most [`MAX_SPEED`].
fn walking_speed(v: f64) -> Result<f64> {
    let v = positive("speed", v)?;
    if v <= MAX_SPEED {
        Ok(v)
    } else {
        Err(Error::invalid(
            "speed",
            format!("{} m/s is above the bound of {MAX_SPEED} m/s (imss_system::limits)", Shown(v)),
        ))
    }
}

impl Path {
    /// The path of person `index` of `scenario`.
    pub(crate) fn new(spec: &PathSpec, scenario: &Scenario, index: usize) -> Result<Self> {
        match spec {
            PathSpec::Circle { centre, radius, speed, phase } => {
                let r = positive("radius", *radius)?;
                let v = walking_speed(*speed)?;
                if !phase.is_finite() || !centre.iter().all(|c| c.is_finite()) {
                    return Err(Error::invalid("circle", "non-finite centre or phase"));
                }
                Ok(Self::Circle { centre: Vector2::from(*centre), radius: r, omega: v / r, phase: *phase })
            }
            PathSpec::Waypoints { points, speed, pause } => {
                let v = walking_speed(*speed)?;
                if points.len() < 2 {
                    return Err(Error::invalid("points", "at least two waypoints"));
                }
                if !pause.is_finite() || *pause < 0.0 || !points.iter().flatten().all(|c| c.is_finite()) {
                    return Err(Error::invalid("points", "non-finite waypoints or a negative pause"));
                }
                // There and back again.
                let mut order: Vec<Vector2<f64>> = points.iter().map(|p| Vector2::from(*p)).collect();
                order.extend(points.iter().rev().skip(1).map(|p| Vector2::from(*p)));
                let mut knots = vec![(0.0, order[0])];
                let mut t = 0.0;
                for w in order.windows(2) {
                    if *pause > 0.0 {
                        t += pause;
                        knots.push((t, w[0]));
                    }
                    t += (w[1] - w[0]).norm() / v;
                    knots.push((t, w[1]));
                }
                Ok(Self::Knots { knots, period: t })
            }
            PathSpec::RandomWalk { start, speed, turn_std } => {
                let v = walking_speed(*speed)?;
                if !turn_std.is_finite() || *turn_std < 0.0 || !start.iter().all(|c| c.is_finite()) {
                    return Err(Error::invalid("turn_std", "a non-finite start or negative diffusion"));
                }
                let mut rng = ChaCha12Rng::seed_from_u64(scenario.seed ^ (0xa11ce + index as u64 * 7919));
                let [w, d, _] = scenario.room.size;
                let margin = 0.5;
                let blocked = |p: &Vector2<f64>| {
                    p.x < margin
                        || p.y < margin
                        || p.x > w - margin
                        || p.y > d - margin
                        || scenario.room.obstacles.iter().any(|o| {
                            p.x > o.lo[0] - 0.3 && p.x < o.hi[0] + 0.3 && p.y > o.lo[1] - 0.3 && p.y < o.hi[1] + 0.3
                        })
                };
                let mut p = Vector2::from(*start);
                let mut heading: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let steps = (scenario.duration / WALK_STEP).ceil() as usize + 1;
                let mut knots = Vec::with_capacity(steps + 1);
                knots.push((0.0, p));
                for k in 1..=steps {
                    heading += turn_std * WALK_STEP.sqrt() * rng.sample::<f64, _>(StandardNormal);
                    let mut next = p + v * WALK_STEP * Vector2::new(heading.cos(), heading.sin());
                    let mut tries = 0;
                    while blocked(&next) && tries < 16 {
                        heading += std::f64::consts::PI * rng.random_range(0.5..1.5);
                        next = p + v * WALK_STEP * Vector2::new(heading.cos(), heading.sin());
                        tries += 1;
                    }
                    if !blocked(&next) {
                        p = next;
                    }
                    knots.push((k as f64 * WALK_STEP, p));
                }
                let period = knots.last().map_or(1.0, |k| k.0) + WALK_STEP;
                Ok(Self::Knots { knots, period })
            }
        }
    }

    /// The position at time `t`.
    pub(crate) fn position(&self, t: f64) -> Vector2<f64> {
        match self {
            Self::Circle { centre, radius, omega, phase } => {
                let a = phase + omega * t;
                centre + *radius * Vector2::new(a.cos(), a.sin())
            }
            Self::Knots { knots, period } => {
                let t = t.rem_euclid(*period);
                let i = knots.partition_point(|k| k.0 <= t).clamp(1, knots.len() - 1);
                let ((t0, a), (t1, b)) = (knots[i - 1], knots[i]);
                if t >= t1 || t1 <= t0 {
                    return if t >= t1 { b } else { a };
                }
                a + (b - a) * ((t - t0) / (t1 - t0))
            }
        }
    }
}
