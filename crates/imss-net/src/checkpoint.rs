//! The fusion node's checkpoint on disk, JSON lines: a first line `{"snapshot": …}` with the
//! node's state ([`Snapshot`]), then one line `{"frame": …}` per frame fused since
//! ([`FrameInput`]), appended as frames are fused and flushed after every batch. Every so many
//! frames the node writes a new snapshot ([`Checkpoint::rewrite`]: a new file renamed over the
//! old, so that a crash leaves one or the other whole), which bounds the file and a restart's
//! replay. A fusion process killed at any moment is restarted from it
//! ([`FusionCore::resume`]).
//!
//! A last line cut short (the process died while writing it) is dropped and the file cut back
//! to its last whole line; any other line that does not parse is an error, not silently
//! skipped. Appended lines are flushed to the operating system, not synced to the disk: they
//! survive the process, not a power cut (after which the node resumes from an earlier frame);
//! a rewritten snapshot is synced before it replaces the old file.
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

/// An open checkpoint file.
pub struct Checkpoint {
    path: PathBuf,
    file: BufWriter<File>,
}

fn damaged(path: &Path, line: usize, e: impl std::fmt::Display) -> Error {
    Error::Checkpoint(format!("{} line {line}: {e}", path.display()))
}

impl Checkpoint {
    /// Opens the checkpoint at `path`, creating it when absent, and returns what it holds.
    ///
    /// # Errors
    /// File errors; a line that is neither a snapshot nor a frame's inputs
    /// ([`Error::Checkpoint`]).
    pub fn open(path: &Path) -> Result<(Self, Restored)> {
        let mut restored = Restored::default();
        let mut whole = 0u64;
        if path.exists() {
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
        }
        let file = OpenOptions::new().create(true).append(true).open(path)?;
        file.set_len(whole)?;
        Ok((Self { path: path.to_owned(), file: BufWriter::new(file) }, restored))
    }

    /// Appends fused frames and flushes.
    ///
    /// # Errors
    /// File errors.
    pub fn append(&mut self, frames: &[FrameInput]) -> Result<()> {
        for f in frames {
            serde_json::to_writer(&mut self.file, &Entry::Frame(f.clone())).map_err(|e| damaged(&self.path, 0, e))?;
            self.file.write_all(b"\n")?;
        }
        Ok(self.file.flush()?)
    }

    /// Replaces the file by one holding `snapshot` alone (written beside it, synced, renamed
    /// over it).
    ///
    /// # Errors
    /// File errors.
    pub fn rewrite(&mut self, snapshot: &Snapshot) -> Result<()> {
        self.file.flush()?;
        let mut name = self.path.file_name().unwrap_or_default().to_owned();
        name.push(".new");
        let fresh = self.path.with_file_name(name);
        {
            let mut w = BufWriter::new(File::create(&fresh)?);
            serde_json::to_writer(&mut w, &Entry::Snapshot(Box::new(snapshot.clone())))
                .map_err(|e| damaged(&fresh, 1, e))?;
            w.write_all(b"\n")?;
            w.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_all()?;
        }
        std::fs::rename(&fresh, &self.path)?;
        self.file = BufWriter::new(OpenOptions::new().append(true).open(&self.path)?);
        Ok(())
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
