//! Output folders that never take a user's files.
//!
//! A command writes its folder (`--out`) only when the folder is new, empty, or one an imss
//! command made before: such a folder holds the marker file [`MARKER`]. Anything else (a
//! folder holding other files, the current folder or one that holds it, a file) is refused
//! before any work starts, with the reason.
//!
//! The new contents are built in a staging folder beside the output,
//! `.<name>.imss-staging-<pid>`, and swapped in only when complete: a failed run leaves the
//! old folder as it was. The staging folder is removed on every exit path: an error, a panic
//! (by its guard), and Ctrl-C (by [`interrupt_cleanly`]); one left by a killed run (its process
//! gone) is removed by the next run into the same parent.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context as _, Result, bail};

/// The file that marks a folder as written by an imss command.
pub const MARKER: &str = ".imss-output";

/// The staging folders of this process, removed on Ctrl-C.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the Ctrl-C handler: every staging folder of this process is removed, and the
/// process exits with status 130. Idempotent.
pub fn interrupt_cleanly() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            if let Ok(list) = STAGING.lock() {
                for dir in list.iter() {
                    let _ = std::fs::remove_dir_all(dir);
                }
            }
            eprintln!("interrupted: nothing was written");
            std::process::exit(130);
        });
    });
}

/// An output folder that may be written, checked before any work.
#[derive(Debug, Clone)]
pub struct OutputFolder {
    path: PathBuf,
    parent: PathBuf,
    name: String,
}

impl OutputFolder {
    /// Checks that `path` may be written (new, empty, or marked), removes staging folders
    /// that killed runs left beside it, and installs the Ctrl-C handler
    /// ([`interrupt_cleanly`]).
    ///
    /// # Errors
    /// `path` is a file, the current folder or one that holds it, or a folder holding files
    /// that no imss command wrote; its parent cannot be made.
    pub fn claim(path: &Path) -> Result<Self> {
        let shown = path.display();
        let name = match path.file_name().and_then(|n| n.to_str()) {
            Some(n) if !n.is_empty() => n.to_owned(),
            _ => bail!("--out {shown}: name a folder (not `.`, `..` or a root)"),
        };
        if path.is_file() || (path.exists() && !path.is_dir()) {
            bail!("--out {shown} is a file: name a folder (new, empty, or one an imss command wrote)");
        }
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if path.is_dir() {
            let here = std::env::current_dir().ok().and_then(|d| d.canonicalize().ok());
            let full = path.canonicalize().with_context(|| format!("resolving --out {shown}"))?;
            if here.as_ref().is_some_and(|h| h.starts_with(&full)) {
                bail!("--out {shown} is the current folder or holds it: refusing to replace it; name a new folder");
            }
            if !full.join(MARKER).is_file() {
                let mut entries = std::fs::read_dir(&full).with_context(|| format!("reading --out {shown}"))?;
                if entries.next().is_some() {
                    bail!(
                        "--out {shown} holds files that no imss command wrote (it has no {MARKER} file): \
                         refusing to replace them; name a new or empty folder"
                    );
                }
            }
        }
        std::fs::create_dir_all(&parent).with_context(|| format!("creating {}", parent.display()))?;
        let folder = Self { path: path.to_path_buf(), parent, name };
        folder.remove_abandoned();
        interrupt_cleanly();
        Ok(folder)
    }

    /// The output folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn staging_prefix(&self) -> String {
        format!(".{}.imss-staging-", self.name)
    }

    /// Removes staging folders of this name whose process is gone.
    fn remove_abandoned(&self) {
        let Ok(entries) = std::fs::read_dir(&self.parent) else { return };
        let prefix = self.staging_prefix();
        for e in entries.flatten() {
            let name = e.file_name();
            let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(&prefix)).and_then(|p| p.parse::<u32>().ok())
            else {
                continue;
            };
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }

    /// Builds the folder's contents with `build` in a staging folder, marks it, and swaps it
    /// in for the old folder only when `build` succeeded.
    ///
    /// # Errors
    /// What `build` returns (the old folder is then untouched); folders that cannot be made,
    /// removed or renamed.
    pub fn write<T>(&self, command: &str, build: impl FnOnce(&Path) -> Result<T>) -> Result<T> {
        let staging = Staging::new(self.parent.join(format!("{}{}", self.staging_prefix(), std::process::id())))?;
        let value = build(&staging.0)?;
        let marker = serde_json::json!({ "written_by": command, "version": env!("CARGO_PKG_VERSION") });
        std::fs::write(staging.0.join(MARKER), format!("{marker}\n"))?;
        let old = self.parent.join(format!(".{}.imss-old-{}", self.name, std::process::id()));
        if self.path.exists() {
            std::fs::rename(&self.path, &old)
                .with_context(|| format!("moving the old {} aside", self.path.display()))?;
        }
        if let Err(e) = std::fs::rename(&staging.0, &self.path) {
            let _ = std::fs::rename(&old, &self.path);
            return Err(e).with_context(|| format!("moving the new output to {}", self.path.display()));
        }
        let _ = std::fs::remove_dir_all(&old);
        Ok(value)
    }
}

/// A staging folder, removed when dropped (after a successful swap it is already gone).
struct Staging(PathBuf);

impl Staging {
    fn new(path: PathBuf) -> Result<Self> {
        if path.exists() {
            std::fs::remove_dir_all(&path)?;
        }
        std::fs::create_dir_all(&path).with_context(|| format!("creating {}", path.display()))?;
        if let Ok(mut list) = STAGING.lock() {
            list.push(path.clone());
        }
        Ok(Self(path))
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
        if let Ok(mut list) = STAGING.lock() {
            list.retain(|p| p != &self.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("imss-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn write_report(dir: &Path) -> Result<()> {
        std::fs::write(dir.join("report.json"), "{}")?;
        Ok(())
    }

    #[test]
    fn a_folder_of_other_files_is_refused_and_kept() {
        let dir = scratch("other");
        std::fs::write(dir.join("thesis.tex"), "mine").unwrap();
        let err = OutputFolder::claim(&dir).unwrap_err().to_string();
        assert!(err.contains("no imss command wrote"), "{err}");
        assert_eq!(std::fs::read_to_string(dir.join("thesis.tex")).unwrap(), "mine");
    }

    #[test]
    fn the_current_folder_and_a_file_are_refused() {
        for p in [".", "..", "/"] {
            assert!(OutputFolder::claim(Path::new(p)).is_err(), "{p}");
        }
        let here = std::env::current_dir().unwrap();
        let err = OutputFolder::claim(&here).unwrap_err().to_string();
        assert!(err.contains("current folder"), "{err}");
        let dir = scratch("file");
        let file = dir.join("plan.json");
        std::fs::write(&file, "x").unwrap();
        let err = OutputFolder::claim(&file).unwrap_err().to_string();
        assert!(err.contains("is a file"), "{err}");
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "nothing staged beside the file");
    }

    #[test]
    fn new_empty_and_marked_folders_are_written_and_a_failure_keeps_the_old() {
        let dir = scratch("ok");
        let out = dir.join("report");
        OutputFolder::claim(&out).unwrap().write("test", write_report).unwrap();
        assert!(out.join(MARKER).is_file() && out.join("report.json").is_file());
        // Marked: replaced.
        OutputFolder::claim(&out).unwrap().write("test", |d| Ok(std::fs::write(d.join("b.json"), "{}")?)).unwrap();
        assert!(out.join("b.json").is_file() && !out.join("report.json").exists());
        // A failed build: the old folder as it was, no staging left.
        let err = OutputFolder::claim(&out).unwrap().write("test", |_| -> Result<()> { bail!("broken") });
        assert!(err.is_err());
        assert!(out.join("b.json").is_file());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "only the output folder");
        // Empty: written.
        let empty = dir.join("empty");
        std::fs::create_dir(&empty).unwrap();
        OutputFolder::claim(&empty).unwrap().write("test", write_report).unwrap();
        assert!(empty.join("report.json").is_file());
    }

    #[test]
    fn a_killed_runs_staging_folder_is_removed_by_the_next_run() {
        let dir = scratch("killed");
        let out = dir.join("report");
        // No process has this id (above the kernel's pid_max).
        let abandoned = dir.join(".report.imss-staging-4294967295");
        std::fs::create_dir_all(&abandoned).unwrap();
        std::fs::write(abandoned.join("report.json"), "{}").unwrap();
        OutputFolder::claim(&out).unwrap().write("test", write_report).unwrap();
        assert!(!abandoned.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn a_panic_in_the_build_leaves_no_staging_folder() {
        let dir = scratch("panic");
        let out = dir.join("report");
        let folder = OutputFolder::claim(&out).unwrap();
        let r = std::panic::catch_unwind(|| folder.write("test", |_| -> Result<()> { panic!("in the build") }));
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    }
}
