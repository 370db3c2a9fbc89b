//! Reading a run's MCAP recording: its `/run/info` and its snapshots, with
//! every checksum verified (`recording::scan`), and the state a run
//! resumes from ([`Recording::restore_point`]).

use super::scan::{self, Damage, Ending};
use super::{FrameHeader, Snapshot, TOPIC_RUN_INFO, TOPIC_SNAPSHOT};
use crate::domain::Domain;
use crate::kernels::KernelKind;
use crate::params::{ParamSchema, Params};
use crate::restart::{RestoreFrom, RunState};
use std::path::{Path, PathBuf};

/// Why a recording cannot be read (or a frame of it used), in one line that
/// names the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReadError(pub String);

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ReadError {}

impl ReadError {
    fn new(message: impl Into<String>) -> ReadError {
        ReadError(message.into())
    }
}

/// A recording loaded into memory (the messages are decoded on demand). A
/// recording whose end is missing (a killed or running run) is read up to its
/// last complete chunk; `complete` tells which it was. A damaged one (a
/// chunk whose CRC does not match, a broken record where more follows) is
/// refused unless opened with salvage.
pub struct Recording {
    pub path: PathBuf,
    data: Vec<u8>,
    pub info: serde_json::Value,
    /// Read to its end with every checksum right.
    pub complete: bool,
    salvage: bool,
    /// The damaged stretches skipped when opened with `salvage`.
    pub damage: Vec<Damage>,
    /// Snapshots readable (counted when opened).
    frame_count: usize,
}

/// Which snapshot(s) a command works on: `--frame N|last|all`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameChoice {
    Index(usize),
    Last,
    All,
}

impl std::str::FromStr for FrameChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "last" => Ok(FrameChoice::Last),
            "all" => Ok(FrameChoice::All),
            n => n
                .parse()
                .map(FrameChoice::Index)
                .map_err(|_| format!("'{s}' is not a frame: use a number, 'last' or 'all'")),
        }
    }
}

impl Recording {
    /// Opens a recording, checking every byte of it: a damaged one is an
    /// error naming the byte (see [`Recording::open_salvaging`]).
    pub fn open(path: &Path) -> Result<Recording, ReadError> {
        Self::open_with(path, false)
    }

    /// Opens a recording, skipping damaged stretches to the next intact chunk
    /// (`--salvage`); each one is reported on stderr and kept in `damage`.
    pub fn open_salvaging(path: &Path) -> Result<Recording, ReadError> {
        Self::open_with(path, true)
    }

    /// [`open`](Self::open) or, with `salvage`, [`open_salvaging`](Self::open_salvaging).
    pub fn open_with(path: &Path, salvage: bool) -> Result<Recording, ReadError> {
        let data = crate::input_file::require_regular_file(path)
            .and_then(|()| std::fs::read(path))
            .map_err(|e| {
                ReadError::new(format!("cannot read recording '{}': {e}", path.display()))
            })?;
        let mut rec = Recording {
            path: path.to_path_buf(),
            data,
            info: serde_json::Value::Null,
            complete: true,
            salvage,
            damage: Vec::new(),
            frame_count: 0,
        };
        let mut info = None;
        let mut frames = 0usize;
        let walk = scan::walk(&rec.data, salvage, |topic, bytes| {
            if topic == TOPIC_RUN_INFO && info.is_none() {
                info = serde_json::from_slice(bytes).ok();
            }
            frames += usize::from(topic == TOPIC_SNAPSHOT);
            Ok::<bool, ReadError>(true)
        })?;
        match walk.ending {
            // Nothing of a run before the damage: not one of our recordings.
            Ending::Corrupt { at, why } if info.is_none() => {
                return Err(ReadError::new(format!(
                    "'{}' is not a readable MCAP recording: {why} (byte {at})",
                    path.display()
                )));
            }
            Ending::Corrupt { at, why } => {
                return Err(ReadError::new(format!(
                    "'{}' is corrupt at byte {at}: {why}; the {frames} frame(s) before it are \
                     intact (--salvage reads the intact frames before and after the damage)",
                    path.display()
                )));
            }
            Ending::Truncated { .. } => rec.complete = false,
            Ending::Complete => rec.complete = walk.damage.is_empty(),
        }
        for d in &walk.damage {
            eprintln!(
                "warning: '{}': skipped damaged bytes {}..{} ({})",
                path.display(),
                d.at,
                d.resumed_at,
                d.why
            );
        }
        rec.damage = walk.damage;
        rec.frame_count = frames;
        rec.info = info.ok_or_else(|| {
            if !rec.complete {
                return ReadError::new(format!(
                    "'{}' is incomplete and holds no complete chunk: its run stopped before it wrote anything readable",
                    path.display()
                ));
            }
            ReadError::new(format!(
                "'{}' has no {TOPIC_RUN_INFO} message: not a run of this engine",
                path.display()
            ))
        })?;
        Ok(rec)
    }

    /// What the file's state is in one phrase, for listings.
    pub fn state(&self, frames: usize) -> String {
        match (self.complete, self.damage.len()) {
            (true, _) => "complete".into(),
            (false, 0) => format!(
                "incomplete, {frames} frames readable (the run did not finish the file: read up to its last complete chunk)"
            ),
            (false, n) => {
                format!("salvaged, {frames} frames readable ({n} damaged stretch(es) skipped)")
            }
        }
    }

    /// Calls `f(topic, data)` for every message in order until it returns
    /// false (the file was checked when it was opened).
    fn for_each_message<E>(
        &self,
        mut f: impl FnMut(&str, &[u8]) -> Result<bool, E>,
    ) -> Result<(), E> {
        scan::walk(&self.data, self.salvage, |topic, bytes| f(topic, bytes))?;
        Ok(())
    }

    /// Rows of `/diagnostics` (one per step).
    pub fn diagnostics_count(&self) -> Result<usize, ReadError> {
        let mut n = 0;
        self.for_each_message(|topic, _| {
            n += usize::from(topic == super::TOPIC_DIAGNOSTICS);
            Ok::<bool, ReadError>(true)
        })?;
        Ok(n)
    }

    /// A snapshot message's `decode`, its error naming the file.
    fn decoded<T>(
        &self,
        decode: fn(&[u8]) -> Result<T, String>,
        bytes: &[u8],
    ) -> Result<T, ReadError> {
        decode(bytes).map_err(|e| ReadError::new(format!("{}: {e}", self.path.display())))
    }

    /// Every snapshot message, decoded by `decode`, in order.
    fn each_snapshot<T>(
        &self,
        decode: fn(&[u8]) -> Result<T, String>,
    ) -> Result<Vec<T>, ReadError> {
        let mut out = Vec::new();
        self.for_each_message(|topic, bytes| {
            if topic == TOPIC_SNAPSHOT {
                out.push(self.decoded(decode, bytes)?);
            }
            Ok(true)
        })?;
        Ok(out)
    }

    /// Every snapshot's time, step and particle count (headers only).
    pub fn frame_headers(&self) -> Result<Vec<FrameHeader>, ReadError> {
        self.each_snapshot(Snapshot::decode_header)
    }

    /// Every snapshot, decoded.
    pub fn snapshots(&self) -> Result<Vec<Snapshot>, ReadError> {
        self.each_snapshot(Snapshot::decode)
    }

    /// Calls `f(index, snapshot)` for every snapshot in order, decoding one
    /// at a time (a long run's snapshots need not fit in memory together).
    /// `f`'s own error type only has to hold a [`ReadError`].
    pub fn for_each_snapshot<E: From<ReadError>>(
        &self,
        mut f: impl FnMut(usize, Snapshot) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut index = 0;
        self.for_each_message(|topic, bytes| {
            if topic == TOPIC_SNAPSHOT {
                let snap = Snapshot::decode(bytes)
                    .map_err(|e| ReadError::new(format!("{}: {e}", self.path.display())))?;
                f(index, self.usable(index, snap)?)?;
                index += 1;
            }
            Ok::<bool, E>(true)
        })?;
        Ok(())
    }

    /// A frame that holds a non-finite value (or h ≤ 0) cannot be used.
    fn usable(&self, index: usize, s: Snapshot) -> Result<Snapshot, ReadError> {
        match s.first_unusable() {
            None => Ok(s),
            Some((id, field)) => Err(ReadError::new(format!(
                "'{}' frame {index} (t = {:.6e}): particle id {id} has a non-finite or non-positive {field}; \
                 the frame cannot be used (choose an earlier one with --frame)",
                self.path.display(),
                s.time
            ))),
        }
    }

    /// The snapshots a `--frame` choice selects (each checked usable).
    pub fn frames(&self, choice: FrameChoice) -> Result<Vec<(usize, Snapshot)>, ReadError> {
        let chosen = self.frames_unchecked(choice)?;
        chosen
            .into_iter()
            .map(|(i, s)| Ok((i, self.usable(i, s)?)))
            .collect()
    }

    fn frames_unchecked(&self, choice: FrameChoice) -> Result<Vec<(usize, Snapshot)>, ReadError> {
        let n = self.frame_count;
        if n == 0 {
            return Err(ReadError::new(format!(
                "'{}' holds no snapshot",
                self.path.display()
            )));
        }
        let wanted = match choice {
            FrameChoice::All => return Ok(self.snapshots()?.into_iter().enumerate().collect()),
            FrameChoice::Last => n - 1,
            FrameChoice::Index(i) if i < n => i,
            FrameChoice::Index(i) => {
                return Err(ReadError::new(format!(
                    "--frame {i}: the recording has frames 0..{}",
                    n - 1
                )));
            }
        };
        // Only the chosen one is decoded: a long run's frames together need
        // not fit in memory (a 3e5 collapse's 40 frames took 14 GB).
        let (mut index, mut chosen) = (0, None);
        self.for_each_message(|topic, bytes| {
            if topic != TOPIC_SNAPSHOT {
                return Ok(true);
            }
            if index == wanted {
                chosen = Some(self.decoded(Snapshot::decode, bytes)?);
                return Ok(false);
            }
            index += 1;
            Ok::<bool, ReadError>(true)
        })?;
        let snap = chosen.ok_or_else(|| {
            ReadError::new(format!(
                "'{}' changed while it was read: frame {wanted} is gone",
                self.path.display()
            ))
        })?;
        Ok(vec![(wanted, snap)])
    }

    pub fn problem(&self) -> &str {
        self.info["problem"].as_str().unwrap_or("unknown")
    }

    /// The box of the run.
    pub fn domain(&self) -> Domain {
        let v = |k: &str| {
            let a = &self.info[k];
            glam::DVec3::new(
                a[0].as_f64().unwrap_or(0.0),
                a[1].as_f64().unwrap_or(0.0),
                a[2].as_f64().unwrap_or(0.0),
            )
        };
        let p = &self.info["periodic"];
        Domain {
            dim: self.info["dim"].as_u64().unwrap_or(2) as usize,
            lo: v("box_lo"),
            hi: v("box_hi"),
            periodic: [0, 1, 2].map(|a| p[a].as_bool().unwrap_or(false)),
        }
    }

    pub fn kernel(&self) -> KernelKind {
        self.info["kernel"]["number"]
            .as_i64()
            .and_then(KernelKind::from_number)
            .unwrap_or(KernelKind::Gaussian)
    }

    /// A parameter of the run, e.g. `param("Problem", "AngleDeg")`.
    pub fn param(&self, section: &str, key: &str) -> Option<f64> {
        self.info["params"][section][key].as_f64()
    }

    /// What a run resumed from frame `index` (its `snapshot`) starts with:
    /// the recorded parameters, read with the recorded problem's `schema`,
    /// and the state to restore. A library user resumes with
    /// `Simulation::new(problem, params)`, its plugins, then
    /// [`resume_from`](crate::run::Simulation::resume_from) and `run`.
    pub fn restore_point(
        &self,
        index: usize,
        snapshot: Snapshot,
        schema: &ParamSchema,
    ) -> Result<(Params, RestoreFrom), ReadError> {
        let state: RunState = serde_json::from_value(snapshot.restart.clone()).map_err(|_| {
            ReadError::new(format!(
                "frame {index} of '{}' carries no restart state",
                self.path.display()
            ))
        })?;
        let mut params = schema.defaults();
        let text = self.info["param_toml"].as_str().unwrap_or_default();
        schema
            .apply_toml(&mut params, text, &self.path.display().to_string())
            .map_err(|e| ReadError::new(e.to_string()))?;
        let from = RestoreFrom {
            snapshot,
            state,
            domain: self.domain(),
        };
        Ok((params, from))
    }
}
