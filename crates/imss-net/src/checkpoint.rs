//! The fusion node's checkpoint on disk: one JSON line per processed frame's inputs
//! ([`FrameInput`]), appended as frames are fused and flushed after every batch, so that a
//! fusion process killed at any moment can be restarted from it ([`FusionCore::resume`]).
//!
//! A last line cut short (the process died while writing it) is dropped and the file cut back
//! to its last whole line; any other line that does not parse is an error, not silently
//! skipped. The file is flushed to the operating system, not synced to the disk: it survives
//! the process, not a power cut (after which a node resumes from an earlier frame).
//!
//! [`FusionCore::resume`]: crate::FusionCore::resume

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::fusion::FrameInput;

/// An open checkpoint file.
pub struct Checkpoint {
    path: PathBuf,
    file: BufWriter<File>,
}

impl Checkpoint {
    /// Opens the checkpoint at `path`, creating it when absent, and returns the frames it
    /// holds (those processed before, in order).
    ///
    /// # Errors
    /// File errors; a line that is not a frame's inputs ([`Error::Checkpoint`]).
    pub fn open(path: &Path) -> Result<(Self, Vec<FrameInput>)> {
        let mut frames = Vec::new();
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
                let input: FrameInput = serde_json::from_str(&line)
                    .map_err(|e| Error::Checkpoint(format!("{} line {number}: {e}", path.display())))?;
                frames.push(input);
                whole += line.len() as u64;
            }
        }
        let file = OpenOptions::new().create(true).append(true).open(path)?;
        file.set_len(whole)?;
        Ok((Self { path: path.to_owned(), file: BufWriter::new(file) }, frames))
    }

    /// Appends processed frames and flushes.
    ///
    /// # Errors
    /// File errors.
    pub fn append(&mut self, frames: &[FrameInput]) -> Result<()> {
        for f in frames {
            serde_json::to_writer(&mut self.file, f).map_err(|e| Error::Checkpoint(e.to_string()))?;
            self.file.write_all(b"\n")?;
        }
        Ok(self.file.flush()?)
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
