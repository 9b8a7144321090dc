//! Dithering halves the depth quantisation error (Papers II, III): points measured by one
//! parallel pair, and by the same pair over four image pairs with sub-pixel sensor shifts;
//! the RMS and largest depth errors of 500 points near each depth from 1.5 to 4 m.
//!
//! `cargo run -p dither-depth --example dither_a_point`

use dither_depth::stereo_geom::{
    StereoPair,
    imss_core::{Intrinsics, nalgebra::Point3},
};
use dither_depth::{Actuation, Dither, DitherPlan, imss_core};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;

fn main() -> Result<(), dither_depth::Error> {
    let pair = StereoPair::parallel(Intrinsics::new(8e-3, 6e-6, 640, 480)?, 0.1)?;
    let dither = Dither::new(pair, DitherPlan::four_pairs(), Actuation::SensorShift)?;
    let mut rng = ChaCha12Rng::seed_from_u64(2);
    println!("{:>6} {:>22} {:>22} {:>10}", "Z (m)", "plain RMS / max (mm)", "dithered RMS / max (mm)", "σ_Z (mm)");
    for z in [1.5, 2.0, 2.5, 3.0, 3.5, 4.0] {
        let (mut plain, mut dithered, mut sigma) = (Vec::new(), Vec::new(), 0.0);
        for _ in 0..500 {
            let p =
                Point3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.1..0.1), z + rng.random_range(-0.1..0.1));
            let Some(px) = pair.quantise(&p)? else { continue };
            let Some(q) = pair.triangulate(&pair.pixel_centres(&px))? else { continue };
            let run = dither.estimate_point(&p)?;
            plain.push(q.z - p.z);
            dithered.push(run.estimate.depth() - p.z);
            sigma = run.estimate.sigma_z;
        }
        let summary = |e: &[f64]| -> Result<String, dither_depth::Error> {
            let max = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            Ok(format!("{:.1} / {:.1}", 1e3 * imss_core::stats::rms(e)?, 1e3 * max))
        };
        println!("{z:>6.1} {:>22} {:>22} {:>10.1}", summary(&plain)?, summary(&dithered)?, 1e3 * sigma);
    }
    Ok(())
}
