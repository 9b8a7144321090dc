//! Integration tests of `coverage-ilp`: the model, the solvers against brute force, the
//! independent check and bad input.

use coverage_ilp::imss_core::Intrinsics;
use coverage_ilp::nalgebra::{Point3, Vector3};
use coverage_ilp::*;

fn planner(size: Vector3<f64>, obstacles: Vec<Cuboid>) -> Planner {
    let deg = std::f64::consts::PI / 180.0;
    Planner {
        space: Space::new(size, obstacles).expect("valid room"),
        camera: CameraModel::new(Intrinsics::new(3.6e-3, 6e-6, 640, 480).expect("valid"), 0.3, 9.0, 75.0 * deg)
            .expect("valid"),
        rail: Rail {
            height: size.z - 0.2,
            spacing: 0.5,
            inset: 0.05,
            pans: vec![-60.0 * deg, -30.0 * deg, 0.0, 30.0 * deg, 60.0 * deg],
            tilts: vec![-20.0 * deg, -40.0 * deg, -60.0 * deg],
        },
        b_min: 0.3,
        b_max: 1.0,
        accuracy: 0.1,
        person: Tetrahedron::new(0.3, 1.7).expect("valid"),
        kind: TargetKind::Faces,
    }
}

#[test]
fn a_room_is_planned_and_the_plan_passes_the_independent_check() {
    let p = planner(Vector3::new(5.0, 5.0, 3.0), vec![]);
    let positions: Vec<(f64, f64, f64)> =
        (0..3).flat_map(|i| (0..3).map(move |j| (1.5 + i as f64, 1.5 + j as f64, 0.0))).collect();
    let targets = p.targets(&positions).expect("inside");
    let built = p.build(targets, 1).expect("builds");
    assert_eq!(built.instance.targets, 27);
    let sol = solve(&built.instance, 20.0).expect("solves");
    assert!(matches!(sol.status, Status::Optimal | Status::Feasible { .. }), "{:?}", sol.status);
    let greedy_cost = sol.greedy.expect("greedy finds a plan");
    assert!(sol.objective <= greedy_cost);
    assert!(sol.objective >= sol.bound - 1e-9);
    let report = verify(&p, &built, &sol.selected, 0.1).expect("valid poses");
    assert_eq!(report.short, Vec::<usize>::new(), "independent check");
}

#[test]
fn ilp_agrees_with_brute_force_on_tiny_instances() {
    let mut state = 99u64;
    let mut rand = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 33) as u32
    };
    for _ in 0..30 {
        let (n, m) = (8 + rand() as usize % 6, 6 + rand() as usize % 6);
        let covers: Vec<Vec<u32>> = (0..n).map(|_| (0..m as u32).filter(|_| rand() % 3 == 0).collect()).collect();
        let inst = Instance {
            targets: m,
            covers,
            demand: Demand::Uniform(1),
            cost: None,
            conflicts: vec![vec![0, 1], vec![2, 3, 4]],
        };
        let bf = brute_force(&inst).expect("small");
        let sol = solve(&inst, 10.0).expect("solves");
        // A greedy plan, when found, is feasible and never cheaper than the optimum.
        if let Some(g) = greedy(&inst) {
            let mut have = vec![0u32; m];
            for &s in &g {
                for &t in &inst.covers[s] {
                    have[t as usize] += 1;
                }
            }
            assert!(have.iter().all(|&h| h >= 1), "greedy covers everything");
            assert!(inst.conflicts.iter().all(|grp| grp.iter().filter(|s| g.contains(&(**s as usize))).count() <= 1));
            assert!(sol.objective <= g.len() as f64);
        }
        match bf {
            Some((cost, _)) => {
                assert_eq!(sol.status, Status::Optimal);
                assert_eq!(sol.objective, cost);
            }
            None => assert!(matches!(sol.status, Status::Infeasible { .. })),
        }
    }
}

#[test]
fn occlusion_hides_targets_behind_an_obstacle() {
    let space = Space::new(
        Vector3::new(5.0, 5.0, 3.0),
        vec![Cuboid::new(Point3::new(2.0, 0.5, 0.0), Point3::new(3.0, 1.5, 2.0)).expect("valid")],
    )
    .expect("valid");
    let cam = CameraPose { position: Point3::new(2.5, 0.05, 2.8), pan: std::f64::consts::FRAC_PI_2, tilt: -0.8 };
    let model = planner(Vector3::new(5.0, 5.0, 3.0), vec![]).camera;
    let behind = Target { point: Point3::new(2.5, 2.0, 0.5), normal: None, position: 0 };
    let open = Target { point: Point3::new(4.5, 3.5, 0.5), normal: None, position: 0 };
    let empty = Space::new(Vector3::new(5.0, 5.0, 3.0), vec![]).expect("valid");
    assert!(cam.sees(&model, &behind, &empty));
    assert!(!cam.sees(&model, &behind, &space));
    assert_eq!(cam.sees(&model, &open, &space), cam.sees(&model, &open, &empty));
}

#[test]
fn the_budget_variant_covers_more_with_more_pairs() {
    let inst = Instance {
        targets: 4,
        covers: vec![vec![0, 1], vec![2], vec![3], vec![1, 2, 3]],
        demand: Demand::Uniform(1),
        cost: None,
        conflicts: vec![],
    };
    let (one, _) = max_coverage(&inst, 1, 5.0).expect("solves");
    let (two, sel) = max_coverage(&inst, 2, 5.0).expect("solves");
    assert_eq!((one, two), (0.75, 1.0));
    assert_eq!(sel.len(), 2);
}

mod bad_input {
    use super::*;

    #[test]
    fn rooms_targets_ranges_and_files() {
        assert!(Space::new(Vector3::new(0.0, 5.0, 3.0), vec![]).is_err(), "empty room");
        let p = planner(Vector3::new(5.0, 5.0, 3.0), vec![]);
        assert!(matches!(p.targets(&[(6.0, 1.0, 0.0)]), Err(Error::OutsideRoom { .. })));
        assert!(matches!(candidates(&[], &p.rail, 1.0, 0.5), Err(Error::InvertedRange { .. })));
        let zero_fov = Intrinsics::new(3.6e-3, 6e-6, 1, 1).expect("valid");
        assert!(CameraModel::new(zero_fov, 0.3, 9.0, 0.0).is_err(), "zero view angle");
        assert!(CameraModel::new(zero_fov, 9.0, 0.3, 1.0).is_err(), "inverted range");
        assert!(
            Instance::from_json(r#"{"targets": 2, "covers": [[0, 5]], "demand": 1}"#).is_err(),
            "target out of range"
        );
        assert!(Instance::from_json(r#"{"targets": 2, "covers": [[0]]}"#).is_err(), "missing demand");
        assert!(Instance::from_json("not json").is_err());
        let ok = Instance::from_json(r#"{"targets": 2, "covers": [[0], [1]], "demand": [1, 2]}"#).expect("valid");
        let sol = solve(&ok, 5.0).expect("solves");
        assert_eq!(sol.status, Status::Infeasible { uncoverable: vec![1] }, "target 1 needs two covering candidates");
        assert!(solve(&ok, 0.0).is_err(), "time limit");
    }
}
