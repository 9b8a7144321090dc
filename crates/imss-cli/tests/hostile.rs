//! Hostile input, every command: each case runs the `xtask` binary on a malformed or extreme
//! input and expects either an error (exit status 2) whose message names the field, or a
//! documented result, within seconds; no case may panic (exit status 101), hang, or touch a
//! file it was not asked to write.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// What a case must give.
enum Expect {
    /// Exit status 2 and every one of these in the error message.
    Error(&'static [&'static str]),
    /// Success, and every one of these in what it printed.
    Prints(&'static [&'static str]),
}

struct Case {
    name: String,
    args: Vec<String>,
    expect: Expect,
    /// The longest the case may take.
    within: Duration,
}

fn case(name: &str, args: &[&str], expect: Expect) -> Case {
    Case { name: name.to_owned(), args: args.iter().map(|s| (*s).to_owned()).collect(), expect, within: SECONDS }
}

const SECONDS: Duration = Duration::from_secs(30);

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imss-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

fn path(p: &Path) -> String {
    p.display().to_string()
}

/// Runs every case, and fails listing each that did not behave.
fn run(cases: Vec<Case>, dir: &Path) {
    let exe = env!("CARGO_BIN_EXE_imss");
    let mut failures = Vec::new();
    let count = cases.len();
    for c in cases {
        let start = Instant::now();
        let mut child = Command::new(exe)
            .args(&c.args)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawns");
        let (mut out, mut err) = (child.stdout.take().expect("stdout"), child.stderr.take().expect("stderr"));
        let reader = std::thread::spawn(move || {
            let (mut o, mut e) = (String::new(), String::new());
            let _ = out.read_to_string(&mut o);
            let _ = err.read_to_string(&mut e);
            (o, e)
        });
        let status = loop {
            if let Some(s) = child.try_wait().expect("waits") {
                break Some(s);
            }
            if start.elapsed() > c.within {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let (stdout, stderr) = reader.join().expect("reads");
        let Some(status) = status else {
            failures.push(format!("{}: still running after {:?}", c.name, c.within));
            continue;
        };
        let code = status.code();
        let ok = match &c.expect {
            Expect::Error(words) => code == Some(2) && words.iter().all(|w| stderr.contains(w)),
            Expect::Prints(words) => code == Some(0) && words.iter().all(|w| stdout.contains(w)),
        };
        if !ok {
            failures.push(format!(
                "{}: exit {code:?} after {:.1} s\n  stdout: {}\n  stderr: {}",
                c.name,
                start.elapsed().as_secs_f64(),
                stdout.trim().lines().last().unwrap_or(""),
                stderr.trim()
            ));
        }
    }
    eprintln!("{count} cases");
    assert!(failures.is_empty(), "{} of {count} cases misbehaved:\n{}", failures.len(), failures.join("\n"));
}

/// Writes `value` with `edit` applied, as JSON, to `dir/name`.
fn variant(dir: &Path, name: &str, base: &Value, edit: impl FnOnce(&mut Value)) -> String {
    let mut v = base.clone();
    edit(&mut v);
    let name: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' { c } else { '-' }).collect();
    let file = dir.join(name);
    std::fs::write(&file, serde_json::to_string(&v).expect("serialises")).expect("writes");
    path(&file)
}

#[test]
fn track_rejects_bad_scenarios_by_their_field() {
    let dir = scratch("track");
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vo-ma-2d-short.json");
    let base: Value = serde_json::from_str(&std::fs::read_to_string(&source).expect("reads")).expect("json");
    let out = path(&dir.join("tracks.json"));
    let mut cases = Vec::new();
    let mut bad = |name: &str, edit: &dyn Fn(&mut Value), words: &'static [&'static str]| {
        let file = variant(&dir, &format!("{name}.json"), &base, edit);
        cases.push(case(name, &["track", "--scenario", &file, "--out", &out], Expect::Error(words)));
    };
    bad("ospa order 160", &|v| v["model"]["ospa"]["p"] = json!(160.0), &["model.ospa.p"]);
    bad("ospa cut-off 1e308", &|v| v["model"]["ospa"]["c"] = json!(1e308), &["model.ospa.c", "1e308"]);
    bad("no position entries", &|v| v["model"]["ospa"]["position_idx"] = json!([]), &["model.ospa.position_idx"]);
    bad("position entry twice", &|v| v["model"]["ospa"]["position_idx"] = json!([0, 0]), &["position_idx[1]"]);
    bad(
        "misspelt gate",
        &|v| {
            let f = v["model"]["filter"].as_object_mut().expect("object");
            let g = f.remove("gate_sq_mahalanobis").expect("gate");
            f.insert("gate_sq_mahalanobs".into(), g);
        },
        &["unknown field `gate_sq_mahalanobs`"],
    );
    bad(
        "misspelt ospa",
        &|v| {
            let m = v["model"].as_object_mut().expect("object");
            let o = m.remove("ospa").expect("ospa");
            m.insert("opsa".into(), o);
        },
        &["unknown field `opsa`"],
    );
    bad("indefinite birth covariance", &|v| v["model"]["birth"][2]["P"][0][0] = json!(-1.0), &["model.birth[2].P"]);
    bad("no components", &|v| v["model"]["filter"]["max_components"] = json!(0), &["model.filter.max_components"]);
    bad("prune above 1", &|v| v["model"]["filter"]["prune"] = json!(2.0), &["model.filter.prune"]);
    bad(
        "short measurement",
        &|v| v["steps"][10]["measurements"][0]["z"] = json!([1.0]),
        &["steps[10].measurements[0].z"],
    );
    bad("singular R", &|v| v["model"]["R"] = json!([[0.0, 0.0], [0.0, 0.0]]), &["model.R"]);
    bad("unsupported dimensions", &|v| v["model"]["dim_x"] = json!(5), &["model.dim_x"]);
    bad("detection probability 1.5", &|v| v["model"]["p_d"] = json!(1.5), &["model.p_d"]);
    bad("time backwards", &|v| v["steps"][3]["t"] = json!(0.0), &["steps[3].t"]);
    bad("a number as text", &|v| v["model"]["dt"] = json!("1"), &["model.dt"]);
    bad("empty clutter region", &|v| v["model"]["clutter_region"][0] = json!([5.0, 5.0]), &["model.clutter_region[0]"]);
    let truncated = dir.join("truncated.json");
    std::fs::write(&truncated, "{\"model\": {\"dim_x\": 4,").expect("writes");
    cases.push(case(
        "truncated file",
        &["track", "--scenario", &path(&truncated), "--out", &out],
        Expect::Error(&["truncated.json", "EOF"]),
    ));
    cases.push(case(
        "missing file",
        &["track", "--scenario", &path(&dir.join("nowhere.json")), "--out", &out],
        Expect::Error(&["reading", "nowhere.json"]),
    ));
    cases.push(case(
        "output is a folder",
        &["track", "--scenario", &path(&source), "--out", &path(&dir)],
        Expect::Error(&["writing"]),
    ));
    cases.push(case(
        "the Vo–Ma file (its first 12 scans)",
        &["track", "--scenario", &path(&source), "--out", &out],
        Expect::Prints(&["12 scans"]),
    ));
    run(cases, &dir);
}

#[test]
fn track_reads_motchallenge_files_and_names_the_bad_line() {
    let dir = scratch("track-mot");
    let seq = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../xtask/data/mot-people");
    let (det, gt) = (path(&seq.join("det.txt")), path(&seq.join("gt.txt")));
    let out = path(&dir.join("tracks.json"));
    let good = "1,-1,100,300,80,200,0.9,-1,-1,-1\n2,-1,104,300,80,200,0.8,-1,-1,-1\n";
    let mut cases = Vec::new();
    let file = |name: &str, text: &str| {
        let f = dir.join(name);
        std::fs::write(&f, text).expect("writes");
        path(&f)
    };
    let bad_lines: [(&str, String, &'static [&'static str]); 7] = [
        ("too few fields", format!("{good}3,-1,100,300,80\n"), &["line 3", "5 fields"]),
        ("a word for a number", format!("{good}3,-1,left,300,80,200,0.9\n"), &["line 3", "bb_left", "`left`"]),
        ("NaN width", format!("{good}3,-1,100,300,NaN,200,0.9\n"), &["line 3", "bb_width is not finite"]),
        ("infinite height", format!("3,-1,100,300,80,inf,0.9\n{good}"), &["line 1", "bb_height is not finite"]),
        ("negative size", format!("{good}3,-1,100,300,-80,200,0.9\n"), &["line 3", "negative size"]),
        ("frame 0", format!("0,-1,100,300,80,200,0.9\n{good}"), &["line 1", "frame"]),
        ("fractional frame", format!("{good}2.5,-1,100,300,80,200,0.9\n"), &["line 3", "frame `2.5`"]),
    ];
    for (name, text, words) in bad_lines {
        let f = file(&format!("{}.txt", name.replace(' ', "-")), &text);
        cases.push(case(name, &["track", "--mot-det", &f, "--out", &out], Expect::Error(words)));
    }
    let empty = file("empty.txt", "");
    cases.push(case(
        "no detections",
        &["track", "--mot-det", &empty, "--out", &out],
        Expect::Error(&["no detections"]),
    ));
    let shuffled = file(
        "shuffled.txt",
        "7,-1,120,300,80,200,0.9\r\n\r\n1,-1,100,300,80,200,0.9\r\n3, -1, 108, 300, 80, 200, 0.9\r\n",
    );
    cases.push(case(
        "frames out of order and missing, CRLF, spaces",
        &["track", "--mot-det", &shuffled, "--out", &out],
        Expect::Prints(&["7 frames, 3 detections"]),
    ));
    let twice = file("gt-twice.txt", "1,1,100,300,80,200,1,1,1\n2,1,104,300,80,200,1,1,1\n2,1,300,300,80,200,1,1,1\n");
    cases.push(case(
        "ground truth with one id twice in a frame",
        &["track", "--mot-det", &file("det2.txt", good), "--mot-gt", &twice, "--out", &out],
        Expect::Error(&["frame 2 has one id twice"]),
    ));
    let unknown = file("model-unknown.json", r#"{"frame_rate": 25, "sigma_zz": 3}"#);
    cases.push(case(
        "a misspelt model field",
        &["track", "--mot-det", &det, "--model", &unknown, "--out", &out],
        Expect::Error(&["unknown field `sigma_zz`"]),
    ));
    let zero_rate = file("model-rate.json", r#"{"frame_rate": 0}"#);
    cases.push(case(
        "frame rate 0",
        &["track", "--mot-det", &det, "--model", &zero_rate, "--out", &out],
        Expect::Error(&["frame_rate"]),
    ));
    cases.push(case(
        "ground truth without detections",
        &["track", "--mot-gt", &gt, "--out", &out],
        Expect::Error(&["--mot-det"]),
    ));
    cases.push(case(
        "a scenario and detections at once",
        &["track", "--scenario", &gt, "--mot-det", &det, "--out", &out],
        Expect::Error(&["cannot be used with"]),
    ));
    let res = path(&dir.join("res.txt"));
    cases.push(case(
        "the committed sequence, scored",
        &["track", "--mot-det", &det, "--mot-gt", &gt, "--out", &out, "--mot-out", &res],
        Expect::Prints(&["300 frames", "MOTA", "IDF1", "HOTA", "OSPA"]),
    ));
    cases.push(case(
        "the box centres",
        &["track", "--mot-det", &det, "--point", "centre", "--out", &out],
        Expect::Prints(&["300 frames"]),
    ));
    run(cases, &dir);
    // The results file reads back as MOTChallenge rows, one id per track.
    let rows = gmphd::read_mot(&std::fs::read_to_string(dir.join("res.txt")).expect("written")).expect("MOT rows");
    assert!(rows.len() > 1000 && rows.iter().all(|r| r.id >= 1), "{} rows", rows.len());
}

/// A user's files in `dir`: a folder holding `thesis.tex`, and the file `name`.
fn user_files(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).expect("folder");
    std::fs::write(mine.join("thesis.tex"), "mine").expect("writes");
    let file = dir.join(name);
    std::fs::write(&file, "mine").expect("writes");
    (mine, file)
}

/// The files of [`user_files`] as they were, and no staging folder left in `dir`.
fn assert_kept(dir: &Path, mine: &Path, file: &Path) {
    assert_eq!(std::fs::read_to_string(mine.join("thesis.tex")).expect("kept"), "mine");
    assert_eq!(std::fs::read_to_string(file).expect("kept"), "mine");
    let staged = std::fs::read_dir(dir)
        .expect("lists")
        .filter_map(Result::ok)
        .any(|e| e.file_name().to_string_lossy().contains("staging"));
    assert!(!staged, "no staging folder left");
}

/// A covering instance of `targets` random targets and `candidates` candidates covering about
/// 1 % each, every target covered (seeded).
fn big_instance(targets: usize, candidates: usize) -> Value {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut covers: Vec<Vec<u32>> = (0..candidates)
        .map(|_| {
            let mut c: Vec<u32> = (0..targets / 100).map(|_| (next() % targets as u64) as u32).collect();
            c.sort_unstable();
            c.dedup();
            c
        })
        .collect();
    for t in 0..targets as u32 {
        if !covers.iter().any(|c| c.binary_search(&t).is_ok()) {
            let s = t as usize % candidates;
            let at = covers[s].binary_search(&t).unwrap_err();
            covers[s].insert(at, t);
        }
    }
    json!({"targets": targets, "covers": covers, "demand": 1})
}

#[test]
fn plan_rejects_bad_instances_and_keeps_its_time_limit() {
    let dir = scratch("plan");
    let base = json!({"targets": 3, "covers": [[0, 1], [1, 2], [2]], "demand": 1});
    let mut cases = Vec::new();
    let mut bad = |name: &str, edit: &dyn Fn(&mut Value), words: &'static [&'static str]| {
        let file = variant(&dir, &format!("{name}.json"), &base, edit);
        cases.push(case(name, &["plan", "--instance", &file], Expect::Error(words)));
    };
    bad(
        "a billion targets",
        &|v| *v = json!({"targets": 1_000_000_000u64, "covers": [], "demand": 0}),
        &["targets", "bound"],
    );
    bad(
        "a target listed twice",
        &|v| *v = json!({"targets": 1, "covers": [[0, 0]], "demand": 2}),
        &["covers[0]", "twice"],
    );
    bad("cost 1e308", &|v| v["cost"] = json!([1e308, 1.0, 1.0]), &["cost[0]", "1e308"]);
    bad("negative cost", &|v| v["cost"] = json!([-1.0, 1.0, 1.0]), &["cost[0]"]);
    bad("too few costs", &|v| v["cost"] = json!([1.0]), &["costs for 3 candidates"]);
    bad("unknown field", &|v| v["costs"] = json!([1, 1, 1]), &["unknown field `costs`"]);
    bad("a target that does not exist", &|v| v["covers"][1] = json!([7]), &["covers[1]", "target 7"]);
    bad("a conflict naming no candidate", &|v| v["conflicts"] = json!([[0, 9]]), &["conflicts[0]", "candidate 9"]);
    bad("demands of the wrong length", &|v| v["demand"] = json!([1, 1]), &["2 demands for 3 targets"]);
    bad("a negative demand", &|v| v["demand"] = json!(-1), &["demand"]);
    let good = variant(&dir, "good.json", &base, |_| {});
    for limit in ["NaN", "0", "-1", "1e9"] {
        cases.push(case(
            &format!("time limit {limit}"),
            &["plan", "--instance", &good, &format!("--time-limit={limit}")],
            Expect::Error(&["time_limit"]),
        ));
    }
    cases.push(case("a small instance", &["plan", "--instance", &good, "--json"], Expect::Prints(&["\"optimal\""])));
    cases.push(case(
        "a small instance, our own solver",
        &["plan", "--instance", &good, "--json", "--solver", "set-cover"],
        Expect::Prints(&["\"optimal\""]),
    ));
    cases.push(case(
        "an unknown solver",
        &["plan", "--instance", &good, "--solver", "cplex"],
        Expect::Error(&["cplex"]),
    ));
    #[cfg(not(feature = "highs"))]
    cases.push(case(
        "HiGHS in a build without it",
        &["plan", "--instance", &good, "--solver", "highs"],
        Expect::Error(&["without the `highs` feature"]),
    ));
    let infeasible = variant(&dir, "infeasible.json", &base, |v| v["demand"] = json!(3));
    cases.push(case(
        "an infeasible instance",
        &["plan", "--instance", &infeasible, "--json"],
        Expect::Prints(&["\"infeasible\"", "\"uncoverable\""]),
    ));
    // The time limit holds for every phase together, and a plan comes back (greedy's at least).
    let big = variant(&dir, "big.json", &big_instance(20_000, 2_000), |_| {});
    let mut limited =
        case("20 000 targets, 1 s", &["plan", "--instance", &big, "--time-limit", "1"], Expect::Prints(&["feasible"]));
    limited.within = Duration::from_secs(10);
    cases.push(limited);
    let mut limited = case(
        "20 000 targets, 1 s, our own solver",
        &["plan", "--instance", &big, "--time-limit", "1", "--solver", "set-cover"],
        Expect::Prints(&["feasible"]),
    );
    limited.within = Duration::from_secs(10);
    cases.push(limited);
    // Output folders: never one holding other files, never `.`, never a file.
    let (mine, file) = user_files(&dir, "plan.json");
    cases.push(case(
        "out: a folder of other files",
        &["plan", "--out", &path(&mine)],
        Expect::Error(&["no imss command wrote"]),
    ));
    cases.push(case("out: the current folder", &["plan", "--out", "."], Expect::Error(&["name a folder"])));
    cases.push(case("out: a file", &["plan", "--out", &path(&file)], Expect::Error(&["is a file"])));
    run(cases, &dir);
    assert_kept(&dir, &mine, &file);
}

#[test]
fn plan_rejects_bad_room_files_by_field() {
    let dir = scratch("plan-room");
    let exe = env!("CARGO_BIN_EXE_imss");
    let printed = std::process::Command::new(exe).args(["plan", "--print-room"]).output().expect("runs");
    assert!(printed.status.success(), "{}", String::from_utf8_lossy(&printed.stderr));
    let base: Value = serde_json::from_slice(&printed.stdout).expect("the default room is JSON");
    let mut cases = Vec::new();
    let mut bad = |name: &str, edit: &dyn Fn(&mut Value), words: &'static [&'static str]| {
        let file = variant(&dir, &format!("{name}.json"), &base, edit);
        cases.push(case(name, &["plan", "--room", &file], Expect::Error(words)));
    };
    bad("a zero focal length", &|v| v["planner"]["lenses"] = json!([3.6e-3, 0.0]), &["lenses", "positive"]);
    bad("a negative focal length", &|v| v["planner"]["lenses"] = json!([-2.8e-3]), &["lenses", "positive"]);
    bad("a vergence beyond 90°", &|v| v["planner"]["rail"]["vergences"] = json!([0.0, 1.6]), &["rail.vergences"]);
    bad("a negative vergence", &|v| v["planner"]["rail"]["vergences"] = json!([-0.2]), &["rail.vergences"]);
    bad("no vergences", &|v| v["planner"]["rail"]["vergences"] = json!([]), &["rail.vergences"]);
    bad("an unknown rail field", &|v| v["planner"]["rail"]["colour"] = json!(1), &["unknown field `colour`"]);
    bad("an unknown field", &|v| v["rooms"] = json!(1), &["unknown field `rooms`"]);
    bad("no positions", &|v| v["positions"] = json!([]), &["positions", "empty"]);
    bad("a position outside", &|v| v["positions"] = json!([[9.0, 1.0, 0.0]]), &["outside"]);
    bad("demand 0", &|v| v["demand"] = json!(0), &["demand", "0"]);
    bad("inverted ranges", &|v| v["planner"]["camera"]["min_range"] = json!(20.0), &["range"]);
    bad("a zero accuracy", &|v| v["planner"]["accuracy"] = json!(0.0), &["accuracy"]);
    bad("a string for a number", &|v| v["planner"]["b_min"] = json!("half"), &["invalid type", "line"]);
    let not_json = dir.join("not-json.json");
    std::fs::write(&not_json, "{\"planner\": ").expect("writes");
    cases.push(case("not JSON", &["plan", "--room", &path(&not_json)], Expect::Error(&["room file", "line 1"])));
    // The wide design space plans the default room with fewer pairs than the narrow one.
    let wide = variant(&dir, "wide.json", &base, |v| {
        v["planner"]["rail"]["vergences"] = json!([0.0, 15f64.to_radians(), 30f64.to_radians()]);
        v["planner"]["rail"]["corners"] = json!(true);
        v["planner"]["lenses"] = json!([2.8e-3, 3.6e-3, 6e-3]);
    });
    let out = path(&dir.join("wide-plan"));
    cases.push(case(
        "the wide design space",
        &["plan", "--room", &wide, "--solver", "set-cover", "--out", &out],
        Expect::Prints(&["6 pairs", "Optimal", "294 of 294"]),
    ));
    run(cases, &dir);
}

#[test]
fn plan_plans_a_floor_map_and_rejects_bad_ones_by_field() {
    let dir = scratch("plan-floor");
    let exe = env!("CARGO_BIN_EXE_imss");
    let printed = std::process::Command::new(exe).args(["plan", "--print-floor"]).output().expect("runs");
    assert!(printed.status.success(), "{}", String::from_utf8_lossy(&printed.stderr));
    let base: Value = serde_json::from_slice(&printed.stdout).expect("the care-home floor is JSON");
    let mut cases = Vec::new();
    let mut bad = |name: &str, edit: &dyn Fn(&mut Value), words: &'static [&'static str]| {
        let file = variant(&dir, &format!("{name}.json"), &base, edit);
        let out = path(&dir.join(format!("out-{}", name.replace(' ', "-"))));
        cases.push(case(
            name,
            &["plan", "--floor", &file, "--out", &out, "--solver", "set-cover"],
            Expect::Error(words),
        ));
    };
    bad(
        "overlapping rooms",
        &|v| v["rooms"][1]["origin"] = v["rooms"][0]["origin"].clone(),
        &["rooms[1]", "overlaps rooms[0]"],
    );
    bad("a room named twice", &|v| v["rooms"][1]["name"] = v["rooms"][0]["name"].clone(), &["rooms[1]", "name"]);
    bad("a zero focal length", &|v| v["rooms"][0]["planner"]["lenses"] = json!([0.0]), &["rooms[0]", "lenses"]);
    bad(
        "a privacy zone outside its room",
        &|v| v["rooms"][0]["privacy"] = json!([{"lo": [0.0, 0.0, 0.0], "hi": [50.0, 1.0, 1.0]}]),
        &["rooms[0]", "privacy[0]", "does not lie in the room"],
    );
    bad("no rooms", &|v| v["rooms"] = json!([]), &["rooms", "at least one room"]);
    bad("an unknown field", &|v| v["walls"] = json!([]), &["unknown field `walls`"]);
    bad(
        "a corner that is not a number",
        &|v| v["rooms"][2]["origin"] = json!(["x", 0.0]),
        &["floor map", "invalid type"],
    );
    bad(
        "a demand no plan can meet",
        &|v| v["rooms"][0]["demand"] = json!(40),
        &["cannot be met", "rooms[0]", "fewer than its demand of 40"],
    );
    let good = variant(&dir, "floor.json", &base, |_| {});
    cases.push(case(
        "the care-home floor",
        &["plan", "--floor", &good, "--solver", "set-cover", "--out", "floor-plan"],
        Expect::Prints(&["pairs in 12 rooms", "Optimal", "1.000", "0 cameras seeing into a privacy zone"]),
    ));
    cases.push(case(
        "the care-home floor's instance",
        &["plan", "--floor", &good, "--export", "floor-instance.json"],
        Expect::Prints(&["targets of 12 rooms written"]),
    ));
    run(cases, &dir);
    for f in ["floor.json", "floor-top.svg"] {
        assert!(dir.join("floor-plan").join(f).is_file(), "{f} written");
    }
    let plan: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("floor-plan/floor.json")).expect("reads"))
        .expect("JSON");
    let rooms = plan["rooms"].as_array().expect("rooms");
    assert_eq!(rooms.len(), 12);
    assert!(rooms.iter().all(|r| r["demand"] == 0 || r["check"]["covered"] == r["check"]["targets"]), "{rooms:?}");
    let instance = std::fs::read_to_string(dir.join("floor-instance.json")).expect("exported");
    assert!(instance.contains("\"covers\""));
    // A bad map writes nothing.
    let written: Vec<_> = std::fs::read_dir(&dir)
        .expect("lists")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.starts_with("out-"))
        .collect();
    assert!(written.is_empty(), "{written:?}");
}

/// `lines` with column `k` of every data row replaced by `v(row)`.
fn column(lines: &[&str], k: usize, v: impl Fn(usize) -> String) -> String {
    let mut out = vec![lines[0].to_owned()];
    for (i, l) in lines[1..].iter().enumerate() {
        let mut cells: Vec<String> = l.split(',').map(str::to_owned).collect();
        cells[k] = v(i);
        out.push(cells.join(","));
    }
    out.join("\n")
}

#[test]
fn quality_rejects_bad_csv_files_by_line_and_column() {
    let dir = scratch("quality");
    let exe = env!("CARGO_BIN_EXE_imss");
    let set = dir.join("set.csv");
    let status =
        Command::new(exe).args(["quality", "--export", &path(&set)]).stdout(Stdio::null()).status().expect("runs");
    assert!(status.success());
    let good = std::fs::read_to_string(&set).expect("reads");
    let lines: Vec<&str> = good.lines().collect();
    let edit = |name: &str, f: &dyn Fn(&[&str]) -> String| {
        let file = dir.join(format!("{name}.csv"));
        std::fs::write(&file, f(&lines)).expect("writes");
        path(&file)
    };
    let mut cases = Vec::new();
    let csv = |name: &str, file: String, expect: Expect| case(name, &["quality", "--csv", &file], expect);
    cases.push(csv(
        "a byte-order mark",
        edit("bom", &|l| format!("\u{feff}{}", l.join("\n"))),
        Expect::Prints(&["5-fold"]),
    ));
    cases.push(csv(
        "group twice",
        edit("group-twice", &|l| l.join("\n").replacen("spread", "group", 1)),
        Expect::Error(&["`group` appears twice"]),
    ));
    cases.push(csv(
        "an unnamed column",
        edit("unnamed", &|l| l.join("\n").replacen(",spread", ",", 1)),
        Expect::Error(&["no name"]),
    ));
    cases.push(csv(
        "no qi column",
        edit("no-qi", &|l| l.join("\n").replacen(",qi,", ",q,", 1)),
        Expect::Error(&["`qi`"]),
    ));
    cases.push(csv(
        "fold ids 0 and 7",
        edit("fold-7", &|l| column(l, 0, |i| if i % 2 == 0 { "0".into() } else { "7".into() })),
        Expect::Error(&["`fold`", "{0, 7}"]),
    ));
    cases.push(csv(
        "fold ids 0 and 100000",
        edit("fold-big", &|l| column(l, 0, |i| if i % 2 == 0 { "0".into() } else { "100000".into() })),
        Expect::Error(&["`fold`"]),
    ));
    cases.push(csv("one fold", edit("fold-one", &|l| column(l, 0, |_| "0".into())), Expect::Error(&["`fold`"])));
    cases.push(csv(
        "negative spread",
        edit("spread", &|l| column(l, 3, |_| "-1".into())),
        Expect::Error(&["line 2", "`spread`"]),
    ));
    // The export's fifth column is `raters`.
    assert!(lines[0].starts_with("fold,group,qi,spread,raters,"), "the export's columns: {}", lines[0]);
    let with_raters = |r: &'static str| move |l: &[&str]| -> String { column(l, 4, |_| r.into()) };
    cases.push(csv("zero raters", edit("raters-0", &with_raters("0")), Expect::Error(&["line 2", "`raters`"])));
    cases.push(csv("2.5 raters", edit("raters-frac", &with_raters("2.5")), Expect::Error(&["line 2", "`raters`"])));
    cases.push(csv("12 raters", edit("raters-12", &with_raters("12")), Expect::Prints(&["5-fold", "model chosen"])));
    let predictions = path(&dir.join("predictions.csv"));
    cases.push(case(
        "predictions written",
        &["quality", "--csv", &path(&set), "--predictions", &predictions],
        Expect::Prints(&["model chosen on the whole file", "within their 68.3 % interval", "predictions written"]),
    ));
    cases.push(csv(
        "a NaN factor",
        edit("nan", &|l| column(l, 5, |_| "NaN".into())),
        Expect::Error(&["line 2", "not a finite number"]),
    ));
    cases.push(csv(
        "a ragged row",
        edit("ragged", &|l| format!("{}\n{},1", l[0], l[1])),
        Expect::Error(&["line 2", "cells for"]),
    ));
    cases.push(csv("an empty file", edit("empty", &|_| String::new()), Expect::Error(&["empty"])));
    cases.push(csv("a header only", edit("header", &|l| l[0].to_owned()), Expect::Error(&["empty"])));
    cases.push(case(
        "100 000 folds",
        &["quality", "--csv", &path(&set), "--folds", "100000"],
        Expect::Error(&["folds"]),
    ));
    cases.push(case("one fold", &["quality", "--csv", &path(&set), "--folds", "1"], Expect::Error(&["folds"])));
    // Identical images: PSNR is infinite, written as "inf".
    let img = dir.join("a.pgm");
    let mut pgm = b"P5\n16 16\n255\n".to_vec();
    pgm.extend((0..256u32).map(|i| (i * 7 % 251) as u8));
    std::fs::write(&img, pgm).expect("writes");
    cases.push(case(
        "identical images",
        &["quality", "--metrics", &path(&img), &path(&img)],
        Expect::Prints(&["\"psnr\":\"inf\""]),
    ));
    run(cases, &dir);
}

#[test]
fn system_rejects_bad_scenarios_and_never_takes_a_users_folder() {
    let dir = scratch("system");
    let base = serde_json::to_value(imss_system::Scenario::care_home()).expect("serialises");
    let out = path(&dir.join("report"));
    let mut cases = Vec::new();
    let mut bad = |name: &str, edit: &dyn Fn(&mut Value), words: &'static [&'static str]| {
        let file = variant(&dir, &format!("{name}.json"), &base, edit);
        cases.push(case(name, &["system", "--scenario", &file, "--out", &out], Expect::Error(words)));
    };
    bad("a room in millimetres", &|v| v["room"]["size"] = json!([6000.0, 5000.0, 3.0]), &["room.size[0]", "bound"]);
    bad(
        "a rail spacing of 1 mm",
        &|v| v["cameras"]["rail_spacing"] = json!(0.001),
        &["cameras.rail_spacing", "2000 mounts"],
    );
    bad(
        "a million false alarms",
        &|v| v["cameras"]["clutter_per_frame"] = json!(1e6),
        &["cameras.clutter_per_frame", "bound"],
    );
    bad("a gigahertz frame rate", &|v| v["frame_rate"] = json!(1e9), &["frame_rate", "bound"]);
    bad("a duration of 1e9 s", &|v| v["duration"] = json!(1e9), &["duration", "bound"]);
    bad(
        "a day at 240 frames/s",
        &|v| {
            v["duration"] = json!(86_400.0);
            v["frame_rate"] = json!(240.0);
        },
        &["duration", "frames"],
    );
    bad(
        "200 people",
        &|v| {
            let p = v["people"][2].clone();
            v["people"] = Value::Array(
                (0..200)
                    .map(|i| {
                        let mut q = p.clone();
                        q["name"] = json!(format!("p{i}"));
                        q
                    })
                    .collect(),
            );
        },
        &["people", "bound"],
    );
    bad(
        "a rail spacing of 100 m",
        &|v| v["cameras"]["rail_spacing"] = json!(100.0),
        &["cameras.rail_spacing", "no mount"],
    );
    bad("1000 moving pairs", &|v| v["moving"]["pairs"] = json!(1000), &["moving.pairs", "mounts"]);
    bad("cameras looking up", &|v| v["cameras"]["tilts_deg"] = json!([30.0]), &["no camera pair sees"]);
    bad("an accuracy of 0.1 mm", &|v| v["cameras"]["accuracy"] = json!(1e-4), &["cameras.accuracy"]);
    bad("no pans", &|v| v["cameras"]["pans_deg"] = json!([]), &["cameras.pans_deg"]);
    bad(
        "a walker at 1e308 m/s",
        &|v| v["people"][0]["path"]["circle"]["speed"] = json!(1e308),
        &["people[0].path.speed", "1e308"],
    );
    bad(
        "a negative walking speed",
        &|v| v["people"][0]["path"]["circle"]["speed"] = json!(-1.0),
        &["people[0].path.speed"],
    );
    bad("a person outside", &|v| v["people"][0]["path"]["circle"]["centre"] = json!([9.0, 9.0]), &["people[0].path"]);
    bad("an unknown field", &|v| v["cameras"]["tilt"] = json!(1.0), &["tilt"]);
    bad("negative clutter", &|v| v["cameras"]["clutter_per_frame"] = json!(-1.0), &["cameras.clutter_per_frame"]);
    bad("a negative noise", &|v| v["cameras"]["feature_noise"] = json!(-1.0), &["cameras.feature_noise"]);
    bad("a huge room", &|v| v["room"]["size"] = json!([6.0, 5.0, 300.0]), &["room.size[2]"]);
    bad("two readers", &|v| v["rfid"]["readers"] = json!([[0.0, 0.0, 2.5], [1.0, 0.0, 2.5]]), &["rfid.readers"]);
    bad("a read rate of 1e6", &|v| v["rfid"]["rate"] = json!(1e6), &["rfid.rate"]);
    // Output folders.
    let (mine, file) = user_files(&dir, "notes.txt");
    cases.push(case("out: the current folder", &["system", "--out", "."], Expect::Error(&["name a folder"])));
    cases.push(case(
        "out: the current folder by name",
        &["system", "--out", &path(&dir)],
        Expect::Error(&["current folder"]),
    ));
    cases.push(case(
        "out: a folder of other files",
        &["system", "--out", &path(&mine)],
        Expect::Error(&["no imss command wrote"]),
    ));
    cases.push(case("out: a file", &["system", "--out", &path(&file)], Expect::Error(&["is a file"])));
    run(cases, &dir);
    assert_kept(&dir, &mine, &file);
}

#[test]
fn node_checks_its_flags_before_any_process_starts() {
    let dir = scratch("node");
    let mut cases = Vec::new();
    for (name, args, word) in [
        ("kill at -100", &["node", "all", "--kill-at=-100"][..], "--kill-at"),
        ("kill at NaN", &["node", "all", "--kill-at=NaN"][..], "--kill-at"),
        ("kill for -100", &["node", "all", "--kill-at=1", "--kill-for=-100"][..], "--kill-for"),
        ("kill the fusion node at NaN", &["node", "all", "--kill-fusion-at", "NaN"][..], "--kill-fusion-at"),
        (
            "kill the fusion node for inf",
            &["node", "all", "--kill-fusion-at=1", "--kill-fusion-for=inf"][..],
            "--kill-fusion-for",
        ),
        ("pace 0 with a kill", &["node", "all", "--pace", "0", "--kill-at", "1"][..], "--pace 0"),
        ("pace -1", &["node", "fusion", "--pace=-1"][..], "--pace"),
        ("frames 100 to 10", &["node", "camera", "--pair", "0", "--from", "100", "--to", "10"][..], "--to"),
        ("from and to for all", &["node", "all", "--from", "5"][..], "--from"),
        ("port 0", &["node", "fusion", "--port", "0"][..], "--port 0"),
        ("drop 2", &["node", "all", "--drop", "2"][..], "--drop"),
        ("reorder NaN", &["node", "rfid", "--reorder=NaN"][..], "--reorder"),
        ("stale 0", &["node", "fusion", "--stale", "0"][..], "--stale"),
        ("duration -1", &["node", "all", "--duration=-1"][..], "--duration"),
        ("no rooms", &["node", "load", "--rooms", "0"][..], "--rooms"),
        ("a thousand rooms", &["node", "load", "--rooms", "1000"][..], "--rooms"),
        ("a building of no floors", &["node", "building", "--floors", "0"][..], "--floors"),
        ("a building of 100 rooms a floor", &["node", "building", "--rooms", "100"][..], "--rooms"),
        ("a cut for NaN", &["node", "building", "--cut-for=NaN"][..], "--cut-for"),
        ("a cut at -1", &["node", "building", "--cut-at=-1"][..], "--cut-at"),
        ("a building at pace 0", &["node", "building", "--pace", "0"][..], "--pace 0"),
        ("a building with endpoints", &["node", "building", "--connect", "tcp/10.0.0.1:7447"][..], "--connect"),
        ("an idle of 0", &["node", "fusion", "--idle", "0"][..], "--idle"),
        ("an epoch of inf", &["node", "camera", "--pair", "0", "--epoch=inf"][..], "--epoch"),
        ("a viewer stopping after -1 s", &["node", "viewer", "--watch", "a", "--stop-after=-1"][..], "--stop-after"),
        ("a common name without --tls", &["node", "router", "--common-name", "imss.b.router.floor-0"][..], "--tls"),
        (
            "a building's rooms without a building",
            &["node", "certs", "--out", "certs", "--rooms", "a,b"][..],
            "--building",
        ),
        ("a building of no rooms", &["node", "certs", "--out", "certs", "--building", "home"][..], "rooms"),
        (
            "a building of no floors' certificates",
            &["node", "certs", "--out", "certs", "--building", "home", "--floors", "0", "--rooms", "a"][..],
            "floors",
        ),
        (
            "a room named as its building",
            &["node", "certs", "--out", "certs", "--building", "home", "--rooms", "home"][..],
            "building's name",
        ),
    ] {
        let words: &'static [&'static str] = Box::leak(Box::new([word]));
        let mut c = case(name, args, Expect::Error(words));
        c.within = Duration::from_secs(5);
        cases.push(c);
    }
    let missing = dir.join("nowhere.json");
    cases.push(case(
        "a missing scenario",
        &["node", "all", "--scenario", &path(&missing)],
        Expect::Error(&["nowhere.json"]),
    ));
    run(cases, &dir);
}
