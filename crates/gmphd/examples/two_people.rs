//! Two people walking through a room, seen by one camera with misses and clutter, tracked
//! by the labelled GM-PHD filter: each keeps one label, and OSPA scores the estimates.
//!
//! `cargo run -p gmphd --example two_people`

use gmphd::imss_core::{Gaussian, LinearMeasurement, SensorId};
use gmphd::nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};
use gmphd::{Clutter, ConstantVelocity, GmPhd, GmPhdParams, ProcessNoise, Sensor, ospa};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;

fn main() -> Result<(), gmphd::Error> {
    let motion = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(0.5))?;
    let birth = vec![(0.1, Gaussian::new(Vector4::new(0.0, 0.0, 0.0, 0.0), Matrix4::identity() * 25.0)?)];
    let mut filter = GmPhd::new(GmPhdParams::default().check()?, motion, birth)?;
    let h = Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let (lo, hi) = (Vector2::new(-5.0, -5.0), Vector2::new(5.0, 5.0));
    let camera = Sensor::new(
        SensorId(0),
        LinearMeasurement::new(h, Matrix2::identity() * 0.01)?,
        0.9,
        Clutter::uniform(0.5, lo, hi)?,
    )?;
    let mut rng = ChaCha12Rng::seed_from_u64(7);
    for k in 0..20 {
        let t = 0.5 * k as f64;
        let people = [Vector2::new(-3.0 + 0.4 * t, 1.0), Vector2::new(2.0, -3.0 + 0.3 * t)];
        // What the camera reports: each person with probability 0.9 and 10 cm noise, plus clutter.
        let mut zs = Vec::new();
        for p in &people {
            if rng.random::<f64>() < 0.9 {
                zs.push(p + Vector2::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)));
            }
        }
        if rng.random::<f64>() < 0.5 {
            zs.push(Vector2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)));
        }
        let estimates = filter.step(t, &camera, &zs)?;
        let positions: Vec<Vector2<f64>> = estimates.iter().map(|e| Vector2::new(e.mean[0], e.mean[2])).collect();
        let score = ospa(&people, &positions, 1.0, 2.0)?;
        let labels: Vec<u64> = estimates.iter().map(|e| e.label.0).collect();
        println!("t = {t:>4.1} s: {} measurements, labels {labels:?}, OSPA {:.3} m", zs.len(), score.total);
    }
    Ok(())
}
