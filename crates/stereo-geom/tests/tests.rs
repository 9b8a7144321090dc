//! Integration tests of `stereo-geom`: closed forms, round trips, invariants and bad input.

mod fixtures {
    use stereo_geom::StereoPair;
    use stereo_geom::imss_core::Intrinsics;

    /// The reference camera of the methods notes: f = 8 mm, 6 µm pixels, VGA.
    pub fn camera() -> Intrinsics {
        Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid camera")
    }
    pub fn parallel() -> StereoPair {
        StereoPair::parallel(camera(), 0.1).expect("valid pair")
    }
    pub fn convergent() -> StereoPair {
        StereoPair::convergent_fixation(camera(), 0.3, 2.0).expect("valid pair")
    }
    pub fn shifted() -> StereoPair {
        StereoPair::sensor_shifted_at(camera(), 0.1, 2.0).expect("valid pair")
    }
    pub fn unequal() -> StereoPair {
        let right = Intrinsics::new(12e-3, 6e-6, 640, 480).expect("valid camera");
        StereoPair::parallel_unequal(camera(), right, 0.1).expect("valid pair")
    }
}

mod bad_input;
mod fov;
mod iso_disparity;
mod rectification;
mod triangulation;
mod uncertainty;
