//! The fusion node's checkpoint on disk, JSON lines: a first line `{"snapshot": …}` with the
//! node's state ([`Snapshot`]), then one line `{"frame": …}` per frame fused since
//! ([`FrameInput`]), appended as frames are fused and flushed after every batch. Every so many
//! frames the node writes a new snapshot ([`Checkpoint::rewrite`]: a new file renamed over the
//! old, so that a crash leaves one or the other whole), which bounds the file and a restart's
//! replay. A fusion process killed at any moment is restarted from it
//! ([`FusionCore::resume`]).
//!
//! The writing is done by a thread of its own, in order, so that the fusion loop never waits
//! for the disk (a snapshot's sync takes tens of milliseconds here); a node killed with writes
//! still queued leaves an older, whole checkpoint.
//!
//! A last line cut short (the process died while writing it) is dropped and the file cut back
//! to its last whole line; any other line that does not parse is an error, not silently
//! skipped. How far an appended line is taken is the [`Durability`]: by default flushed to the
//! operating system, which survives the process but not a power cut (after which the node
//! resumes from an earlier snapshot, having lost at most the frames since it), or synced to the
//! disk after every batch ([`Durability::Disk`]), which survives both at the cost of a sync per
//! batch (`cargo bench -p imss-net`). A rewritten snapshot is always synced before it replaces
//! the old file, and the folder after the rename.
//!
//! [`FusionCore::resume`]: crate::FusionCore::resume

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fusion::{FrameInput, Snapshot};

/// One line of the file.
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum Entry {
    Snapshot(Box<Snapshot>),
    Frame(FrameInput),
}

/// What a checkpoint file held: the last snapshot, and the frames fused after it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Restored {
    /// The node's state, if one was saved.
    pub snapshot: Option<Snapshot>,
    /// The frames fused after it, in order.
    pub frames: Vec<FrameInput>,
}

/// How far the checkpoint takes each appended batch of frames before the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Durability {
    /// Flushed to the operating system: survives the process dying, not a power cut.
    #[default]
    Process,
    /// Synced to the disk (`fdatasync`): survives a power cut too.
    Disk,
}

/// An open checkpoint file, written by a thread of its own.
pub struct Checkpoint {
    path: PathBuf,
    jobs: Option<std::sync::mpsc::Sender<Entry>>,
    writer: Option<std::thread::JoinHandle<Result<()>>>,
}

fn damaged(path: &Path, line: usize, e: impl std::fmt::Display) -> Error {
    Error::Checkpoint { path: Some(path.to_path_buf()), line: Some(line), reason: e.to_string() }
}

/// The writing thread: appends frames, replaces the file by a snapshot; stops at the first
/// error (returned by [`Checkpoint::finish`]).
fn write(path: &Path, file: File, durability: Durability, jobs: &std::sync::mpsc::Receiver<Entry>) -> Result<()> {
    let mut out = BufWriter::new(file);
    let mut name = path.file_name().unwrap_or_default().to_owned();
    name.push(".new");
    let fresh = path.with_file_name(name);
    loop {
        // Everything queued is written before a flush.
        let Ok(first) = jobs.recv() else { return Ok(out.flush()?) };
        for entry in std::iter::once(first).chain(jobs.try_iter()) {
            if let Entry::Snapshot(_) = entry {
                let mut w = BufWriter::new(File::create(&fresh)?);
                serde_json::to_writer(&mut w, &entry).map_err(|e| damaged(&fresh, 1, e))?;
                w.write_all(b"\n")?;
                w.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_all()?;
                std::fs::rename(&fresh, path)?;
                sync_folder(path)?;
                out = BufWriter::new(OpenOptions::new().append(true).open(path)?);
            } else {
                serde_json::to_writer(&mut out, &entry).map_err(|e| damaged(path, 0, e))?;
                out.write_all(b"\n")?;
            }
        }
        out.flush()?;
        if durability == Durability::Disk {
            out.get_ref().sync_data()?;
        }
    }
}

/// Syncs the folder holding `path`, so that a rename into it survives a power cut (on Unix; a
/// no-op elsewhere, where folders cannot be opened as files).
fn sync_folder(path: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        File::open(folder)?.sync_all()?;
    }
    #[cfg(not(unix))]
    let _ = path;
    Ok(())
}

/// The snapshot and frames the file at `path` holds, and the length of its whole lines.
fn read(path: &Path) -> Result<(Restored, u64)> {
    let mut restored = Restored::default();
    let mut whole = 0u64;
    if !path.exists() {
        return Ok((restored, whole));
    }
    let mut reader = BufReader::new(File::open(path)?);
    let mut line = String::new();
    let mut number = 0;
    loop {
        line.clear();
        if reader.read_line(&mut line)? == 0 {
            break;
        }
        number += 1;
        if !line.ends_with('\n') {
            // Cut short by a crash: the frame is processed again.
            break;
        }
        match serde_json::from_str(&line).map_err(|e| damaged(path, number, e))? {
            Entry::Snapshot(s) => restored = Restored { snapshot: Some(*s), frames: Vec::new() },
            Entry::Frame(f) => restored.frames.push(f),
        }
        whole += line.len() as u64;
    }
    Ok((restored, whole))
}

impl Checkpoint {
    /// Opens the checkpoint at `path`, creating it when absent, and returns what it holds.
    ///
    /// # Errors
    /// File errors; a line that is neither a snapshot nor a frame's inputs
    /// ([`Error::Checkpoint`]).
    pub fn open(path: &Path) -> Result<(Self, Restored)> {
        Self::open_with(path, Durability::default())
    }

    /// [`Checkpoint::open`], taking each appended batch as far as `durability` says.
    ///
    /// # Errors
    /// As [`Checkpoint::open`].
    pub fn open_with(path: &Path, durability: Durability) -> Result<(Self, Restored)> {
        let (restored, whole) = read(path)?;
        let file = OpenOptions::new().create(true).append(true).open(path)?;
        file.set_len(whole)?;
        let (tx, rx) = std::sync::mpsc::channel();
        let owned = path.to_owned();
        let writer = std::thread::Builder::new()
            .name("imss-checkpoint".into())
            .spawn(move || write(&owned, file, durability, &rx))?;
        Ok((Self { path: path.to_owned(), jobs: Some(tx), writer: Some(writer) }, restored))
    }

    /// What the checkpoint at `path` holds (nothing when absent), as [`Checkpoint::open`]
    /// would restore it, without opening it for writing: to inspect a node's checkpoint.
    ///
    /// # Errors
    /// As [`Checkpoint::open`].
    pub fn read(path: &Path) -> Result<Restored> {
        read(path).map(|(restored, _)| restored)
    }

    fn send(&mut self, entry: Entry) -> Result<()> {
        if self.jobs.as_ref().is_some_and(|j| j.send(entry).is_ok()) {
            return Ok(());
        }
        // The writer stopped: its error.
        self.jobs = None;
        self.join()?;
        Err(Error::Checkpoint { path: Some(self.path.clone()), line: None, reason: "the writer has stopped".into() })
    }

    fn join(&mut self) -> Result<()> {
        match self.writer.take().map(std::thread::JoinHandle::join) {
            None => Ok(()),
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(Error::Checkpoint {
                path: Some(self.path.clone()),
                line: None,
                reason: "the writer panicked".into(),
            }),
        }
    }

    /// Appends fused frames (queued for the writer).
    ///
    /// # Errors
    /// The writer's error, once it has stopped on one.
    pub fn append(&mut self, frames: &[FrameInput]) -> Result<()> {
        frames.iter().try_for_each(|f| self.send(Entry::Frame(f.clone())))
    }

    /// Replaces the file by one holding `snapshot` alone (queued for the writer, which writes
    /// it beside the file, syncs it and renames it over the file).
    ///
    /// # Errors
    /// The writer's error, once it has stopped on one.
    pub fn rewrite(&mut self, snapshot: Snapshot) -> Result<()> {
        self.send(Entry::Snapshot(Box::new(snapshot)))
    }

    /// Waits until everything queued is written.
    ///
    /// # Errors
    /// The writer's first error.
    pub fn finish(mut self) -> Result<()> {
        self.jobs = None;
        self.join()
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Checkpoint {
    fn drop(&mut self) {
        self.jobs = None;
        let _ = self.join();
    }
}
