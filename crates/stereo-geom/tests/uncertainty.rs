//! Depth intervals, quantisation cells, covariances and maps against their closed forms.

use approx::assert_relative_eq;
use stereo_geom::imss_core::nalgebra::Point3;
use stereo_geom::{Axis, MapQuantity};

use crate::fixtures::*;

#[test]
fn parallel_depth_interval_is_the_plane_spacing() {
    let pair = parallel();
    let (f, b, p) = (8e-3, 0.1, 6e-6);
    for z in [0.7, 1.0, 2.3, 4.0] {
        let q = Point3::new(0.0, 0.0, z);
        let d = pair.depth_interval(&q).expect("finite").expect("seen");
        let k = d.k as f64;
        assert_relative_eq!(d.length, f * b / (p * k * (k + 1.0)), max_relative = 1e-10);
        assert!(d.near.z <= z && z <= d.far.z);
    }
}

#[test]
fn analytic_and_bisected_intervals_agree() {
    for pair in [parallel(), unequal(), shifted(), convergent()] {
        for q in [Point3::new(0.0, 0.0, 1.5), Point3::new(0.05, 0.02, 2.5), Point3::new(-0.1, 0.0, 3.2)] {
            let a = pair.depth_interval(&q).expect("finite").expect("seen");
            let n = pair.depth_interval_numeric(&q).expect("finite").expect("seen");
            assert_relative_eq!(a.length, n.length, max_relative = 1e-8);
        }
    }
}

#[test]
fn depth_std_matches_the_closed_form() {
    let pair = parallel();
    let (f, b, p) = (8e-3, 0.1, 6e-6);
    for z in [1.0, 2.0, 3.0, 4.0, 5.0] {
        let sigma = pair.depth_std(&Point3::new(0.0, 0.0, z)).expect("finite").expect("in front");
        assert_relative_eq!(sigma, z * z * p / (f * b * 6f64.sqrt()), max_relative = 1e-12);
    }
}

#[test]
fn closed_form_jacobian_matches_central_differences() {
    for pair in [parallel(), unequal(), shifted()] {
        for q in [Point3::new(0.1, 0.05, 2.0), Point3::new(-0.2, -0.1, 1.1)] {
            let a = pair.triangulation_jacobian(&q).expect("finite").expect("in front");
            let n = pair.triangulation_jacobian_numeric(&q).expect("finite").expect("in front");
            assert_relative_eq!(a, n, epsilon = 1e-6 * a.amax(), max_relative = 1e-6);
        }
    }
}

#[test]
fn quantisation_cell_spans_two_plane_spacings() {
    let pair = parallel();
    let (f, b, p) = (8e-3, 0.1, 6e-6);
    for z in [1.0, 2.0, 3.0] {
        let q = Point3::new(0.02, 0.0, z);
        let cell = pair.quantisation_cell(&q).expect("finite").expect("seen");
        // The cell of label n reaches from plane Z_{n+1} to Z_{n-1}.
        let px = pair.quantise(&q).expect("finite").expect("seen");
        let n = px.disparity_label() as f64;
        let exact = f * b / p * (1.0 / (n - 1.0) - 1.0 / (n + 1.0));
        let zs = cell.vertices.map(|v| v.z);
        let z_extent = zs.iter().copied().fold(f64::MIN, f64::max) - zs.iter().copied().fold(f64::MAX, f64::min);
        assert_relative_eq!(z_extent, exact, max_relative = 1e-9);
        assert_relative_eq!(cell.depth_extent, 2.0 * p * z * z / (f * b), max_relative = 0.1);
        assert_relative_eq!(cell.width, p * z / f, max_relative = 0.1);
        let centroid = cell.vertices.iter().fold(Point3::origin(), |a, v| a + v.coords / 4.0);
        assert_eq!(pair.quantise(&centroid).expect("finite"), Some(px));
    }
}

#[test]
fn maps_mark_unseen_points() {
    let pair = parallel();
    let map = pair
        .uncertainty_map(
            Axis::new("x", -2.0, 2.0, 21).expect("axis"),
            Axis::at("y", 0.0).expect("axis"),
            Axis::new("z", 0.5, 5.0, 10).expect("axis"),
            MapQuantity::DepthStd,
        )
        .expect("map");
    assert_eq!(map.values.len(), 210);
    let seen = map.values.iter().filter(|v| v.is_some()).count();
    assert!(seen > 10 && seen < 210, "{seen}");
    // At x = 0 every depth beyond the overlap start is seen, growing as Z².
    let (a, b) = (map.get(10, 0, 1).expect("seen"), map.get(10, 0, 9).expect("seen"));
    let (za, zb) = (map.z.value(1), map.z.value(9));
    assert_relative_eq!(b / a, (zb / za).powi(2), max_relative = 1e-9);
}
