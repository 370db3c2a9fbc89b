//! The ranks of this process's run under `mpiexec` (feature `mpi`); without
//! the feature, or on one rank, a run is one process.

use crate::Failure;
use spmhd_engine::ranks::Ranks;
use std::sync::OnceLock;

static RANKS: OnceLock<Ranks> = OnceLock::new();

/// The run's ranks, when it has several.
pub fn ranks() -> Option<&'static Ranks> {
    RANKS.get().filter(|r| r.size() > 1)
}

/// Whether this process writes and prints (rank 0, or a run of one process).
pub fn is_first() -> bool {
    ranks().is_none_or(|r| r.rank() == 0)
}

#[cfg(not(feature = "mpi"))]
/// The launcher's rank count, from the environment of MPICH's Hydra or of
/// Open MPI (1 when not launched by `mpiexec`).
fn launched_ranks() -> usize {
    ["PMI_SIZE", "OMPI_COMM_WORLD_SIZE"]
        .iter()
        .find_map(|k| std::env::var(k).ok()?.parse().ok())
        .unwrap_or(1)
}

/// What keeps MPI initialised while the process runs.
pub struct Started {
    #[cfg(feature = "mpi")]
    _universe: Option<spmhd_engine::ranks::mpi::Universe>,
}

/// Joins the ranks of `mpiexec`, if launched by it. Without the `mpi`
/// feature a launch on several ranks is refused: each process would run the
/// whole problem alone.
pub fn start() -> Result<Started, Failure> {
    #[cfg(feature = "mpi")]
    {
        let started = spmhd_engine::ranks::mpi::initialise();
        let universe = started.map(|(u, r)| {
            let _ = RANKS.set(r);
            u
        });
        if let Some(r) = ranks() {
            // MPICH names a rank that died by its PID: say which is which.
            let pids = r.gather(&[std::process::id() as u64]);
            if r.rank() == 0 {
                let list: Vec<String> = pids
                    .iter()
                    .enumerate()
                    .map(|(k, p)| format!("rank {k}: pid {p}"))
                    .collect();
                eprintln!("engine: {} ranks ({})", r.size(), list.join(", "));
            }
        }
        Ok(Started {
            _universe: universe,
        })
    }
    #[cfg(not(feature = "mpi"))]
    {
        let n = launched_ranks();
        if n > 1 {
            return Err(Failure::input(format!(
                "launched on {n} ranks, but this engine was built without the `mpi` feature \
                 (build it with `cargo build --release --features mpi`, or run one process)"
            )));
        }
        Ok(Started {})
    }
}
