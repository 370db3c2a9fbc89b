//! Reading a run's MCAP recording: its `/run/info` and its snapshots.

use crate::Failure;
use spmhd_engine::domain::Domain;
use spmhd_engine::kernels::KernelKind;
use spmhd_engine::recording::{Snapshot, TOPIC_RUN_INFO, TOPIC_SNAPSHOT};
use std::path::{Path, PathBuf};

/// A recording loaded into memory (the messages are decoded on demand). A
/// recording whose end is missing (a killed or running run) is read up to its
/// last complete chunk; `complete` tells which it was.
pub struct Recording {
    pub path: PathBuf,
    data: Vec<u8>,
    pub info: serde_json::Value,
    pub complete: bool,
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
    pub fn open(path: &Path) -> Result<Recording, Failure> {
        let data = std::fs::read(path).map_err(|e| {
            Failure::input(format!("cannot read recording '{}': {e}", path.display()))
        })?;
        let mut rec = Recording {
            path: path.to_path_buf(),
            data,
            info: serde_json::Value::Null,
            complete: true,
        };
        let mut info = None;
        rec.complete = rec.for_each_message(|topic, bytes| {
            if topic == TOPIC_RUN_INFO && info.is_none() {
                info = serde_json::from_slice(bytes).ok();
            }
            Ok(true)
        })?;
        rec.info = info.ok_or_else(|| {
            Failure::input(format!(
                "'{}' has no {TOPIC_RUN_INFO} message: not a run of this engine",
                path.display()
            ))
        })?;
        Ok(rec)
    }

    /// Calls `f(topic, data)` for every message in order until it returns
    /// false. Returns whether the file was read to its proper end; a file that
    /// breaks off after some messages is read up to the break.
    fn for_each_message(
        &self,
        mut f: impl FnMut(&str, &[u8]) -> Result<bool, Failure>,
    ) -> Result<bool, Failure> {
        let bad = |e: mcap::McapError| {
            Failure::input(format!(
                "'{}' is not a readable MCAP recording: {e}",
                self.path.display()
            ))
        };
        let stream = mcap::MessageStream::new_with_options(
            &self.data,
            mcap::read::Options::IgnoreEndMagic.into(),
        )
        .map_err(bad)?;
        let mut seen = 0usize;
        for m in stream {
            match m {
                Ok(m) => {
                    seen += 1;
                    if !f(&m.channel.topic, &m.data)? {
                        return Ok(true);
                    }
                }
                Err(_) if seen > 0 => return Ok(false),
                Err(e) => return Err(bad(e)),
            }
        }
        Ok(self.data.ends_with(mcap::MAGIC))
    }

    /// Rows of `/diagnostics` (one per step).
    pub fn diagnostics_count(&self) -> Result<usize, Failure> {
        let mut n = 0;
        self.for_each_message(|topic, _| {
            n += usize::from(topic == spmhd_engine::recording::TOPIC_DIAGNOSTICS);
            Ok(true)
        })?;
        Ok(n)
    }

    /// Every snapshot, decoded.
    pub fn snapshots(&self) -> Result<Vec<Snapshot>, Failure> {
        let mut out = Vec::new();
        self.for_each_message(|topic, bytes| {
            if topic == TOPIC_SNAPSHOT {
                out.push(
                    Snapshot::decode(bytes)
                        .map_err(|e| Failure::input(format!("{}: {e}", self.path.display())))?,
                );
            }
            Ok(true)
        })?;
        Ok(out)
    }

    /// Calls `f(index, snapshot)` for every snapshot in order, decoding one
    /// at a time (a long run's snapshots need not fit in memory together).
    pub fn for_each_snapshot(
        &self,
        mut f: impl FnMut(usize, Snapshot) -> Result<(), Failure>,
    ) -> Result<(), Failure> {
        let mut index = 0;
        self.for_each_message(|topic, bytes| {
            if topic == TOPIC_SNAPSHOT {
                let snap = Snapshot::decode(bytes)
                    .map_err(|e| Failure::input(format!("{}: {e}", self.path.display())))?;
                f(index, snap)?;
                index += 1;
            }
            Ok(true)
        })?;
        Ok(())
    }

    /// The snapshots a `--frame` choice selects.
    pub fn frames(&self, choice: FrameChoice) -> Result<Vec<(usize, Snapshot)>, Failure> {
        let all = self.snapshots()?;
        let n = all.len();
        if n == 0 {
            return Err(Failure::input(format!(
                "'{}' holds no snapshot",
                self.path.display()
            )));
        }
        Ok(match choice {
            FrameChoice::All => all.into_iter().enumerate().collect(),
            FrameChoice::Last => vec![(n - 1, all.into_iter().last().unwrap())],
            FrameChoice::Index(i) if i < n => vec![(i, all.into_iter().nth(i).unwrap())],
            FrameChoice::Index(i) => {
                return Err(Failure::input(format!(
                    "--frame {i}: the recording has frames 0..{}",
                    n - 1
                )));
            }
        })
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
}
