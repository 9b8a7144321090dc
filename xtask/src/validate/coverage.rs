//! Claims `coverage.*`: planning the stereo pairs of a room (Papers V and VI) — the Paper V
//! case, ILP against greedy on the 5 × 5 × 3 m room, the independent check, brute force on tiny
//! instances, presolve, the moving-camera plan along a tracked path, the design space
//! (convergent pairs, pairs across a corner, a lens set) in a room where it saves pairs and one
//! where it does not, the dither's shorter depth step, a care-home floor of rooms with
//! private rooms and a privacy zone, and our own covering solver against HiGHS's committed figures.

use anyhow::Result;
use coverage_ilp::nalgebra::{Point3, Vector3};
use coverage_ilp::presets::{Position, care_home_floor, default_room, room};
use coverage_ilp::{
    Aabb, Backend, Demand, Floor, FloorBuilt, FloorRoom, Instance, Planner, SolveConfig, SolveParams, Space, Status,
    TargetKind, brute_force, max_coverage, presolve, solve_with, verify,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde_json::json;

use super::{Check, Claim, Context, least, worst};

/// The independent check's allowance over the required accuracy: the planner's depth step
/// (iso-disparity surfaces, bisection) and the check's (a march along the ray, interpolated)
/// are one quantity found two ways.
const SLACK: f64 = 0.01;

/// The depth accuracy (m) of the dither claim: one the undithered pairs of the 5 × 5 room meet
/// only close up (14 pairs against 12 dithered; at 4 cm they find no plan within a minute, the
/// mounts' conflicts leaving none, which the solver does not prove).
const DITHER_ACCURACY: f64 = 0.05;

/// Runs every `coverage.*` claim and writes the plan views.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut claims = paper_v(ctx)?;
    claims.extend(room_cases(ctx)?);
    claims.push(brute(ctx)?);
    claims.extend(moving(ctx)?);
    claims.extend(design(ctx)?);
    claims.extend(floor(ctx)?);
    claims.push(against_highs(ctx)?);
    Ok(claims)
}

/// One extension of the design space, applied to a planner.
type Widening = fn(&mut Planner);

/// Convergent pairs: vergences of 0°, 15° and 30° (Papers I and V).
fn with_vergences(p: &mut Planner) {
    p.rail.vergences = [0.0_f64, 15.0, 30.0].map(f64::to_radians).to_vec();
}

/// Pairs across a corner (Paper VI's mixed walls).
fn with_corners(p: &mut Planner) {
    p.rail.corners = true;
}

/// A lens set of 2.8, 3.6 and 6 mm.
fn with_lenses(p: &mut Planner) {
    p.lenses = vec![2.8e-3, 3.6e-3, 6e-3];
}

/// The design space beyond parallel pairs on one wall with one lens: all three extensions.
fn widen(p: &mut Planner) {
    with_vergences(p);
    with_corners(p);
    with_lenses(p);
}

/// The same planner with the design space's extensions dropped (the control: a planner that
/// ignores them).
fn narrow(p: &Planner) -> Planner {
    let mut out = p.clone();
    out.rail.vergences = vec![0.0];
    out.rail.corners = false;
    out.lenses.clear();
    out
}

/// The proven optimum of `planner` on `positions` (NaN unless proven) with its plan, its built
/// instance, and the independent check's covered share.
fn plan_of(
    planner: &Planner,
    positions: &[Position],
    limit: f64,
) -> Result<(f64, coverage_ilp::Built, Vec<usize>, f64)> {
    let built = planner.build(planner.targets(positions)?, 1)?;
    let params = SolveParams { backend: Backend::SetCover, ..SolveParams::within(limit) }.check()?;
    let sol = solve_with(&built.instance, &params)?;
    let share = verify(planner, &built, &sol.selected, SLACK)?.share();
    let proven = if sol.status == Status::Optimal { sol.objective } else { f64::NAN };
    Ok((proven, built, sol.selected, share))
}

/// Claims `coverage.design.*`: convergent pairs, pairs across a corner and a lens set, in a
/// room where they lower the pair count (the 5 × 5 × 3 m room) and one where they do not
/// (3 × 3 × 3 m), every plan re-checked independently.
fn design(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut rows = Vec::new();
    let (mut min_share, mut min_share_control) = (1.0_f64, 1.0_f64);
    let mut gains = Vec::new();
    for (name, (base, positions)) in [("5 × 5 × 3 m", default_room()?), ("3 × 3 × 3 m", room(3.0, 3.0, 3.0, 0.5)?)]
    {
        let (base_pairs, ..) = plan_of(&base, &positions, 60.0)?;
        let mut wide = base.clone();
        widen(&mut wide);
        let mut alone = Vec::new();
        let extensions: [(&str, Widening); 3] =
            [("vergences", with_vergences), ("corners", with_corners), ("lenses", with_lenses)];
        for (what, f) in extensions {
            let mut one = base.clone();
            f(&mut one);
            alone.push(json!({"extension": what, "pairs": plan_of(&one, &positions, 60.0)?.0}));
        }
        let (wide_pairs, built, selected, share) = plan_of(&wide, &positions, 60.0)?;
        // The controls: the wide planner with its extensions ignored, and (for the room without
        // a gain) the wide planner stopped after 1 ms, before it proves its plan.
        let (ignored, ..) = plan_of(&narrow(&wide), &positions, 60.0)?;
        let (stopped, ..) = plan_of(&wide, &positions, 1e-3)?;
        let fewer: Vec<usize> = selected[..selected.len().saturating_sub(1)].to_vec();
        let share_fewer = verify(&wide, &built, &fewer, SLACK)?.share();
        let (a, b) = ctx.pick(share, share_fewer);
        min_share = least(min_share, a);
        min_share_control = least(min_share_control, b);
        let chosen = |f: &dyn Fn(&coverage_ilp::StereoCandidate) -> bool| {
            selected.iter().filter(|&&s| f(&built.candidates[s])).count()
        };
        let lenses: Vec<usize> = (0..wide.lenses.len()).map(|l| chosen(&|c| c.lens == l)).collect();
        rows.push(json!({
            "room": name, "base_pairs": base_pairs, "wide_pairs": wide_pairs, "alone": alone,
            "wide_candidates": built.instance.covers.len(), "targets": built.instance.targets,
            "chosen_convergent": chosen(&|c| c.vergence > 0.0),
            "chosen_across_corner": chosen(&|c| c.across_corner(&built.mounts)),
            "chosen_per_lens_mm": wide.lenses.iter().map(|f| f * 1e3).zip(lenses).collect::<Vec<_>>(),
            "check_share": share,
        }));
        gains.push((base_pairs - wide_pairs, base_pairs - ignored, base_pairs - stopped));
    }
    // The dither (Papers II, III): the 5 × 5 room at an accuracy its undithered pairs meet only
    // close up, planned with the thesis's two-stage dither on every pair.
    let (base, positions) = default_room()?;
    let tight = Planner { accuracy: DITHER_ACCURACY, ..base };
    let dithered = Planner { dither: 2, ..tight.clone() };
    let (plain_pairs, ..) = plan_of(&tight, &positions, 60.0)?;
    let (dither_pairs, built, selected, share) = plan_of(&dithered, &positions, 60.0)?;
    let (ignored, ..) = plan_of(&Planner { dither: 1, ..dithered.clone() }, &positions, 60.0)?;
    // The check's own control here: the dithered plan checked as if its pairs did not dither.
    let share_undithered = verify(&tight, &built, &selected, SLACK)?.share();
    let (a, b) = ctx.pick(share, share_undithered);
    min_share = least(min_share, a);
    min_share_control = least(min_share_control, b);
    let (dither_gain, dither_ignored) = ctx.pick(plain_pairs - dither_pairs, plain_pairs - ignored);
    let dither_row = json!({
        "room": "5 × 5 × 3 m", "accuracy_m": DITHER_ACCURACY, "plain_pairs": plain_pairs,
        "dithered_pairs": dither_pairs, "stages": dithered.dither, "check_share": share,
        "check_share_as_undithered": share_undithered,
    });
    let rows = json!(rows);
    let source = "issue 22: convergent and mixed-wall pairs and a lens set, chosen where they lower the pair count";
    let (gain, gain_ignored) = ctx.pick(gains[0].0, gains[0].1);
    let (same, same_stopped) = ctx.pick(gains[1].0, gains[1].2);
    Ok(vec![
        Claim::new(
            "coverage.design.fewer_pairs",
            "V, VI",
            "5 × 5 × 3 m room (faces, k = 1, 10 cm accuracy): pairs saved by the wide design space (vergences 0°, 15°, 30°; pairs across a corner; lenses 2.8, 3.6, 6 mm) over parallel pairs on one wall with the 3.6 mm lens (both optima proven by SetCover)",
            source,
            Check::AtLeast(1.0),
            gain,
        )
        .with("rooms", rows.clone())
        .control("the wide planner with its vergences, corners and lenses ignored", gain_ignored),
        Claim::new(
            "coverage.design.no_gain",
            "V, VI",
            "3 × 3 × 3 m room: the wide design space needs exactly as many pairs as the narrow one (a superset never needs more; here it needs no fewer: base − wide, both proven)",
            source,
            Check::Absolute { reference: 0.0, tolerance: 0.0 },
            same,
        )
        .control("the wide planner stopped after 1 ms, before it proves its plan", same_stopped),
        Claim::new(
            "coverage.design.dither",
            "II, III, VI",
            "5 × 5 × 3 m room at 5 cm depth accuracy: pairs saved by the two-stage dither on every pair (four image pairs, disparity quantised at p/2) over undithered pairs (both optima proven by SetCover)",
            "Paper II: dithering halves the quantisation step (methods.md §3.3)",
            Check::AtLeast(1.0),
            dither_gain,
        )
        .with("room", dither_row)
        .control("the dithered planner with its dither ignored (one stage)", dither_ignored),
        Claim::new(
            "coverage.design.independent_check",
            "V, VI",
            "Every wide-design plan (both rooms) and the dithered plan pass the independent check, whose depth step is marched along the ray on the fused pixel grid (smallest covered share)",
            "stereo-geom general pair, re-projected afresh",
            Check::Absolute { reference: 1.0, tolerance: 0.0 },
            min_share,
        )
        .with("slack", json!(SLACK))
        .control(
            "each wide plan with its last pair taken away; the dithered plan checked as if it did not dither",
            min_share_control,
        ),
    ])
}

fn options() -> SolveConfig {
    SolveConfig::default()
}

fn status_name(s: &Status) -> &'static str {
    match s {
        Status::Optimal => "optimal",
        Status::Feasible { .. } => "feasible",
        Status::Infeasible { .. } => "infeasible",
        _ => "unknown",
    }
}

/// Paper V's setting as far as it is known: a room about 8 m wide with cameras on the rail, the
/// tetrahedron at three positions.
fn paper_v_room() -> Result<(Planner, Vec<Position>)> {
    let (mut planner, _) = room(8.0, 6.0, 3.0, 1.0)?;
    planner.space = Space::new(Vector3::new(8.0, 6.0, 3.0), vec![])?;
    let positions = vec![(2.0, 3.5, 0.3), (4.0, 2.5, 0.9), (6.0, 2.0, 1.5)];
    Ok((planner, positions))
}

/// The fewest pairs that cover the tetrahedron's faces at each Paper V position (NaN unless
/// proven optimal), and the best share one pair covers (NaN unless proven), for `planner`.
fn paper_v_measure(
    ctx: &mut Context,
    planner: &Planner,
    positions: &[Position],
    plot: bool,
) -> Result<(f64, f64, Vec<serde_json::Value>)> {
    let mut per_position = Vec::new();
    let (mut worst_min, mut best_single) = (0.0_f64, 0.0_f64);
    for (k, &p) in positions.iter().enumerate() {
        let built = planner.build(planner.targets(&[p])?, 1)?;
        let sol = solve_with(&built.instance, &options())?;
        let single = max_coverage(&built.instance, 1, 60.0)?;
        let check = verify(planner, &built, &sol.selected, SLACK)?;
        worst_min = worst(worst_min, if sol.status == Status::Optimal { sol.objective } else { f64::NAN });
        best_single = worst(best_single, if single.optimal { single.share } else { f64::NAN });
        per_position.push(json!({
            "position": k, "x": p.0, "y": p.1, "heading_deg": p.2.to_degrees(),
            "pairs": sol.objective, "status": status_name(&sol.status), "lp_bound": sol.bound,
            "best_single_pair_share": single.share, "single_pair_proven": single.optimal, "check_share": check.share(),
            "selected": sol.selected.iter().map(|&s| built.candidates[s]).collect::<Vec<_>>(),
        }));
        if plot && k == 1 {
            imss_cli::plan_views::write(
                &imss_cli::plan_views::Scene {
                    planner,
                    built: &built,
                    selected: &sol.selected,
                    people: &[p],
                    caption: "Paper V room, position 2",
                },
                &ctx.plot_path("coverage-paper-v-top.svg"),
                &ctx.plot_path("coverage-paper-v-side.svg"),
            )?;
        }
    }
    Ok((worst_min, best_single, per_position))
}

fn paper_v(ctx: &mut Context) -> Result<Vec<Claim>> {
    let (planner, positions) = paper_v_room()?;
    // The controls: a depth accuracy four times stricter than the room's (no two pairs meet
    // it at every face), and the target's faces replaced by its vertices (points any pair
    // sees from any side, so one pair covers them).
    let mut strict = planner.clone();
    strict.accuracy /= 4.0;
    let mut points = planner.clone();
    points.kind = TargetKind::Vertices;
    let (real, _) = ctx.pick(&planner, &strict);
    let (worst_min, best_single, per_position) = paper_v_measure(ctx, real, &positions, true)?;
    let (strict_min, _, _) = paper_v_measure(ctx, if ctx.inject { &planner } else { &strict }, &positions, false)?;
    let (real_single, broken_single) = ctx.pick(&planner, &points);
    let best_single = if ctx.inject { paper_v_measure(ctx, real_single, &positions, false)?.1 } else { best_single };
    let (_, vertex_single, _) = paper_v_measure(ctx, broken_single, &positions, false)?;
    let two = Claim::new(
        "coverage.paper_v.two_pairs",
        "V",
        "At each of three positions of the tetrahedron two stereo pairs cover its three upward faces (proven optimal)",
        "Paper V: two pairs (four cameras) suffice",
        Check::Absolute { reference: 2.0, tolerance: 0.0 },
        worst_min,
    )
    .with("positions", json!(per_position))
    .control("the depth accuracy four times stricter than the room's", strict_min);
    let one = Claim::new(
        "coverage.paper_v.one_pair_short",
        "V",
        "No single pair covers all three faces at any position (best share by the budget ILP, proven)",
        "the faces point 120° apart; ILP with budget 1",
        Check::AtMost(2.0 / 3.0 + 1e-9),
        best_single,
    )
    .control("the target's faces replaced by its vertices (points seen from any side)", vertex_single);
    Ok(vec![two, one])
}

/// A default-room variant on which ILP and greedy are compared.
struct Case {
    name: &'static str,
    planner: Planner,
    positions: Vec<Position>,
}

/// The variants: the default room, looser and stricter accuracy, wider baselines, vertex
/// targets, and a bed in a corner.
fn cases() -> Result<Vec<Case>> {
    let (base, positions) = default_room()?;
    let with = |name, f: &dyn Fn(&mut Planner)| {
        let mut planner = base.clone();
        f(&mut planner);
        Case { name, planner, positions: positions.clone() }
    };
    let mut out = vec![
        with("faces", &|_| {}),
        with("faces, 15 cm accuracy", &|p| p.accuracy = 0.15),
        with("faces, baselines 0.5–1.5 m", &|p| p.b_max = 1.5),
        with("faces, 6 cm accuracy", &|p| p.accuracy = 0.06),
        with("vertices", &|p| p.kind = TargetKind::Vertices),
    ];
    let bed = Aabb::new(Point3::new(0.0, 3.9, 0.0), Point3::new(2.0, 5.0, 0.6))?;
    let space = Space::new(Vector3::new(5.0, 5.0, 3.0), vec![bed])?;
    let mut furnished = with("faces, a bed in a corner", &|_| {});
    furnished.planner.space = space;
    furnished.positions.retain(|p| !(p.0 < 2.4 && p.1 > 3.5));
    out.push(furnished);
    Ok(out)
}

fn room_cases(ctx: &mut Context) -> Result<Vec<Claim>> {
    // ILP against greedy: the ILP starts cold (no greedy warm start or bound), so that "not
    // worse" is not true by construction; an unproven optimum is NaN and fails.
    let cold = SolveParams { warm_start: false, ..*options() }.check()?;
    let (mut not_worse, mut not_worse_control) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let (mut better, mut better_control, mut stuck) = (0usize, 0usize, 0usize);
    let (mut min_share, mut min_share_control, mut presolve_diff, mut presolve_control) =
        (1.0_f64, 1.0_f64, 0.0_f64, 0.0_f64);
    let mut rows = Vec::new();
    for Case { name, planner, positions } in cases()? {
        let built = planner.build(planner.targets(&positions)?, 1)?;
        let sol = solve_with(&built.instance, &options())?;
        let ilp = solve_with(&built.instance, &cold)?;
        // The control of "not worse": the same ILP stopped after a millisecond, before it can
        // prove anything (or find a plan: the solver's error is an unproven plan too).
        let stopped = solve_with(&built.instance, &SolveParams { time_limit: 1e-3, ..*cold }.check()?).ok();
        let proven = |s: Option<&coverage_ilp::Solution>| {
            s.filter(|s| s.status == Status::Optimal).map_or(f64::NAN, |s| s.objective)
        };
        let greedy_plan = coverage_ilp::greedy(&built.instance);
        let greedy = greedy_plan.as_ref().map(|g| g.len() as f64);
        let (real, broken) = ctx.pick(proven(Some(&ilp)), proven(stopped.as_ref()));
        // Greedy stuck on the mount conflicts is no ILP win: only finite greedy plans count.
        if let Some(g) = greedy {
            not_worse = worst(not_worse, real - g);
            not_worse_control = worst(not_worse_control, broken - g);
            // The control of "better": the ILP replaced by greedy's own plan (a solver that
            // returns its warm start), which is never fewer pairs than itself.
            let (win, win_control) = ctx.pick(real < g, false);
            better += usize::from(win);
            better_control += usize::from(win_control);
        } else {
            stuck += 1;
        }
        let check = verify(&planner, &built, &sol.selected, SLACK)?;
        // The control of the independent check: the plan with its last pair taken away.
        let fewer: Vec<usize> = sol.selected[..sol.selected.len().saturating_sub(1)].to_vec();
        let check_fewer = verify(&planner, &built, &fewer, SLACK)?;
        let (a, b) = ctx.pick(check.share(), check_fewer.share());
        min_share = least(min_share, a);
        min_share_control = least(min_share_control, b);
        let reduced = presolve(&built.instance)?;
        let plain = solve_with(&built.instance, &SolveParams { presolve: false, ..*options() }.check()?)?;
        // The control of presolve: a reduction that wrongly drops every candidate covering
        // target 0 (the instance becomes infeasible: NaN).
        let mut dropped = built.instance.clone();
        for c in &mut dropped.covers {
            if c.contains(&0) {
                c.clear();
            }
        }
        let wrong = solve_with(&dropped, &SolveParams { presolve: false, ..*options() }.check()?)?;
        let (a, b) = ctx.pick(plain.objective, wrong.objective);
        presolve_diff = worst(presolve_diff, (a - sol.objective).abs());
        presolve_control = worst(presolve_control, (b - sol.objective).abs());
        rows.push(json!({
            "case": name, "candidates": built.instance.covers.len(), "targets": built.instance.targets,
            "presolved_candidates": reduced.instance.covers.len(), "presolved_targets": reduced.instance.targets,
            "ilp": sol.objective, "ilp_cold": ilp.objective, "ilp_cold_status": status_name(&ilp.status),
            "greedy": greedy, "lp_bound": sol.bound, "status": status_name(&sol.status),
            "without_presolve": plain.objective, "check_share": check.share(),
        }));
        if name == "faces, a bed in a corner" {
            imss_cli::plan_views::write(
                &imss_cli::plan_views::Scene {
                    planner: &planner,
                    built: &built,
                    selected: &sol.selected,
                    people: &[(2.5, 2.5, 0.0)],
                    caption: "5 × 5 × 3 m room with a bed",
                },
                &ctx.plot_path("coverage-room-top.svg"),
                &ctx.plot_path("coverage-room-side.svg"),
            )?;
        }
    }
    let rows = json!(rows);
    Ok(vec![
        Claim::new(
            "coverage.room.ilp_not_worse",
            "V",
            "5 × 5 × 3 m room, six variants: the proven ILP optimum, solved cold (no greedy warm start), never needs more pairs than greedy (max ILP − greedy over the variants where greedy finds a plan)",
            "ILP optimality",
            Check::AtMost(0.0),
            not_worse,
        )
        .with("cases", rows.clone())
        .with("greedy_stuck", json!(stuck))
        .control("the cold ILP stopped after 1 ms, before it proves its plan", not_worse_control),
        Claim::new(
            "coverage.room.ilp_better",
            "V",
            "The ILP needs strictly fewer pairs than a greedy plan on at least one variant (count; variants where greedy is stuck do not count)",
            "Paper V: greedy enumerates, the ILP minimises",
            Check::AtLeast(1.0),
            better as f64,
        )
        .control("the ILP replaced by greedy's own plan (a solver that returns its warm start)", better_control as f64),
        Claim::new(
            "coverage.room.independent_check",
            "V",
            "Every plan passes the independent re-projection check (smallest covered share)",
            "stereo-geom general pair, re-projected afresh",
            Check::Absolute { reference: 1.0, tolerance: 0.0 },
            min_share,
        )
        .with("slack", json!(SLACK))
        .control("each plan with its last pair taken away", min_share_control),
        Claim::new(
            "coverage.room.presolve",
            "closed form",
            "Presolve (dominated candidates and targets) leaves the optimum unchanged (max |difference|)",
            "dominance arguments",
            Check::AtMost(0.0),
            presolve_diff,
        )
        .control("a reduction that wrongly drops every candidate covering target 0", presolve_control),
    ])
}

/// Brute force against the ILP: random tiny instances with mount conflicts, and single-position
/// sub-instances of the Paper V room cut to their 18 best candidates.
fn brute(ctx: &mut Context) -> Result<Claim> {
    let mut rng = ChaCha12Rng::seed_from_u64(ctx.seed_for("coverage.brute_force"));
    let mut instances = Vec::new();
    for _ in 0..ctx.size(60, 20) {
        let (n, m) = (rng.random_range(6..=16), rng.random_range(4..=12));
        let covers: Vec<Vec<u32>> = (0..n).map(|_| (0..m as u32).filter(|_| rng.random_bool(0.3)).collect()).collect();
        let conflicts: Vec<Vec<u32>> =
            (0..n as u32 / 3).map(|g| vec![3 * g, 3 * g + 1]).filter(|g| g[1] < n as u32).collect();
        let demand = if rng.random_bool(0.3) { Demand::Uniform(2) } else { Demand::Uniform(1) };
        let cost = rng.random_bool(0.5).then(|| (0..n).map(|_| rng.random_range(1..=3) as f64).collect());
        instances.push(Instance { targets: m, covers, demand, cost, conflicts });
    }
    let (planner, positions) = paper_v_room()?;
    for p in positions {
        let built = planner.build(planner.targets(&[p])?, 1)?;
        let mut order: Vec<usize> = (0..built.instance.covers.len()).collect();
        order.sort_by_key(|&s| std::cmp::Reverse(built.instance.covers[s].len()));
        order.truncate(18);
        let keep: std::collections::HashMap<usize, u32> =
            order.iter().enumerate().map(|(i, &s)| (s, i as u32)).collect();
        let conflicts = built
            .instance
            .conflicts
            .iter()
            .map(|g| g.iter().filter_map(|s| keep.get(&(*s as usize)).copied()).collect::<Vec<_>>())
            .filter(|g| g.len() > 1)
            .collect();
        let covers = order.iter().map(|&s| built.instance.covers[s].clone()).collect();
        instances.push(Instance {
            targets: built.instance.targets,
            covers,
            demand: Demand::Uniform(1),
            cost: None,
            conflicts,
        });
    }
    let (mut disagree, mut disagree_control, mut feasible) = (0usize, 0usize, 0usize);
    for inst in &instances {
        let exact = brute_force(inst)?;
        // The control: the ILP solved with the mount conflicts dropped.
        let unconstrained = Instance { conflicts: Vec::new(), ..inst.clone() };
        let (real, broken) = ctx.pick(inst, &unconstrained);
        let agrees = |i: &Instance| -> Result<bool> {
            let ilp = solve_with(i, &options())?;
            Ok(match (&ilp.status, &exact) {
                (Status::Optimal, Some((c, _))) => (ilp.objective - c).abs() < 1e-9,
                (Status::Infeasible { .. }, None) => true,
                _ => false,
            })
        };
        feasible += usize::from(exact.is_some());
        disagree += usize::from(!agrees(real)?);
        disagree_control += usize::from(!agrees(broken)?);
    }
    Ok(Claim::new(
        "coverage.brute_force",
        "closed form",
        "On tiny instances (random, with conflicts, costs and k = 2; and cut-down room instances) the ILP optimum equals exhaustive search (disagreements)",
        "enumeration of every subset",
        Check::AtMost(0.0),
        disagree as f64,
    )
    .samples(instances.len())
    .with("feasible", json!(feasible))
    .control("the ILP solved with the mount conflicts dropped", disagree_control as f64))
}

/// A person walking a circle of radius 1.2 m about the centre of the default room, facing along
/// the path, sampled at `n` steps.
fn circle(n: usize) -> Vec<Vec<Position>> {
    (0..n)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            vec![(2.5 + 1.2 * a.cos(), 2.5 + 1.2 * a.sin(), a + std::f64::consts::FRAC_PI_2)]
        })
        .collect()
}

fn moving(ctx: &mut Context) -> Result<Vec<Claim>> {
    let (planner, _) = default_room()?;
    let path = circle(ctx.size(24, 12));
    let plan = planner.plan_moving(&path, 1, &options())?;
    let (mut min_share, mut lagging) = (1.0_f64, 1.0_f64);
    let (mut replan, mut naive) = (0.0, 0.0);
    for (before, step) in plan.steps.iter().zip(plan.steps.iter().skip(1)) {
        let check = verify(&planner, &step.built, &step.pairs, SLACK)?;
        min_share = least(min_share, check.share());
        // The coverage control: each step's targets checked against the previous step's plan
        // (pairs that lag one step behind the person).
        lagging = least(lagging, verify(&planner, &step.built, &before.pairs, SLACK)?.share());
        // From the same arrangement: move to a fewest-pairs plan of this step, pairs assigned optimally.
        let optimum = solve_with(&step.built.instance, &options())?.selected;
        replan += planner.replan_movement(&step.built, &before.pairs, &optimum).unwrap_or(f64::NAN);
        // The travel control: the same moves with the pairs assigned in index order.
        naive += before
            .pairs
            .iter()
            .zip(&optimum)
            .map(|(&a, &b)| planner.replan_movement(&step.built, &[a], &[b]).unwrap_or(f64::NAN))
            .sum::<f64>();
    }
    min_share = least(min_share, verify(&planner, &plan.steps[0].built, &plan.steps[0].pairs, SLACK)?.share());
    let (min_share, lagging) = ctx.pick(min_share, lagging);
    let everyone: Vec<Position> = path.iter().flatten().copied().collect();
    let fixed_built = planner.build(planner.targets(&everyone)?, 1)?;
    let fixed = solve_with(&fixed_built.instance, &options())?;
    // The fewer-pairs control: the fixed plan made for the first step's position only.
    let first_only = solve_with(&plan.steps[0].built.instance, &options())?;
    let (fixed_pairs, first_pairs) = ctx.pick(fixed.objective, first_only.objective);
    let (moved, moved_naive) = ctx.pick(plan.movement, naive);
    let first = &plan.steps[0];
    imss_cli::plan_views::write(
        &imss_cli::plan_views::Scene {
            planner: &planner,
            built: &first.built,
            selected: &first.pairs,
            people: &path[0],
            caption: "moving plan, first step",
        },
        &ctx.plot_path("coverage-moving-top.svg"),
        &ctx.plot_path("coverage-moving-side.svg"),
    )?;
    let details = json!({
        "steps": plan.steps.len(), "pairs": plan.pairs(), "movement_m": plan.movement,
        "replan_movement_m": replan, "fixed_plan_pairs": fixed.objective,
        "per_step_movement_m": plan.steps.iter().map(|s| s.movement).collect::<Vec<_>>(),
    });
    Ok(vec![
        Claim::new(
            "coverage.moving.coverage",
            "V",
            "Moving pairs following a person on a circular path cover every face at every step (smallest share, independent check)",
            "Paper V: the pairs move along the rail as the person moves",
            Check::Absolute { reference: 1.0, tolerance: 0.0 },
            min_share,
        )
        .samples(plan.steps.len())
        .with("plan", details)
        .control("each step's targets checked against the previous step's plan (pairs one step behind)", lagging),
        Claim::new(
            "coverage.moving.fewer_pairs",
            "V",
            "The moving plan needs fewer pairs than a fixed plan covering the whole path (fixed − moving)",
            "a fixed plan must cover every step at once",
            Check::AtLeast(1.0),
            fixed_pairs - plan.pairs() as f64,
        )
        .control("the fixed plan made for the first step's position only", first_pairs - plan.pairs() as f64),
        Claim::new(
            "coverage.moving.less_travel",
            "V",
            "Minimising movement travels no farther than moving, from the same arrangement, to each step's fewest-pairs plan (moving − re-plan, m)",
            "the fewest-pairs plan is one arrangement the movement ILP considers",
            Check::AtMost(1e-9),
            moved - replan,
        )
        .control("the moves with the pairs assigned to the new plan in index order", moved_naive - replan),
    ])
}

/// The instances of the family that [`against_highs`] claims in quick runs: those HiGHS proved
/// optimal within this many seconds (its committed figures). Full runs claim every instance
/// HiGHS proved optimal, and report the rest.
const EASY_FOR_HIGHS: f64 = 5.0;
/// The limit of our own solver per instance (s).
const OWN_LIMIT: f64 = 60.0;

/// Our own covering solver (`Backend::SetCover`) on the scaling family against HiGHS's committed
/// figures (`xtask/peers/highs_cover.py`): the same proven optimum, the times side by side.
fn against_highs(ctx: &mut Context) -> Result<Claim> {
    let highs = crate::peers::coverage::recorded()?;
    let (mut disagree, mut disagree_control, mut claimed) = (0usize, 0usize, 0usize);
    let mut rows = Vec::new();
    for ((width, tilts, k), run) in crate::peers::coverage::family().into_iter().zip(&highs.instances) {
        let easy = run.optimal() && (run.seconds <= EASY_FOR_HIGHS || !ctx.quick);
        if !easy && ctx.quick {
            continue;
        }
        let inst = coverage_ilp::presets::scaling(width, tilts, k)?;
        let solve = |backend: Backend, limit: f64| -> Result<(coverage_ilp::Solution, f64)> {
            let params = SolveParams { backend, ..SolveParams::within(limit) }.check()?;
            let started = std::time::Instant::now();
            let sol = solve_with(&inst, &params)?;
            Ok((sol, started.elapsed().as_secs_f64()))
        };
        // The control: the solver stopped after a millisecond, before it proves its plan.
        let ((own, own_seconds), (stopped, _)) = {
            let real = solve(Backend::SetCover, OWN_LIMIT)?;
            let broken = solve(Backend::SetCover, 1e-3)?;
            ctx.pick(real, broken)
        };
        let (micro, micro_seconds) = solve(Backend::Microlp, OWN_LIMIT)?;
        let agrees =
            |s: &coverage_ilp::Solution| s.status == Status::Optimal && (s.objective - run.objective).abs() < 1e-6;
        if easy {
            claimed += 1;
            disagree += usize::from(!agrees(&own));
            disagree_control += usize::from(!agrees(&stopped));
        }
        rows.push(json!({
            "instance": run.name, "claimed": easy, "candidates": inst.covers.len(), "targets": inst.targets,
            "highs": {"status": run.status, "objective": run.objective, "bound": run.bound, "seconds": run.seconds},
            "set_cover": {"status": status_name(&own.status), "objective": own.objective, "bound": own.bound, "seconds": own_seconds},
            "microlp": {"status": status_name(&micro.status), "objective": micro.objective, "bound": micro.bound, "seconds": micro_seconds},
        }));
    }
    Ok(Claim::new(
        "coverage.solver.highs",
        "V",
        "Our own covering solver (Lagrangian bounds at the root, LP bounds and reliability branching at the nodes) proves the same optimum as HiGHS on the scaling family's instances (rooms of 5, 7, 10 and 14 m, one or two tilts, k = 1 or 2) that HiGHS proves: in quick runs those it proves within 5 s, in full runs all it proves within 120 s (disagreements: not proven within 60 s, or another cost). The two it does not prove (10 m and 14 m, two tilts, k = 2) are solved and reported in full runs, with each solver's status, bound and time",
        "HiGHS (highspy), xtask/peers/figures/highs_cover.json",
        Check::AtMost(0.0),
        disagree as f64,
    )
    .samples(claimed)
    .with("highs", json!(highs.highs))
    .with("instances", json!(rows))
    .with("limit_s", json!(OWN_LIMIT))
    .control("the solver stopped after 1 ms, before it proves its plan", disagree_control as f64))
}

/// Claims `coverage.floor.*`: the care-home floor ([`care_home_floor`]) planned as one
/// instance, every room's demand met by the independent check, no camera looking into a
/// privacy zone, and the floor's plot.
fn floor(ctx: &mut Context) -> Result<Vec<Claim>> {
    let floor = care_home_floor()?;
    let plan = |f: &Floor| -> Result<(FloorBuilt, coverage_ilp::Solution)> {
        let built = f.build()?;
        let params = SolveParams { backend: Backend::SetCover, ..SolveParams::within(120.0) }.check()?;
        let sol = f.solve(&built, &params)?;
        Ok((built, sol))
    };
    let start = std::time::Instant::now();
    let (built, sol) = plan(&floor)?;
    let seconds = start.elapsed().as_secs_f64();
    let check = floor.verify(&built, &sol.selected, SLACK)?;
    // The controls: each room's plan without its last pair; the floor planned with its privacy
    // zones dropped, checked against them.
    let per_room = built.split(&sol.selected)?;
    let fewer: Vec<Vec<usize>> =
        per_room.iter().map(|chosen| chosen.split_last().map_or_else(Vec::new, |(_, kept)| kept.to_vec())).collect();
    let fewer = built.join(&fewer)?;
    let share_fewer = floor.verify(&built, &fewer, SLACK)?.share();
    // The control: the floor planned with its privacy zones ignored, checked against them.
    let open = Floor { rooms: floor.rooms.iter().map(|r| FloorRoom { privacy: Vec::new(), ..r.clone() }).collect() };
    let (open_built, open_sol) = plan(&open)?;
    let open_peeking = floor.peeking(&open_built, &open_sol.selected)?;
    let rows: Vec<_> = floor
        .rooms
        .iter()
        .zip(&per_room)
        .zip(&check.rooms)
        .map(|((r, chosen), c)| {
            json!({
                "room": r.name, "origin": r.origin, "size": [r.planner.space.room.hi().x, r.planner.space.room.hi().y],
                "demand": r.demand, "privacy_zones": r.privacy.len(), "pairs": chosen.len(),
                "check_share": c.as_ref().map(coverage_ilp::CheckReport::share),
            })
        })
        .collect();
    imss_cli::plan_views::write_floor(
        &floor,
        &built,
        &sol.selected,
        "Care-home floor",
        &ctx.plot_path("coverage-floor-top.svg"),
    )?;
    let (share, share_control) = ctx.pick(check.share(), share_fewer);
    let (peeking, peeking_control) = ctx.pick(check.peeking as f64, open_peeking as f64);
    let details = json!({
        "rooms": rows, "pairs": sol.objective, "status": status_name(&sol.status), "bound": sol.bound,
        "candidates": built.instance.covers.len(), "targets": built.instance.targets,
        "seconds_build_and_solve": seconds,
    });
    let privacy = json!({
        "offered_cameras": 2 * built.instance.covers.len(),
        "zones_ignored": {"offered_cameras": 2 * open_built.instance.covers.len(), "pairs": open_sol.objective},
    });
    Ok(vec![
        Claim::new(
            "coverage.floor.demand_met",
            "V, VI",
            "A 14 × 14 m care-home floor (5 bedrooms, a day room, a corridor, 5 private bathrooms of demand 0, a screened wash corner) planned as one instance: every room's demand met, checked room by room by re-projection (smallest covered share)",
            "issue 22: the care-home floor, every room's demand met",
            Check::Absolute { reference: 1.0, tolerance: 0.0 },
            share,
        )
        .with("floor", details)
        .control("each room's plan with its last pair taken away", share_control),
        Claim::new(
            "coverage.floor.privacy",
            "V, VI",
            "No camera of the floor plan sees into a privacy zone (cameras tested on a 1 cm grid of the zone's faces; the planner tests the zone grown by 2.5 cm on a 2.5 cm grid)",
            "issue 22: none in a privacy zone",
            Check::Absolute { reference: 0.0, tolerance: 0.0 },
            peeking,
        )
        .with("privacy", privacy)
        .control("the floor planned with its privacy zones ignored, checked against them", peeking_control),
    ])
}
