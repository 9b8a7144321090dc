//! Integration tests of `coverage-ilp`: the model, the solvers against brute force, the
//! independent check and bad input.

use coverage_ilp::imss_core::Intrinsics;
use coverage_ilp::nalgebra::{Point3, Vector3};
use coverage_ilp::*;

fn planner(size: Vector3<f64>, obstacles: Vec<Aabb>) -> Planner {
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
            vergences: vec![0.0],
            corners: false,
        },
        b_min: 0.3,
        b_max: 1.0,
        accuracy: 0.1,
        person: Tetrahedron::new(0.3, 1.7).expect("valid"),
        kind: TargetKind::Faces,
        lenses: Vec::new(),
        dither: 1,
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
        vec![Aabb::new(Point3::new(2.0, 0.5, 0.0), Point3::new(3.0, 1.5, 2.0)).expect("valid")],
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
    // One frustum for many points decides as the module's definition does: |α| ≤ γ_h/2,
    // |β| ≤ β_max, within range, unoccluded.
    let frustum = cam.frustum(&model);
    let (x, y, z) = cam.axes();
    let definition = |p: &Point3<f64>, space: &Space| {
        let d = p - cam.position;
        let (xc, yc, zc) = (d.dot(&x), d.dot(&y), d.dot(&z));
        let (alpha, beta) = (xc.atan2(zc), yc.atan2(xc.hypot(zc)));
        zc > 0.0
            && (model.min_range..=model.max_range).contains(&d.norm())
            && alpha.abs() <= model.half_azimuth()
            && beta.abs() <= model.half_elevation()
            && space.clear(&cam.position, p)
    };
    let (mut seen, mut all) = (0, 0);
    for i in 0..20 {
        for j in 0..20 {
            for h in [0.1, 1.0, 2.0] {
                let p = Point3::new(0.125 + 0.25 * f64::from(i), 0.125 + 0.25 * f64::from(j), h);
                let t = Target { point: p, normal: None, position: 0 };
                let want = definition(&p, &space);
                assert_eq!(frustum.sees(&t, &space), want, "{p}");
                seen += usize::from(want);
                all += 1;
            }
        }
    }
    assert!(seen > 100 && seen < all, "{seen} of {all}: the test crosses the view's edges");
    // On and just off the edges (where the tangent test leaves the decision to the
    // arctangents, and just outside that margin), on both sides of the axis.
    let (mut edge_seen, mut edge_all) = (0, 0);
    for along_azimuth in [true, false] {
        let half = if along_azimuth { model.half_azimuth() } else { model.half_elevation() };
        for rel in [-1e-6, -1e-8, -1e-10, -1e-13, 0.0, 1e-13, 1e-10, 1e-8, 1e-6] {
            for sign in [-1.0, 1.0] {
                let a = sign * half * (1.0 + rel);
                let dir = if along_azimuth { x * a.sin() + z * a.cos() } else { y * a.sin() + z * a.cos() };
                let p = cam.position + dir * 3.0;
                let t = Target { point: p, normal: None, position: 0 };
                let want = definition(&p, &empty);
                assert_eq!(frustum.sees(&t, &empty), want, "{p} at {rel} of the edge");
                edge_seen += usize::from(want);
                edge_all += 1;
            }
        }
    }
    assert!(edge_seen > 10 && edge_seen < edge_all, "{edge_seen} of {edge_all} on the edges");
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
    let one = max_coverage(&inst, 1, 5.0).expect("solves").share;
    let covered = max_coverage(&inst, 2, 5.0).expect("solves");
    assert!(covered.optimal);
    let (two, sel) = (covered.share, covered.selected);
    assert_eq!((one, two), (0.75, 1.0));
    assert_eq!(sel.len(), 2);
}

/// A small seeded generator for random instances (no dev-dependency needed).
fn lcg(seed: u64) -> impl FnMut() -> u32 {
    let mut state = seed;
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 33) as u32
    }
}

#[test]
fn presolve_keeps_the_optimum_and_lifts_to_a_feasible_plan() {
    let mut rand = lcg(7);
    for round in 0..60 {
        let (n, m) = (6 + rand() as usize % 10, 4 + rand() as usize % 8);
        let inst = Instance {
            targets: m,
            covers: (0..n).map(|_| (0..m as u32).filter(|_| rand().is_multiple_of(3)).collect()).collect(),
            demand: if round % 4 == 0 { Demand::Uniform(2) } else { Demand::Uniform(1) },
            cost: (round % 2 == 0).then(|| (0..n).map(|_| f64::from(1 + rand() % 3)).collect()),
            conflicts: (0..n as u32 / 3).map(|g| vec![3 * g, 3 * g + 1]).collect(),
        };
        let reduced = presolve(&inst).expect("valid");
        assert!(reduced.instance.covers.len() <= n && reduced.instance.targets <= m);
        let full = brute_force(&inst).expect("small");
        let small = brute_force(&reduced.instance).expect("small");
        match (full, small) {
            (Some((a, _)), Some((b, sel))) => {
                assert_eq!(a, b, "round {round}");
                let lifted = reduced.lift(&sel);
                let mut have = vec![0u32; m];
                lifted.iter().flat_map(|&s| &inst.covers[s]).for_each(|&t| have[t as usize] += 1);
                assert!((0..m).all(|t| have[t] >= inst.demand.of(t)), "round {round}: lifted plan covers");
            }
            (None, None) => {}
            (a, b) => panic!("round {round}: feasibility differs: {a:?} vs {b:?}"),
        }
        let with =
            solve_with(&inst, &SolveParams { time_limit: 10.0, ..SolveParams::default() }.check().expect("valid"))
                .expect("solves");
        let without = solve_with(
            &inst,
            &SolveParams { time_limit: 10.0, presolve: false, ..SolveParams::default() }.check().expect("valid"),
        )
        .expect("solves");
        let same = (with.objective - without.objective).abs() < 1e-9
            || (with.objective.is_nan() && without.objective.is_nan());
        assert!(same, "round {round}: {} vs {}", with.objective, without.objective);
        // A cold start (no greedy plan to start from or bound by) reaches the same optimum.
        let cold = solve_with(
            &inst,
            &SolveParams { time_limit: 10.0, warm_start: false, ..SolveParams::default() }.check().expect("valid"),
        )
        .expect("solves");
        let same =
            (with.objective - cold.objective).abs() < 1e-9 || (with.objective.is_nan() && cold.objective.is_nan());
        assert!(same, "round {round}: warm {} vs cold {}", with.objective, cold.objective);
    }
}

#[test]
fn moving_pairs_follow_a_walking_person() {
    let (p, _) = presets::default_room().expect("valid");
    let path: Vec<Vec<presets::Position>> =
        [(1.5, 1.5, 0.0), (2.5, 2.0, 0.5), (3.5, 2.5, 1.0)].iter().map(|&q| vec![q]).collect();
    let plan = p.plan_moving(&path, 1, &SolveConfig::default()).expect("plans");
    assert_eq!(plan.steps.len(), 3);
    let n = plan.pairs();
    assert!(n >= 2, "three faces 120° apart need two pairs");
    for step in &plan.steps {
        assert_eq!(step.pairs.len(), n);
        assert!(step.minimum <= n);
        let check = verify(&p, &step.built, &step.pairs, 0.1).expect("valid");
        assert_eq!(check.short, Vec::<usize>::new());
        assert!(step.movement >= 0.0);
    }
    assert_eq!(plan.steps[0].movement, 0.0);
    assert!((plan.movement - plan.steps.iter().map(|s| s.movement).sum::<f64>()).abs() < 1e-12);
    assert!(matches!(p.plan_moving(&[], 1, &SolveConfig::default()), Err(Error::Core(_))), "empty path");
}

#[test]
fn retargeting_covers_what_it_can_with_the_least_movement() {
    let (p, _) = presets::default_room().expect("valid");
    let opts = SolveConfig::default();
    // One person; pairs start at a plan for a far corner.
    let start = p.build(p.targets(&[(1.0, 1.0, 0.0)]).expect("inside"), 1).expect("builds");
    let held = p.plan_moving(&[vec![(1.0, 1.0, 0.0)]], 1, &opts).expect("plans").steps[0].pairs.clone();
    // Staying put is free and covers the same targets: retargeting to them moves nothing.
    let same = p.retarget(&start, &held, &opts).expect("solves");
    assert_eq!(same.covered, start.instance.targets);
    assert!(same.movement.abs() < 1e-9, "moved {} m for nothing", same.movement);
    // The person walks to the far corner: everything is covered again, and the movement is the
    // least of every feasible arrangement (enumeration over the covering candidates).
    let far = p.build(p.targets(&[(4.0, 4.0, 0.0)]).expect("inside"), 1).expect("builds");
    let moved = p.retarget(&far, &held, &opts).expect("solves");
    assert_eq!(moved.covered, far.instance.targets);
    assert!(moved.movement > 0.0);
    let check = verify(&p, &far, &moved.pairs, 0.1).expect("valid");
    assert_eq!(check.short, Vec::<usize>::new());
    let best = p.replan_movement(&far, &held, &moved.pairs).expect("few pairs");
    assert!((best - moved.movement).abs() < 1e-9);
    // Too few pairs for everything: one pair covers as much as any single candidate can.
    let one = p.retarget(&far, &held[..1], &opts).expect("solves");
    let most = far.instance.covers.iter().map(Vec::len).max().unwrap_or(0);
    assert_eq!(one.covered, most.min(far.instance.targets));
    assert!(matches!(p.retarget(&far, &[], &opts), Err(Error::Core(_))), "no pairs");
    assert!(matches!(p.retarget(&far, &[usize::MAX], &opts), Err(Error::BadInstance { .. })), "no such candidate");
}

#[test]
fn rail_distance_goes_the_short_way_round() {
    let (p, _) = presets::default_room().expect("valid");
    let mounts = p.rail.mounts(&p.space).expect("valid");
    let l = p.rail.loop_length(&p.space);
    assert!((l - 4.0 * 4.9).abs() < 1e-12);
    let (first, last) = (&mounts[0], &mounts[mounts.len() - 1]);
    // The first mount (0.55, 0.05) and the last (0.05, 0.45) are 0.9 m apart round the corner.
    assert!((first.position.x - 0.55).abs() < 1e-12 && (last.position.y - 0.45).abs() < 1e-12);
    assert!((p.rail.distance(&p.space, first, last) - 0.9).abs() < 1e-9);
    for a in &mounts {
        for b in &mounts {
            let d = p.rail.distance(&p.space, a, b);
            assert!(d >= 0.0 && d <= l / 2.0 + 1e-12);
            assert!(d + 1e-9 >= (a.position - b.position).norm() / 2f64.sqrt(), "never shorter than the chord allows");
        }
    }
}

#[test]
fn the_floor_map_counts_the_pairs_that_cover_each_cell() {
    let (p, positions) = presets::default_room().expect("valid");
    let built = p.build(p.targets(&positions).expect("inside"), 1).expect("builds");
    let sol = solve(&built.instance, 20.0).expect("solves");
    let map = p.floor_map(&built, &sol.selected, 0.5, 0.6).expect("valid");
    assert_eq!((map.nx, map.ny), (10, 10));
    for (ix, iy) in [(0, 0), (4, 5), (9, 2)] {
        let t = Target {
            point: Point3::new(0.25 + 0.5 * ix as f64, 0.25 + 0.5 * iy as f64, 0.6),
            normal: None,
            position: 0,
        };
        let direct =
            sol.selected.iter().filter(|&&s| p.covers(&built.candidates[s], &t).expect("valid")).count() as u32;
        assert_eq!(map.at(ix, iy), direct);
    }
    assert!(map.at(5, 5) >= 2, "the room's centre is seen by several pairs");
    assert!(p.floor_map(&built, &sol.selected, 0.0, 0.6).is_err());
    assert!(p.floor_map(&built, &sol.selected, 0.5, 9.0).is_err());
}

#[test]
fn footprints_lie_on_their_plane_or_at_the_range_limit() {
    let (p, _) = presets::default_room().expect("valid");
    let pose = CameraPose { position: Point3::new(2.5, 0.05, 2.8), pan: std::f64::consts::FRAC_PI_2, tilt: -0.7 };
    let outline = pose.footprint(&p.camera, 0.6, 8);
    assert_eq!(outline.len(), 32);
    for q in outline {
        let on_plane = (q.z - 0.6).abs() < 1e-9;
        let at_range = ((q - pose.position).norm() - p.camera.max_range).abs() < 1e-9;
        assert!(on_plane || at_range, "{q:?}");
    }
}

#[test]
fn a_care_home_floor_is_planned_room_by_room_with_its_privacy() {
    let floor = presets::care_home_floor().expect("valid");
    let built = floor.build().expect("builds");
    // Private rooms have no instance; the joined one numbers the rooms' one after another.
    let private: Vec<bool> = floor.rooms.iter().map(|r| r.demand == 0).collect();
    assert_eq!(built.rooms.iter().map(Option::is_none).collect::<Vec<_>>(), private);
    let each = |f: fn(&Built) -> usize| built.rooms.iter().flatten().map(f).sum::<usize>();
    assert_eq!(built.instance.covers.len(), each(|b| b.candidates.len()));
    assert_eq!(built.instance.targets, each(|b| b.targets.len()));
    let config = SolveParams { backend: Backend::SetCover, ..SolveParams::within(60.0) }.check().expect("valid");
    let sol = floor.solve(&built, &config).expect("solves");
    assert_eq!(sol.status, Status::Optimal);
    // The joined optimum is the sum of the rooms' own.
    let alone: f64 =
        built.rooms.iter().flatten().map(|b| solve_with(&b.instance, &config).expect("solves").objective).sum();
    assert_eq!(sol.objective, alone);
    let per_room = built.split(&sol.selected).expect("in range");
    assert_eq!(per_room.iter().map(Vec::len).sum::<usize>(), sol.selected.len());
    // Joining the rooms' plans gives the floor's back.
    let mut joined = built.join(&per_room).expect("in range");
    joined.sort_unstable();
    let mut selected = sol.selected.clone();
    selected.sort_unstable();
    assert_eq!(joined, selected);
    let check = floor.verify(&built, &sol.selected, 0.01).expect("checks");
    assert_eq!((check.share(), check.peeking), (1.0, 0));
    // Without its privacy zone bedroom 1 offers pairs that look into its wash corner.
    let open = Floor { rooms: floor.rooms.iter().map(|r| FloorRoom { privacy: vec![], ..r.clone() }).collect() };
    let open_built = open.build().expect("builds");
    let first = |b: &FloorBuilt| b.rooms[0].as_ref().expect("bedroom 1 has a demand").candidates.len();
    assert!(first(&open_built) > first(&built), "the zone removes candidates");
    let offered: Vec<usize> = (0..first(&open_built)).collect();
    assert!(floor.peeking(&open_built, &offered).expect("in range") > 0);
    // A floor file reads back.
    let json = serde_json::to_string(&floor).expect("serialises");
    assert_eq!(serde_json::from_str::<Floor>(&json).expect("reads"), floor);
}

#[test]
fn a_two_stage_dither_halves_the_depth_step() {
    // Paper II: with the thesis's four image pairs (two stages per camera) the disparity is
    // quantised at p/2, so the step along the ray is half the undithered one, to the first
    // order in step/range, at every point the pair sees.
    let plain = planner(Vector3::new(5.0, 5.0, 3.0), vec![]);
    let dithered = Planner { dither: 2, ..plain.clone() };
    let built = plain.build(plain.targets(&[(2.5, 2.5, 0.0), (1.5, 3.5, 1.0)]).expect("inside"), 1).expect("builds");
    let (mut ratios, mut seen) = (Vec::new(), 0);
    for c in built.candidates.iter().step_by(7) {
        let model = plain.model_of(c).expect("valid");
        let (a, b) = (plain.pair(c, &model).expect("valid"), dithered.pair(c, &model).expect("valid"));
        for t in &built.targets {
            if !(c.poses.0.sees(&model, t, &plain.space) && c.poses.1.sees(&model, t, &plain.space)) {
                continue;
            }
            seen += 1;
            if let (Some(x), Some(y)) = (Planner::depth_step(&a, &t.point), Planner::depth_step(&b, &t.point)) {
                ratios.push(y / x);
            }
        }
    }
    assert!(ratios.len() >= 50 && ratios.len() == seen, "{} steps of {seen} seen targets", ratios.len());
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!((mean - 0.5).abs() < 0.01, "mean ratio {mean}");
    assert!(ratios.iter().all(|r| (r - 0.5).abs() < 0.05), "{ratios:?}");
    // Never more pairs than without the dither, and its plan passes the independent check
    // (whose march uses the fused grid's levels).
    let positions: Vec<(f64, f64, f64)> =
        (0..3).flat_map(|i| (0..3).map(move |j| (1.5 + i as f64, 1.5 + j as f64, 0.0))).collect();
    let plan = |p: &Planner| {
        let built = p.build(p.targets(&positions).expect("inside"), 1).expect("builds");
        let sol = solve(&built.instance, 20.0).expect("solves");
        assert_eq!(sol.status, Status::Optimal);
        assert_eq!(verify(p, &built, &sol.selected, 0.01).expect("checks").share(), 1.0);
        sol.objective
    };
    let tight = |p: &Planner| Planner { accuracy: 0.03, ..p.clone() };
    assert!(plan(&tight(&dithered)) < plan(&tight(&plain)), "a tight accuracy: the dither saves pairs");
}

#[test]
fn a_convergent_pair_has_the_closed_form_convergent_step() {
    // A level pair on wall 0 (y = 0.05, looking along +y) turned in by 20°: in the rig frame
    // of stereo-geom's convergent pair (x along the baseline, y down, z forward; origin
    // between the lenses) its step must be the closed-form conics' at every point.
    let mut p = planner(Vector3::new(5.0, 5.0, 3.0), vec![]);
    let v = 20f64.to_radians();
    (p.rail.pans, p.rail.tilts, p.rail.vergences) = (vec![0.0], vec![0.0], vec![v]);
    let mounts = p.rail.mounts(&p.space).expect("valid");
    let all = candidates(&mounts, &p.rail, 0.5, 1.0, 1).expect("valid");
    let c = *all.iter().find(|c| mounts[c.mounts.0].wall == 0).expect("a pair on wall 0");
    assert!((c.vergence - v).abs() < 1e-12 && c.poses.1.pan - c.poses.0.pan > 0.0);
    assert!(c.poses.0.position.x < c.poses.1.position.x, "the left camera is on the left");
    let model = p.model_of(&c).expect("valid");
    let general = p.pair(&c, &model).expect("valid");
    let convergent =
        stereo_geom::StereoPair::convergent(model.intrinsics, model.intrinsics, c.baseline, v / 2.0, v / 2.0)
            .expect("valid");
    let mid = Point3::from((c.poses.0.position.coords + c.poses.1.position.coords) / 2.0);
    let mut compared = 0;
    for (dx, dy, dz) in [(0.0, 2.0, 0.0), (0.3, 3.0, -0.2), (-0.5, 2.5, 0.3), (0.1, 4.0, 0.1)] {
        let world = mid + Vector3::new(dx, dy, dz);
        let rig = Point3::new(dx, -dz, dy);
        let ours = Planner::depth_step(&general, &world);
        let closed = convergent.depth_interval(&rig).expect("finite").map(|i| i.length);
        match (ours, closed) {
            (Some(a), Some(b)) => {
                assert!((a - b).abs() <= 1e-6 * b, "at {world}: {a} against {b}");
                compared += 1;
            }
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "at {world}"),
        }
    }
    assert!(compared >= 3, "{compared} points compared");
    // A divergent pair (the vergence the wrong way round) has another step.
    let divergent = stereo_geom::StereoPair::general(
        model.intrinsics,
        model.intrinsics,
        CameraPose { pan: c.poses.0.pan + v, ..c.poses.0 }.world_to_camera().expect("valid").retag(),
        CameraPose { pan: c.poses.1.pan - v, ..c.poses.1 }.world_to_camera().expect("valid").retag(),
    )
    .expect("valid");
    let at = mid + Vector3::new(0.0, 2.0, 0.0);
    let (a, b) = (Planner::depth_step(&general, &at), Planner::depth_step(&divergent, &at));
    assert!(a.zip(b).is_none_or(|(a, b)| (a - b).abs() > 1e-3 * a), "{a:?} {b:?}");
}

#[test]
fn pairs_across_a_corner_look_into_the_room_and_plan_fewer_pairs() {
    let (mut p, positions) = presets::default_room().expect("valid");
    let targets = p.targets(&positions).expect("inside");
    let narrow = p.build(targets.clone(), 1).expect("builds");
    p.rail.corners = true;
    let wide = p.build(targets, 1).expect("builds");
    let corner: Vec<&StereoCandidate> = wide.candidates.iter().filter(|c| c.across_corner(&wide.mounts)).collect();
    assert!(!corner.is_empty() && wide.candidates.len() == narrow.candidates.len() + corner.len());
    for c in &corner {
        let (a, b) = (&wide.mounts[c.mounts.0], &wide.mounts[c.mounts.1]);
        assert!((a.wall + 1) % 4 == b.wall || (b.wall + 1) % 4 == a.wall, "adjacent walls");
        assert!((0.5 - 1e-9..=1.0 + 1e-9).contains(&c.baseline));
    }
    // With no pan offset a pair across a corner looks along its baseline's inward normal: into
    // the room, at 45° to both walls for mounts equally far from the corner.
    let mut level = p.rail.clone();
    level.pans = vec![0.0];
    let only: Vec<StereoCandidate> = candidates(&wide.mounts, &level, 0.5, 1.0, 1)
        .expect("valid")
        .into_iter()
        .filter(|c| c.across_corner(&wide.mounts))
        .collect();
    assert!(!only.is_empty());
    for c in &only {
        let (a, b) = (wide.mounts[c.mounts.0].position, wide.mounts[c.mounts.1].position);
        let axis = c.poses.0.axes().2;
        assert!(axis.dot(&(b - a)).abs() < 1e-9, "perpendicular to the baseline");
        let centre = Point3::new(2.5, 2.5, a.z);
        assert!(axis.dot(&(centre - a)) > 0.0, "into the room: {c:?}");
    }
    let params = SolveParams { backend: Backend::SetCover, ..SolveParams::within(30.0) }.check().expect("valid");
    let (a, b) =
        (solve_with(&narrow.instance, &params).expect("solves"), solve_with(&wide.instance, &params).expect("solves"));
    assert_eq!((a.status.clone(), b.status.clone()), (Status::Optimal, Status::Optimal));
    assert!(b.objective < a.objective, "corners: {} against {}", b.objective, a.objective);
    assert_eq!(verify(&p, &wide, &b.selected, 0.01).expect("valid").share(), 1.0);
}

#[cfg(feature = "highs")]
#[test]
fn highs_finds_the_same_optimum_as_microlp() {
    let (p, positions) = presets::default_room().expect("valid");
    let built = p.build(p.targets(&positions).expect("inside"), 1).expect("builds");
    let micro = solve_with(&built.instance, &SolveConfig::default()).expect("solves");
    for presolve in [true, false] {
        let highs = solve_with(
            &built.instance,
            &SolveParams { backend: Backend::Highs, presolve, ..SolveParams::default() }.check().expect("valid"),
        )
        .expect("solves");
        assert_eq!(highs.status, Status::Optimal);
        assert_eq!(highs.objective, micro.objective);
        assert_eq!(verify(&p, &built, &highs.selected, 0.1).expect("valid").short, Vec::<usize>::new());
    }
    let infeasible = Instance {
        targets: 2,
        covers: vec![vec![0, 1], vec![1]],
        demand: Demand::PerTarget(vec![2, 1]),
        cost: None,
        conflicts: vec![],
    };
    let sol = solve_with(
        &infeasible,
        &SolveParams { backend: Backend::Highs, ..SolveParams::default() }.check().expect("valid"),
    )
    .expect("diagnosed");
    assert_eq!(sol.status, Status::Infeasible { uncoverable: vec![0] });
    let conflicted = Instance {
        targets: 2,
        covers: vec![vec![0], vec![1]],
        demand: Demand::Uniform(1),
        cost: None,
        conflicts: vec![vec![0, 1]],
    };
    let sol = solve_with(
        &conflicted,
        &SolveParams { backend: Backend::Highs, presolve: false, ..SolveParams::default() }.check().expect("valid"),
    )
    .expect("solves");
    assert_eq!(sol.status, Status::Infeasible { uncoverable: vec![] });
}

/// The exact covering solver ([`Backend::SetCover`]) against brute force, its progress reports,
/// its time limit and its diagnosis of infeasibility.
mod set_cover {
    use super::*;

    /// Random instances shaped like the rail's: candidates are pairs of mounts (two groups
    /// each, so odd cycles of conflicts occur), with demands of 1 or 2 and, every other round,
    /// fractional costs.
    fn rail_like(rand: &mut impl FnMut() -> u32, round: usize) -> Instance {
        let (mounts, m) = (5 + rand() as usize % 4, 4 + rand() as usize % 7);
        let mut covers = Vec::new();
        let mut groups: Vec<Vec<u32>> = vec![Vec::new(); mounts];
        for a in 0..mounts {
            for b in a + 1..(a + 3).min(mounts) {
                for _ in 0..1 + rand() % 2 {
                    groups[a].push(covers.len() as u32);
                    groups[b].push(covers.len() as u32);
                    covers.push((0..m as u32).filter(|_| rand().is_multiple_of(3)).collect::<Vec<u32>>());
                }
            }
        }
        let n = covers.len().min(18);
        covers.truncate(n);
        for g in &mut groups {
            g.retain(|&s| (s as usize) < n);
        }
        Instance {
            targets: m,
            covers,
            demand: if round.is_multiple_of(3) {
                Demand::PerTarget((0..m).map(|_| 1 + rand() % 2).collect())
            } else {
                Demand::Uniform(1)
            },
            cost: (round % 2 == 1).then(|| (0..n).map(|_| 0.5 + f64::from(rand() % 7) * 0.25).collect()),
            conflicts: groups.into_iter().filter(|g| g.len() > 1).collect(),
        }
    }

    fn feasible(inst: &Instance, plan: &[usize]) -> bool {
        let mut have = vec![0u32; inst.targets];
        plan.iter().flat_map(|&s| &inst.covers[s]).for_each(|&t| have[t as usize] += 1);
        (0..inst.targets).all(|t| have[t] >= inst.demand.of(t))
            && inst.conflicts.iter().all(|g| g.iter().filter(|s| plan.contains(&(**s as usize))).count() <= 1)
    }

    #[test]
    fn it_agrees_with_brute_force() {
        let mut rand = lcg(2022);
        let (mut optimal, mut infeasible, mut branched) = (0, 0, 0);
        for round in 0..300 {
            let inst = rail_like(&mut rand, round);
            let truth = brute_force(&inst).expect("small");
            for presolve in [true, false] {
                let params = SolveParams { backend: Backend::SetCover, presolve, ..SolveParams::within(10.0) };
                let mut nodes = 0;
                let sol =
                    solve_observed(&inst, &params.check().expect("valid"), &mut |p| nodes = p.nodes).expect("solves");
                branched += usize::from(nodes > 1);
                match &truth {
                    Some((cost, _)) => {
                        assert_eq!(sol.status, Status::Optimal, "round {round}");
                        assert!((sol.objective - cost).abs() < 1e-9, "round {round}: {} vs {cost}", sol.objective);
                        assert!(feasible(&inst, &sol.selected), "round {round}: the plan is feasible");
                        optimal += 1;
                    }
                    None => {
                        assert!(matches!(sol.status, Status::Infeasible { .. }), "round {round}: {:?}", sol.status);
                        infeasible += 1;
                    }
                }
            }
        }
        // Both outcomes are exercised, and so is the branching.
        assert!(optimal > 100 && infeasible > 20, "{optimal} optimal, {infeasible} infeasible");
        assert!(branched > 10, "{branched} solves branched");
    }

    #[test]
    fn its_progress_closes_in_on_the_optimum() {
        let inst = presets::scaling(7.0, 2, 1).expect("valid");
        let mut seen: Vec<Progress> = Vec::new();
        let params = SolveParams { backend: Backend::SetCover, ..SolveParams::within(60.0) };
        let sol = solve_observed(&inst, &params.check().expect("valid"), &mut |p| seen.push(*p)).expect("solves");
        // HiGHS proves 18 pairs optimal (LP bound 16.7).
        assert_eq!((sol.status.clone(), sol.objective), (Status::Optimal, 18.0));
        assert!(feasible(&inst, &sol.selected));
        assert!(seen.len() >= 2, "{seen:?}");
        for w in seen.windows(2) {
            assert!(w[1].incumbent <= w[0].incumbent && w[1].bound >= w[0].bound - 1e-9, "{w:?}");
        }
        assert!(seen.iter().all(|p| p.bound <= p.incumbent && p.bound <= sol.objective + 1e-9), "{seen:?}");
        let last = seen.last().expect("reported");
        assert_eq!((last.incumbent, last.bound, last.open), (18.0, 18.0, 0));
        assert!(seen[0].bound < 18.0 && seen[0].bound > 16.0, "the root's bound: {:?}", seen[0]);
        assert!(sol.greedy.is_none_or(|g| g >= sol.objective));
    }

    #[test]
    fn its_time_limit_holds_with_a_plan_and_its_gap() {
        // Optimal at 31 pairs (HiGHS), LP bound 29.9: a half second proves nothing.
        let inst = presets::scaling(7.0, 2, 2).expect("valid");
        let params = SolveParams { backend: Backend::SetCover, ..SolveParams::within(0.5) };
        let started = std::time::Instant::now();
        let mut last = None;
        let short = solve_observed(&inst, &params.check().expect("valid"), &mut |p| last = Some(*p)).expect("a plan");
        assert!(started.elapsed().as_secs_f64() < 0.5 + 1.0, "the limit is kept: {:?}", started.elapsed());
        let Status::Feasible { gap } = short.status else { panic!("{:?}", short.status) };
        assert!(gap > 0.0 && short.bound <= 31.0 && short.objective >= 31.0, "{short:?}");
        assert!((gap - (short.objective - short.bound.ceil()) / short.objective).abs() < 1e-9, "{short:?}");
        assert!(feasible(&inst, &short.selected));
        let last = last.expect("reported");
        assert_eq!((last.incumbent, last.bound), (short.objective, short.bound));
    }

    #[test]
    fn infeasibility_names_the_targets_the_mounts_starve() {
        // Target 1 is covered by two candidates, but both use mount group 0.
        let inst = Instance {
            targets: 2,
            covers: vec![vec![0, 1], vec![1], vec![0]],
            demand: Demand::PerTarget(vec![1, 2]),
            cost: None,
            conflicts: vec![vec![0, 1]],
        };
        for backend in [Backend::SetCover, Backend::Microlp] {
            let params = SolveParams { backend, ..SolveParams::within(5.0) };
            let sol = solve_with(&inst, &params.check().expect("valid")).expect("diagnosed");
            assert_eq!(sol.status, Status::Infeasible { uncoverable: vec![1] });
        }
        // What can be covered: target 0 alone, as target 0 of the restricted instance.
        let (core, kept) = inst.coverable().expect("valid");
        assert_eq!((core.targets, kept, core.demand.clone()), (1, vec![0], Demand::PerTarget(vec![1])));
        assert_eq!(core.covers, vec![vec![0], vec![], vec![0]]);
        assert_eq!(solve(&core, 5.0).expect("solves").objective, 1.0);
        // The control: without the group, target 1 is covered twice.
        let open = Instance { conflicts: vec![], ..inst };
        let sol = solve(&open, 5.0).expect("solves");
        assert_eq!((sol.status, sol.objective), (Status::Optimal, 2.0));
    }
}

mod bad_input {
    use super::*;

    #[test]
    fn rooms_targets_ranges_and_files() {
        assert!(Space::new(Vector3::new(0.0, 5.0, 3.0), vec![]).is_err(), "empty room");
        for (width, tilts, k) in [(0.0, 1, 1), (-5.0, 1, 1), (f64::NAN, 1, 1), (5.0, 0, 1), (5.0, 3, 1), (5.0, 1, 0)] {
            assert!(presets::scaling(width, tilts, k).is_err(), "scaling({width}, {tilts}, {k})");
        }
        let p = planner(Vector3::new(5.0, 5.0, 3.0), vec![]);
        assert!(matches!(p.targets(&[(6.0, 1.0, 0.0)]), Err(Error::OutsideRoom { .. })));
        assert!(matches!(candidates(&[], &p.rail, 1.0, 0.5, 1), Err(Error::InvertedRange { .. })));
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
        assert!(solve(&ok, f64::NAN).is_err(), "time limit");
        let negative = r#"{"targets": 1, "covers": [[0]], "demand": 1, "cost": [-1.0]}"#;
        assert!(Instance::from_json(negative).is_err(), "negative cost");
        let wrong_group = r#"{"targets": 1, "covers": [[0]], "demand": 1, "conflicts": [[0, 3]]}"#;
        assert!(Instance::from_json(wrong_group).is_err(), "conflict names a missing candidate");
        assert!(presets::room(5.0, 5.0, 3.0, 0.0).is_err(), "zero grid");
        assert!(p.targets(&[(f64::NAN, 1.0, 0.0)]).is_err(), "NaN position");
    }

    /// The error `build` gives for `p`'s rail and lenses, as text.
    fn build_error(p: &Planner) -> String {
        let targets = p.targets(&[(2.5, 2.5, 0.0)]).expect("inside");
        p.build(targets, 1).expect_err("invalid design space").to_string()
    }

    #[test]
    fn lenses_and_vergences_name_their_field() {
        let base = planner(Vector3::new(5.0, 5.0, 3.0), vec![]);
        for f in [0.0, -3.6e-3, f64::NAN, f64::INFINITY] {
            let mut p = base.clone();
            p.lenses = vec![3.6e-3, f];
            assert!(build_error(&p).contains("lenses"), "focal length {f}: {}", build_error(&p));
            assert!(p.models().is_err());
        }
        for v in [-0.1, std::f64::consts::FRAC_PI_2, 2.0, f64::NAN] {
            let mut p = base.clone();
            p.rail.vergences = vec![0.0, v];
            assert!(build_error(&p).contains("rail.vergences"), "vergence {v}: {}", build_error(&p));
        }
        let mut p = base.clone();
        p.rail.vergences.clear();
        assert!(build_error(&p).contains("rail.vergences"), "{}", build_error(&p));
        let mut p = base.clone();
        p.rail.pans = vec![0.0, f64::NAN];
        assert!(build_error(&p).contains("rail.pans"), "{}", build_error(&p));
        // A candidate whose lens the set does not have.
        let built = base.build(base.targets(&[(2.5, 2.5, 0.0)]).expect("inside"), 1).expect("builds");
        let mut c = built.candidates[0];
        c.lens = 3;
        assert!(base.model_of(&c).is_err());
        let t = built.targets[0];
        assert!(base.covers(&c, &t).is_err());
        for n in [0, MAX_DITHER + 1] {
            let p = Planner { dither: n, ..base.clone() };
            assert!(build_error(&p).contains("dither"), "{n} stages: {}", build_error(&p));
        }
        let huge = Intrinsics::new(3.6e-3, 1e-9, u32::MAX / 2, 480).expect("valid");
        let p = Planner { dither: 4, camera: CameraModel { intrinsics: huge, ..base.camera }, ..base.clone() };
        assert!(p.pair(&built.candidates[0], &p.camera).expect_err("too many pixels").to_string().contains("dither"));
        // A file from before the design space: no vergences, corners or lenses.
        let mut json = serde_json::to_value(&base).expect("serialises");
        json["rail"].as_object_mut().expect("rail").retain(|k, _| k != "vergences" && k != "corners");
        let old: Planner = serde_json::from_value(json).expect("reads");
        assert_eq!((old.rail.vergences.clone(), old.rail.corners, old.lenses.len()), (vec![0.0], false, 0));
        assert_eq!(old.dither, 1, "no dither");
    }

    #[test]
    fn a_floor_map_names_its_bad_room() {
        let floor = presets::care_home_floor().expect("valid");
        let error = |f: &Floor| f.build().expect_err("invalid floor").to_string();
        let mut f = floor.clone();
        f.rooms[1].origin = (4.0, 0.0);
        assert!(
            error(&f).contains("rooms[1] (bedroom-2).origin") && error(&f).contains("overlaps rooms[0]"),
            "{}",
            error(&f)
        );
        let mut f = floor.clone();
        f.rooms[2].origin.1 = f64::NAN;
        assert!(error(&f).contains("rooms[2] (day-room).origin"), "{}", error(&f));
        let mut f = floor.clone();
        f.rooms[4].name = "bedroom-1".into();
        assert!(error(&f).contains("rooms[4] (bedroom-1).name"), "{}", error(&f));
        let mut f = floor.clone();
        f.rooms[3].name = " ".into();
        assert!(error(&f).contains("rooms[3].name"), "{}", error(&f));
        assert!(error(&Floor { rooms: vec![] }).contains("rooms"));
        let mut f = floor.clone();
        f.rooms[0].privacy.push(Aabb::new(Point3::new(4.0, 4.0, 0.0), Point3::new(5.0, 5.0, 1.0)).expect("valid"));
        assert!(error(&f).contains("rooms[0] (bedroom-1).privacy[1]"), "{}", error(&f));
        let mut f = floor.clone();
        f.rooms[1].privacy.push(Aabb::new(Point3::origin(), Point3::new(4.5, 4.5, 3.0)).expect("valid"));
        assert!(error(&f).contains("no target outside the privacy zones"), "{}", error(&f));
        let mut f = floor.clone();
        f.rooms[1].positions.push((9.0, 1.0, 0.0));
        assert!(error(&f).contains("rooms[1] (bedroom-2).positions"), "{}", error(&f));
        let mut f = floor.clone();
        f.rooms[1].planner.accuracy = -1.0;
        assert!(error(&f).contains("rooms[1] (bedroom-2).planner"), "{}", error(&f));
        let mut f = floor.clone();
        f.rooms.iter_mut().for_each(|r| r.demand = 0);
        assert!(error(&f).contains("no room has a demand"), "{}", error(&f));
        let built = floor.build().expect("builds");
        assert!(built.split(&[built.instance.covers.len()]).is_err(), "a candidate beyond the floor");
        let join_error = |per_room: &[Vec<usize>]| built.join(per_room).expect_err("rejected").to_string();
        assert!(join_error(&[vec![]]).contains("per_room"), "{}", join_error(&[vec![]]));
        let mut beyond = vec![Vec::new(); floor.rooms.len()];
        beyond[1] = vec![built.rooms[1].as_ref().map_or(0, |b| b.candidates.len())];
        assert!(join_error(&beyond).contains("per_room[1]"), "{}", join_error(&beyond));
        let unknown = r#"{"rooms": [], "walls": []}"#;
        assert!(serde_json::from_str::<Floor>(unknown).is_err(), "an unknown field");
    }
}
