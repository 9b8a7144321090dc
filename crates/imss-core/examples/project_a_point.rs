//! A point of the room seen by a camera: the pose that takes world coordinates to the camera's
//! (typed by its frames, so that poses compose only the right way round), the pinhole
//! projection, the pixel the sensor reports, and a Gaussian of the position that is checked
//! to be a covariance.
//!
//! `cargo run -p imss-core --example project_a_point`

use imss_core::nalgebra::{Matrix2, Point3, Rotation3, Vector2, Vector3};
use imss_core::{Camera, Gaussian, ImagePoint, Intrinsics, Pose, World};

fn main() -> Result<(), imss_core::Error> {
    let cam = Intrinsics::new(8e-3, 6e-6, 640, 480)?; // f = 8 mm, 6 µm pixels, VGA
    // The camera 2.5 m from the origin along z, looking back at it (z forward).
    let world_to_cam: Pose<World, Camera> = Pose::new(Rotation3::identity(), Vector3::new(0.0, 0.0, 2.5))?;
    for p in [Point3::new(0.0, 0.0, 0.0), Point3::new(0.3, -0.1, 0.5), Point3::new(1.0, 0.8, 0.0)] {
        let pc = world_to_cam.transform(&p);
        let f = cam.focal_length();
        let image = ImagePoint::new(f * pc.x / pc.z, f * pc.y / pc.z);
        match cam.quantise(image) {
            Some(px) => {
                let centre = cam.pixel_centre(px);
                println!(
                    "world ({:.2}, {:.2}, {:.2}) m → image ({:+.3}, {:+.3}) mm → pixel {px:?}; reported centre off by {:.2} µm",
                    p.x,
                    p.y,
                    p.z,
                    1e3 * image.u,
                    1e3 * image.v,
                    1e6 * (centre.u - image.u).hypot(centre.v - image.v)
                );
            }
            None => println!("world ({:.2}, {:.2}, {:.2}) m falls outside the sensor", p.x, p.y, p.z),
        }
    }
    // A floor position with its uncertainty; a matrix that is not a covariance is an error.
    let fix = Gaussian::new(Vector2::new(2.0, 3.0), Matrix2::new(0.04, 0.01, 0.01, 0.09))?;
    println!("a floor fix at {:?} with σ_x = {:.2} m", fix.mean().as_slice(), fix.cov()[(0, 0)].sqrt());
    let bad = Gaussian::new(Vector2::zeros(), Matrix2::new(1.0, 2.0, 2.0, 1.0));
    println!("an indefinite covariance is refused: {}", bad.expect_err("indefinite"));
    Ok(())
}
