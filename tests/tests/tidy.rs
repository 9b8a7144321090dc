//! Tidy checks of the workspace's manifests, from `cargo metadata`: the dependencies between
//! our crates are exactly those `docs/architecture.md` lists with a reason, and the declared
//! `rust-version` is the highest that the locked dependencies declare.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

use serde_json::Value;

fn metadata() -> Value {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--locked"])
        .current_dir(xtask::project_root())
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("metadata is JSON")
}

fn version(v: &str) -> (u32, u32, u32) {
    let mut parts = v.split('.').map(|p| p.parse::<u32>().expect("a version number"));
    (parts.next().unwrap_or(0), parts.next().unwrap_or(0), parts.next().unwrap_or(0))
}

/// The rows of the architecture document's dependency table: crate → its listed dependencies
/// (`None` for "any").
fn documented() -> BTreeMap<String, Option<BTreeSet<String>>> {
    let text = std::fs::read_to_string(xtask::project_root().join("docs/architecture.md")).expect("reads");
    let section = text.split("## Dependencies between our crates").nth(1).expect("the section");
    let table = section.split("\n## ").next().expect("its end");
    table
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| crate") && !l.starts_with("| ---"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let deps = match cells[2] {
                "any" => None,
                "–" => Some(BTreeSet::new()),
                list => Some(list.split(',').map(|d| d.trim().to_owned()).collect()),
            };
            (cells[1].to_owned(), deps)
        })
        .collect()
}

#[test]
fn dependencies_between_our_crates_are_the_documented_ones() {
    let meta = metadata();
    let members: BTreeSet<String> = meta["workspace_members"]
        .as_array()
        .expect("members")
        .iter()
        .map(|m| m.as_str().expect("id").to_owned())
        .collect();
    let packages = meta["packages"].as_array().expect("packages");
    let ours: BTreeSet<String> = packages
        .iter()
        .filter(|p| members.contains(p["id"].as_str().expect("id")))
        .map(|p| p["name"].as_str().expect("name").to_owned())
        .collect();
    let doc = documented();
    let mut problems = Vec::new();
    for p in packages.iter().filter(|p| members.contains(p["id"].as_str().expect("id"))) {
        let name = p["name"].as_str().expect("name");
        let actual: BTreeSet<String> = p["dependencies"]
            .as_array()
            .expect("dependencies")
            .iter()
            .filter(|d| d["kind"].as_str() != Some("dev"))
            .map(|d| d["name"].as_str().expect("name").to_owned())
            .filter(|d| ours.contains(d))
            .collect();
        match doc.get(name) {
            None => problems.push(format!("{name} has no row in docs/architecture.md")),
            Some(None) => {}
            Some(Some(listed)) => {
                for d in actual.difference(listed) {
                    problems.push(format!("{name} → {d} is not in docs/architecture.md"));
                }
                for d in listed.difference(&actual) {
                    problems.push(format!("docs/architecture.md lists {name} → {d}, which the manifest does not have"));
                }
            }
        }
    }
    for name in doc.keys().filter(|n| !ours.contains(*n)) {
        problems.push(format!("docs/architecture.md has a row for {name}, which is not a workspace crate"));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn rust_version_is_the_highest_the_locked_dependencies_declare() {
    let meta = metadata();
    let members: BTreeSet<&str> =
        meta["workspace_members"].as_array().expect("members").iter().filter_map(Value::as_str).collect();
    let packages = meta["packages"].as_array().expect("packages");
    let (ours, theirs): (Vec<&Value>, Vec<&Value>) =
        packages.iter().partition(|p| members.contains(p["id"].as_str().expect("id")));
    let highest = theirs
        .iter()
        .filter_map(|p| Some((version(p["rust_version"].as_str()?), p["name"].as_str()?)))
        .max()
        .expect("some dependency declares a rust-version");
    for p in ours {
        let declared = p["rust_version"].as_str().map(version);
        assert_eq!(
            declared,
            Some(highest.0),
            "{}: rust-version {:?}, but {} requires {:?}",
            p["name"],
            declared,
            highest.1,
            highest.0
        );
    }
}

/// Every Rust source of the workspace (crates, xtask, tests), with its path.
fn sources() -> Vec<(std::path::PathBuf, String)> {
    fn walk(dir: &std::path::Path, out: &mut Vec<(std::path::PathBuf, String)>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() && p.file_name().is_some_and(|n| n != "target") {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs" || x == "md") {
                out.push((p.clone(), std::fs::read_to_string(&p).unwrap_or_default()));
            }
        }
    }
    let root = xtask::project_root();
    let mut out = Vec::new();
    for d in ["crates", "xtask", "tests"] {
        walk(&root.join(d), &mut out);
    }
    walk_top(&root, &mut out);
    out
}

fn walk_top(root: &std::path::Path, out: &mut Vec<(std::path::PathBuf, String)>) {
    let readme = root.join("README.md");
    out.push((readme.clone(), std::fs::read_to_string(&readme).unwrap_or_default()));
}

#[test]
fn seeded_generators_are_chacha12_whose_stream_is_fixed() {
    // "The same seed gives the same report" needs a generator whose stream no release of
    // rand may change: rand's standard and thread-local generators promise no such thing;
    // ChaCha12 is fixed by its algorithm.
    let banned = ["Std".to_owned() + "Rng", "thread".to_owned() + "_rng", "rand::".to_owned() + "rng()"];
    let offenders: Vec<String> = sources()
        .iter()
        .flat_map(|(p, text)| {
            banned.iter().filter(|b| text.contains(b.as_str())).map(move |b| format!("{} uses {b}", p.display()))
        })
        .collect();
    assert!(offenders.is_empty(), "{}", offenders.join("\n"));
    // The stream itself: the first draws of seed 2011, as rand_chacha 0.9 gives them.
    use rand::{RngCore, SeedableRng};
    let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(2011);
    let first = [rng.next_u64(), rng.next_u64()];
    assert_eq!(first, STREAM_2011, "ChaCha12's stream changed: every report's figures would change with it");
}

/// `ChaCha12Rng::seed_from_u64(2011)`'s first two `u64`s, recorded with rand_chacha 0.9.0 when
/// the workspace moved to it (a pin of the stream, so that a dependency update that changes it
/// fails here rather than silently changing every report).
const STREAM_2011: [u64; 2] = [5_367_465_173_747_491_462, 10_666_339_817_830_262_488];
