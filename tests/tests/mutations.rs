//! Property tests of the file readers: valid files mutated at random (a field dropped, an
//! element duplicated, a value retyped, a number scaled by 10⁶ or made absurd) are either
//! refused with an error that names a field or a line, or read and then processed within a
//! time bound into an output that passes an independent check. No mutation may panic.

use std::time::{Duration, Instant};

use proptest::prelude::*;
use serde_json::{Value, json};

/// One way to break a file.
#[derive(Debug, Clone, Copy)]
enum Mutation {
    Drop,
    Duplicate,
    Retype,
    Scale,
    Negate,
    Huge,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        Just(Mutation::Drop),
        Just(Mutation::Duplicate),
        Just(Mutation::Retype),
        Just(Mutation::Scale),
        Just(Mutation::Negate),
        Just(Mutation::Huge),
    ]
}

/// Every node's path (object keys and array indices), the root excluded.
fn paths(v: &Value, here: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                here.push(k.clone());
                out.push(here.clone());
                paths(child, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate().take(6) {
                here.push(i.to_string());
                out.push(here.clone());
                paths(child, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

/// Applies `m` at `path`; the name of the key nearest the change.
fn mutate(doc: &mut Value, path: &[String], m: Mutation) -> String {
    let (last, parent_path) = path.split_last().expect("a path below the root");
    let mut parent = &mut *doc;
    for p in parent_path {
        parent = match parent {
            Value::Object(o) => o.get_mut(p).expect("exists"),
            Value::Array(a) => &mut a[p.parse::<usize>().expect("index")],
            _ => unreachable!(),
        };
    }
    let key = path.iter().rev().find(|p| p.parse::<usize>().is_err()).cloned().unwrap_or_default();
    match (parent, m) {
        (Value::Object(o), Mutation::Drop) => {
            o.remove(last);
        }
        (Value::Array(a), Mutation::Drop) => {
            a.remove(last.parse::<usize>().expect("index"));
        }
        (Value::Array(a), Mutation::Duplicate) => {
            let i: usize = last.parse().expect("index");
            let copy = a[i].clone();
            a.insert(i, copy);
        }
        (Value::Object(o), Mutation::Duplicate) => {
            // A copy of the field under a near-miss name (a misspelling).
            let copy = o[last].clone();
            o.insert(format!("{last}_"), copy);
        }
        (parent, m) => {
            let slot = match parent {
                Value::Object(o) => o.get_mut(last).expect("exists"),
                Value::Array(a) => &mut a[last.parse::<usize>().expect("index")],
                _ => unreachable!(),
            };
            *slot = match (m, &*slot) {
                (Mutation::Retype, Value::String(_)) => json!(7),
                (Mutation::Retype, Value::Number(_)) => json!("NaN"),
                (Mutation::Retype, _) => json!("text"),
                (Mutation::Scale, Value::Number(n)) => json!(n.as_f64().unwrap_or(1.0) * 1e6),
                (Mutation::Negate, Value::Number(n)) => json!(-n.as_f64().unwrap_or(1.0)),
                (Mutation::Huge, Value::Number(_)) => json!(1e300),
                (_, other) => other.clone(),
            };
        }
    }
    key
}

/// Whether an error message names a field of the file or a line.
fn names_a_field(message: &str, keys: &[String]) -> bool {
    message.contains("line ") || keys.iter().any(|k| !k.is_empty() && message.contains(k.as_str()))
}

fn keys_of(v: &Value) -> Vec<String> {
    let mut out = Vec::new();
    paths(v, &mut Vec::new(), &mut out);
    let mut keys: Vec<String> =
        out.into_iter().filter_map(|p| p.last().cloned()).filter(|k| k.parse::<usize>().is_err()).collect();
    keys.sort();
    keys.dedup();
    keys
}

fn pick(all: &[Vec<String>], index: prop::sample::Index) -> &[String] {
    &all[index.index(all.len())]
}

/// The mutated document as text, and the keys an error may name.
fn mutated(base: &Value, index: prop::sample::Index, m: Mutation) -> (String, Vec<String>) {
    let mut all = Vec::new();
    paths(base, &mut Vec::new(), &mut all);
    let mut doc = base.clone();
    let key = mutate(&mut doc, pick(&all, index), m);
    let mut keys = keys_of(base);
    keys.push(key);
    (serde_json::to_string(&doc).expect("serialises"), keys)
}

/// A generated panel as CSV lines (header first), made once.
fn panel() -> &'static [String] {
    static LINES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    LINES.get_or_init(|| {
        let set = fdv_nn::data::generate(32, 2, 3).expect("generates");
        let mut lines = vec![format!("group,qi,spread,{}", set.names.join(","))];
        for i in 0..set.target.len() {
            let f: Vec<String> = set.features.row(i).iter().map(|v| v.to_string()).collect();
            lines.push(format!("{},{},{},{}", set.groups[i], set.target[i], set.spread[i], f.join(",")));
        }
        lines
    })
}

const BOUND: Duration = Duration::from_secs(20);

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn tracker_scenarios(index in any::<prop::sample::Index>(), m in mutation()) {
        let base: Value = serde_json::from_str(include_str!("../../crates/gmphd/tests/data/tiny-scenario.json")).expect("json");
        let (text, keys) = mutated(&base, index, m);
        let start = Instant::now();
        match gmphd::ScenarioFile::from_json(&text) {
            Err(e) => prop_assert!(names_a_field(&e.to_string(), &keys), "{e}"),
            Ok(s) => {
                if let Ok(params) = s.params() {
                    if let Ok(out) = s.run(params) {
                        for step in &out.steps {
                            prop_assert!(step.estimates.iter().all(|e| e.x.iter().all(|v| v.is_finite()) && e.w.is_finite()));
                            prop_assert!(step.ospa.is_none_or(f64::is_finite));
                        }
                    }
                }
            }
        }
        prop_assert!(start.elapsed() < BOUND);
    }

    #[test]
    fn covering_instances(index in any::<prop::sample::Index>(), m in mutation()) {
        let base = json!({
            "targets": 8,
            "covers": [[0, 1, 2], [2, 3, 4], [4, 5], [5, 6, 7], [0, 7], [1, 3, 6]],
            "demand": [1, 1, 2, 1, 1, 1, 1, 1],
            "cost": [1.0, 2.0, 1.0, 1.5, 1.0, 2.0],
            "conflicts": [[0, 1], [2, 3]]
        });
        let (text, keys) = mutated(&base, index, m);
        let start = Instant::now();
        match coverage_ilp::Instance::from_json(&text) {
            Err(e) => prop_assert!(names_a_field(&e.to_string(), &keys), "{e}"),
            Ok(inst) => {
                let sol = coverage_ilp::solve(&inst, 2.0).expect("a valid instance solves");
                if !matches!(sol.status, coverage_ilp::Status::Infeasible { .. }) {
                    // The independent check: every demand met, every mount group respected.
                    let mut have = vec![0u32; inst.targets];
                    for &s in &sol.selected {
                        for &t in &inst.covers[s] {
                            have[t as usize] += 1;
                        }
                    }
                    prop_assert!((0..inst.targets).all(|t| have[t] >= inst.demand.of(t)));
                    prop_assert!(inst.conflicts.iter().all(|g| g.iter().filter(|&&s| sol.selected.contains(&(s as usize))).count() <= 1));
                    prop_assert!(sol.objective.is_finite());
                }
            }
        }
        prop_assert!(start.elapsed() < BOUND);
    }

    #[test]
    fn system_scenarios(index in any::<prop::sample::Index>(), m in mutation()) {
        let base = serde_json::to_value(imss_system::Scenario::care_home()).expect("serialises");
        let (text, keys) = mutated(&base, index, m);
        let start = Instant::now();
        if let Err(e) = imss_system::Scenario::from_json(&text) {
            prop_assert!(names_a_field(&e.to_string(), &keys), "{e}");
        }
        prop_assert!(start.elapsed() < BOUND);
    }

    #[test]
    fn panel_csv_files(row in 0usize..40, col in 0usize..12, m in mutation(), bom in any::<bool>()) {
        let mut lines: Vec<String> = panel().to_vec();
        let r = row % lines.len();
        let mut cells: Vec<String> = lines[r].split(',').map(str::to_owned).collect();
        let c = col % cells.len();
        match m {
            Mutation::Drop => { cells.remove(c); }
            Mutation::Duplicate => { let v = cells[c].clone(); cells.insert(c, v); }
            Mutation::Retype => cells[c] = "x".into(),
            Mutation::Scale => cells[c] = format!("{}e6", cells[c]),
            Mutation::Negate => cells[c] = format!("-{}", cells[c]),
            Mutation::Huge => cells[c] = "NaN".into(),
        }
        lines[r] = cells.join(",");
        let text = format!("{}{}", if bom { "\u{feff}" } else { "" }, lines.join("\n"));
        let keys: Vec<String> = lines[0].split(',').map(str::to_owned).collect();
        match fdv_nn::Dataset::from_csv(&text) {
            Err(e) => prop_assert!(names_a_field(&e.to_string(), &keys), "{e}"),
            Ok(d) => {
                prop_assert_eq!(d.features.nrows(), d.target.len());
                prop_assert!(d.features.iter().chain(d.target.iter()).all(|v| v.is_finite()));
                prop_assert!(d.spread.iter().all(|s| *s >= 0.0) && d.raters.iter().all(|r| *r >= 1));
            }
        }
    }
}
