//! Ranks over MPI (feature `mpi`): the [`Transport`] of `mpiexec` runs.

use super::{Metered, Ranks, Transport};
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

pub use mpi::environment::Universe;

/// A communicator's ranks.
pub struct MpiRanks {
    comm: SimpleCommunicator,
}

// SAFETY: MPI is initialised with `MPI_THREAD_SERIALIZED` ([`initialise`])
// and the engine makes its collective calls from the thread that runs the
// schedule, one at a time; the handle itself is a plain identifier.
unsafe impl Send for MpiRanks {}
unsafe impl Sync for MpiRanks {}

impl MpiRanks {
    /// The communicator's ranks, with their traffic counted.
    pub fn ranks(comm: SimpleCommunicator) -> Ranks {
        Metered::ranks(MpiRanks { comm })
    }
}

/// Offsets of parts of the given lengths laid end to end.
fn displacements(counts: &[i32]) -> Vec<i32> {
    counts
        .iter()
        .scan(0, |at, &c| {
            let d = *at;
            *at += c;
            Some(d)
        })
        .collect()
}

/// The parts of `all` laid out by `counts` at `displs`.
fn split(all: &[u8], counts: &[i32], displs: &[i32]) -> Vec<Vec<u8>> {
    displs
        .iter()
        .zip(counts)
        .map(|(&at, &len)| all[at as usize..(at + len) as usize].to_vec())
        .collect()
}

impl Transport for MpiRanks {
    fn rank(&self) -> usize {
        self.comm.rank() as usize
    }

    fn size(&self) -> usize {
        self.comm.size() as usize
    }

    /// One `MPI_Alltoall` of the byte counts, one `MPI_Alltoallv` of the
    /// bytes (counts are i32: a parcel < 2 GiB).
    fn all_to_all(&self, parcels: &[Vec<u8>]) -> Vec<Vec<u8>> {
        let size = self.size();
        let send_counts: Vec<i32> = parcels.iter().map(|p| p.len() as i32).collect();
        let mut recv_counts = vec![0i32; size];
        self.comm
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let (send_displs, recv_displs) = (displacements(&send_counts), displacements(&recv_counts));
        let sent = parcels.concat();
        let mut received = vec![0u8; recv_counts.iter().map(|&c| c as usize).sum()];
        self.comm.all_to_all_varcount_into(
            &Partition::new(&sent[..], &send_counts[..], &send_displs[..]),
            &mut PartitionMut::new(&mut received[..], &recv_counts[..], &recv_displs[..]),
        );
        split(&received, &recv_counts, &recv_displs)
    }

    /// One `MPI_Allgather` of the byte counts, one `MPI_Allgatherv`.
    fn all_gather(&self, local: &[u8]) -> Vec<Vec<u8>> {
        let mut counts = vec![0i32; self.size()];
        self.comm
            .all_gather_into(&(local.len() as i32), &mut counts[..]);
        let displs = displacements(&counts);
        let mut all = vec![0u8; counts.iter().map(|&c| c as usize).sum()];
        self.comm.all_gather_varcount_into(
            local,
            &mut PartitionMut::new(&mut all[..], &counts[..], &displs[..]),
        );
        split(&all, &counts, &displs)
    }
}

/// Initialises MPI for the process (calls may come from any one thread at a
/// time: the schedule may run on a worker of a thread pool) and returns the
/// world's ranks, with the guard that finalises MPI when dropped; None if
/// MPI was initialised already or cannot be. A panic then ends every rank.
pub fn initialise() -> Option<(mpi::environment::Universe, Ranks)> {
    let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Serialized)?;
    let ranks = MpiRanks::ranks(universe.world());
    abort_on_panic();
    Some((universe, ranks))
}

/// Makes a panic on any rank end every rank (MPI_Abort), instead of leaving
/// the others waiting in a collective call for ever.
pub fn abort_on_panic() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        report(info);
        // SAFETY: MPI is initialised (the hook is set after `mpi::initialize`),
        // and MPI_Abort may be called from any thread.
        unsafe {
            mpi::ffi::MPI_Abort(mpi::ffi::RSMPI_COMM_WORLD, 101);
        }
    }));
}
