//! A run's output folder (`IO.OutDir`) and the files it writes there:
//! `RunName.mcap`, `RunName.log`, `Energy.dat`, `effective_param.toml`,
//! `summary.json`.
//!
//! A folder holds one run. While a run writes, it holds an exclusive lock on
//! `OutDir/.engine.lock` (a second engine into the folder is refused). A run
//! that replaces an earlier one (`--overwrite`) writes into
//! `OutDir/.incoming_RunName/` and moves its files into place when it ends
//! (at TEnd, on a clean interrupt or on an unstable stop), so until then the
//! earlier run stays whole; a run killed before it ends leaves the earlier run
//! and its own unfinished files in that folder.

use crate::diagnostics::EnergyReport;
use crate::params::Params;
use crate::recording::{EnergyLog, RecordingWriter};
use crate::run_error::RunError;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The name of the lock file in an output folder.
pub const LOCK_FILE: &str = ".engine.lock";

/// The files of a run besides its recording, in the order they are moved
/// into place (summary last: it says the run ended).
const SIDE_FILES: [&str; 3] = ["Energy.dat", "effective_param.toml", "summary.json"];

fn io(path: &Path, e: std::io::Error) -> RunError {
    let hint = if e.raw_os_error() == Some(libc::ENOSPC) {
        "; the disk is full, the files written so far are kept"
    } else {
        ""
    };
    RunError::Io(format!("cannot write {}: {e}{hint}", path.display()))
}

/// The output folder of a run, locked, with its conflicts checked: what a run
/// takes before its (possibly long) set-up.
pub(crate) struct Claim {
    dir: PathBuf,
    run_name: String,
    /// Where the files are written: `dir`, or the staging folder when an
    /// earlier run's files are being replaced.
    write_dir: PathBuf,
    lock: Option<(File, PathBuf)>,
    /// The folder did not exist before this run.
    created_dir: bool,
    /// No file written yet (a failed set-up leaves nothing behind).
    pristine: bool,
}

impl Claim {
    pub(crate) fn take(params: &Params, overwrite: bool) -> Result<Claim, RunError> {
        let dir = PathBuf::from(params.str("IO", "OutDir"));
        let run_name = params.str("IO", "RunName").to_string();
        check_run_name(&run_name)?;
        let created_dir = !dir.exists();
        std::fs::create_dir_all(&dir)
            .map_err(|e| RunError::Io(format!("cannot create IO.OutDir {}: {e}", dir.display())))?;
        let lock_path = dir.join(LOCK_FILE);
        let mut claim = Claim {
            write_dir: dir.clone(),
            dir,
            run_name,
            lock: None,
            created_dir,
            pristine: true,
        };
        let mut lock = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&lock_path)
            .map_err(|e| io(&lock_path, e))?;
        if lock.try_lock().is_err() {
            let holder = std::fs::read_to_string(&lock_path).unwrap_or_default();
            let holder = holder.trim();
            return Err(RunError::Setup(format!(
                "{} is in use by another engine (pid {}): one run writes into a folder at a time; \
                 wait for it or use another IO.OutDir",
                claim.dir.display(),
                if holder.is_empty() { "unknown" } else { holder }
            )));
        }
        lock.set_len(0).map_err(|e| io(&lock_path, e))?;
        writeln!(lock, "{}", std::process::id()).map_err(|e| io(&lock_path, e))?;
        claim.lock = Some((lock, lock_path));
        claim.check_folder(overwrite)?;
        Ok(claim)
    }

    fn recording_path(&self, dir: &Path) -> PathBuf {
        dir.join(format!("{}.mcap", self.run_name))
    }

    fn log_path(&self, dir: &Path) -> PathBuf {
        dir.join(format!("{}.log", self.run_name))
    }

    fn staging_dir(&self) -> PathBuf {
        self.dir.join(format!(".incoming_{}", self.run_name))
    }

    /// A folder holds one run: another run's files are never touched, and
    /// this run's own earlier files only with `overwrite`.
    fn check_folder(&mut self, overwrite: bool) -> Result<(), RunError> {
        if let Some(other) = other_run_in(&self.dir, &self.run_name) {
            return Err(RunError::Setup(format!(
                "{} holds the files of another run ({other}): a folder holds one run, \
                 so IO.RunName {} would replace its Energy.dat and summary.json; use another IO.OutDir",
                self.dir.display(),
                self.run_name
            )));
        }
        let mcap = self.recording_path(&self.dir);
        let existing: Vec<PathBuf> = [mcap.clone(), self.log_path(&self.dir)]
            .into_iter()
            .chain(SIDE_FILES.iter().map(|f| self.dir.join(f)))
            .filter(|p| p.exists())
            .collect();
        if existing.is_empty() {
            return Ok(());
        }
        if !overwrite {
            let what = if mcap.exists() {
                format!(
                    "{} exists: refusing to overwrite a recording",
                    mcap.display()
                )
            } else {
                format!(
                    "{} holds a run's files ({}): refusing to overwrite them",
                    self.dir.display(),
                    existing[0]
                        .file_name()
                        .unwrap_or_default()
                        .to_string_lossy()
                )
            };
            return Err(RunError::Setup(format!(
                "{what} (use --overwrite, or another IO.OutDir)"
            )));
        }
        // Replace: write beside the earlier run and move in at the end. The
        // unfinished files of an earlier killed --overwrite go.
        let staging = self.staging_dir();
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| io(&staging, e))?;
        }
        self.write_dir = staging;
        Ok(())
    }

    /// Creates the run's files (after its set-up succeeded).
    pub(crate) fn open(
        mut self,
        info: &serde_json::Value,
        params: &Params,
        report0: &EnergyReport,
    ) -> Result<RunFiles, RunError> {
        self.pristine = false;
        let w = self.write_dir.clone();
        std::fs::create_dir_all(&w).map_err(|e| io(&w, e))?;
        let mcap_path = self.recording_path(&w);
        let recording = RecordingWriter::create(&mcap_path, info).map_err(|e| io(&mcap_path, e))?;
        // The effective parameters beside the outputs: `engine --param` reruns
        // them, and an archived run folder keeps them without its recording.
        let toml_path = w.join("effective_param.toml");
        std::fs::write(&toml_path, params.to_toml()).map_err(|e| io(&toml_path, e))?;
        let energy_path = w.join("Energy.dat");
        let energy = EnergyLog::create(&energy_path, report0).map_err(|e| io(&energy_path, e))?;
        let log_path = self.log_path(&w);
        let log = File::create(&log_path).map_err(|e| io(&log_path, e))?;
        Ok(RunFiles {
            claim: self,
            recording,
            energy,
            log,
            last_snapshot_step: None,
        })
    }

    /// Moves a staged run's files into place (the earlier run's go).
    fn move_into_place(&self) -> Result<(), RunError> {
        if self.write_dir == self.dir {
            return Ok(());
        }
        let named = [
            (
                self.recording_path(&self.write_dir),
                self.recording_path(&self.dir),
            ),
            (self.log_path(&self.write_dir), self.log_path(&self.dir)),
        ];
        let sides = SIDE_FILES
            .iter()
            .map(|f| (self.write_dir.join(f), self.dir.join(f)));
        for (from, to) in named.into_iter().chain(sides) {
            if from.exists() {
                std::fs::rename(&from, &to).map_err(|e| io(&to, e))?;
            } else if to.exists() {
                // The earlier run's file has no counterpart (an unstable stop
                // writes no summary): it must not pass for the new run's.
                std::fs::remove_file(&to).map_err(|e| io(&to, e))?;
            }
        }
        std::fs::remove_dir(&self.write_dir).map_err(|e| io(&self.write_dir, e))
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        // A run that failed before writing leaves no folder it made.
        if let Some((lock, path)) = self.lock.take()
            && self.pristine
            && self.created_dir
        {
            let _ = std::fs::remove_file(&path);
            drop(lock);
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

/// A `RunName` names files inside `OutDir`: no separators, no `..`, nothing
/// a file system refuses.
fn check_run_name(name: &str) -> Result<(), RunError> {
    let bad = if name.is_empty() {
        Some("it is empty")
    } else if name.contains('/') || name.contains('\\') {
        Some("it holds a path separator (the folder is IO.OutDir)")
    } else if name == "." || name == ".." || name.starts_with('.') {
        Some("it starts with '.'")
    } else if name.chars().any(|c| c.is_control()) {
        Some("it holds a control character")
    } else if name.len() > 200 {
        Some("it is longer than 200 bytes")
    } else {
        None
    };
    match bad {
        Some(why) => Err(RunError::Setup(format!(
            "IO.RunName '{}': {why}; use letters, digits, '-', '_' and '.'",
            name.escape_default().take(60).collect::<String>()
        ))),
        None => Ok(()),
    }
}

/// The name of another run whose files are in `dir`: a recording of another
/// name, or an effective_param.toml with another IO.RunName.
fn other_run_in(dir: &Path, run_name: &str) -> Option<String> {
    let entries = std::fs::read_dir(dir).ok()?;
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "mcap")
            && p.file_stem().is_some_and(|s| s != run_name)
        {
            return Some(p.file_name()?.to_string_lossy().into_owned());
        }
    }
    let text = std::fs::read_to_string(dir.join("effective_param.toml")).ok()?;
    let doc: toml::Table = text.parse().ok()?;
    let recorded = doc.get("IO")?.get("RunName")?.as_str()?;
    (recorded != run_name).then(|| format!("IO.RunName {recorded} in effective_param.toml"))
}

/// A run's open files.
pub(crate) struct RunFiles {
    claim: Claim,
    recording: RecordingWriter,
    energy: EnergyLog,
    /// `RunName.log`, unbuffered: a line is on disk when the run has said it.
    log: File,
    /// The step of the last snapshot written (a stop right after one writes
    /// no second copy of it).
    last_snapshot_step: Option<u64>,
}

impl RunFiles {
    /// The folder the files end up in.
    pub(crate) fn dir(&self) -> &Path {
        &self.claim.dir
    }

    fn energy_path(&self) -> PathBuf {
        self.claim.write_dir.join("Energy.dat")
    }

    fn mcap_path(&self) -> PathBuf {
        self.claim.recording_path(&self.claim.write_dir)
    }

    pub(crate) fn energy_row(&mut self, t: f64, dt: f64, r: &EnergyReport) -> Result<(), RunError> {
        let path = self.energy_path();
        self.energy.row(t, dt, r).map_err(|e| io(&path, e))
    }

    /// Appends a line to `RunName.log`.
    pub(crate) fn log(&mut self, line: &str) -> Result<(), RunError> {
        writeln!(self.log, "{line}").map_err(|e| io(&self.claim.log_path(&self.claim.write_dir), e))
    }

    pub(crate) fn diagnostics(&mut self, t: f64, row: &serde_json::Value) -> Result<(), RunError> {
        let path = self.mcap_path();
        self.recording.diagnostics(t, row).map_err(|e| io(&path, e))
    }

    /// Writes a snapshot and flushes `Energy.dat` with it.
    pub(crate) fn snapshot(&mut self, s: &crate::recording::Snapshot) -> Result<(), RunError> {
        if self.last_snapshot_step == Some(s.step) {
            return Ok(());
        }
        self.last_snapshot_step = Some(s.step);
        let path = self.mcap_path();
        self.recording.snapshot(s).map_err(|e| io(&path, e))?;
        let path = self.energy_path();
        self.energy.flush().map_err(|e| io(&path, e))
    }

    /// Closes the files and moves them into place; `summary` is written
    /// when the run reached an end it can summarise.
    pub(crate) fn finish(
        self,
        summary: Option<&serde_json::Map<String, serde_json::Value>>,
    ) -> Result<(), RunError> {
        let (energy_path, mcap_path) = (self.energy_path(), self.mcap_path());
        let RunFiles {
            claim,
            recording,
            mut energy,
            ..
        } = self;
        energy.flush().map_err(|e| io(&energy_path, e))?;
        recording.finish().map_err(|e| io(&mcap_path, e))?;
        if let Some(json) = summary {
            let path = claim.write_dir.join("summary.json");
            let text = serde_json::to_string_pretty(json).expect("summary serialises");
            std::fs::write(&path, text + "\n").map_err(|e| io(&path, e))?;
        }
        claim.move_into_place()
    }
}
