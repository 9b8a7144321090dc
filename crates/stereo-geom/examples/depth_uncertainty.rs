//! How well a stereo pair measures depth across a room: the spacing of the iso-disparity
//! planes (the quantisation step along the viewing ray) and the depth standard deviation
//! `σ_Z = Z² p / (f b √6)` of a parallel pair, against a convergent pair fixating 2 m ahead,
//! from 1 to 5 m.
//!
//! `cargo run -p stereo-geom --example depth_uncertainty`

use stereo_geom::StereoPair;
use stereo_geom::imss_core::{Intrinsics, nalgebra::Point3};

fn main() -> Result<(), stereo_geom::Error> {
    let cam = Intrinsics::new(8e-3, 6e-6, 640, 480)?; // f = 8 mm, 6 µm pixels
    let parallel = StereoPair::parallel(cam, 0.3)?; // b = 30 cm
    let convergent = StereoPair::convergent_fixation(cam, 0.3, 2.0)?;
    println!(
        "{:>6} {:>22} {:>22} {:>24}",
        "Z (m)", "parallel ΔZ / σ_Z (mm)", "closed form σ_Z (mm)", "convergent ΔZ / σ_Z (mm)"
    );
    for z in [1.0, 2.0, 3.0, 4.0, 5.0] {
        let p = Point3::new(0.1, 0.0, z);
        let row = |pair: &StereoPair| -> Result<String, stereo_geom::Error> {
            Ok(match (pair.depth_interval(&p)?, pair.depth_std(&p)?) {
                (Some(step), Some(sigma)) => format!("{:.1} / {:.1}", 1e3 * step.length, 1e3 * sigma),
                _ => "not seen".to_owned(),
            })
        };
        let closed = z * z * 6e-6 / (8e-3 * 0.3 * 6f64.sqrt());
        println!("{z:>6.1} {:>22} {:>22.1} {:>24}", row(&parallel)?, 1e3 * closed, row(&convergent)?);
    }
    Ok(())
}
