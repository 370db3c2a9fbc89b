//! Ranks as threads of one process: the [`Transport`] of tests and of runs
//! that want the distributed code path without MPI. Each rank's thread holds
//! its own `World`; the exchanges meet in a shared mailbox.

use super::{Metered, Ranks, Transport};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// How long a rank waits for the others in one exchange before it gives up
/// (a rank that died would otherwise leave the rest waiting for ever).
const PATIENCE: Duration = Duration::from_secs(120);

struct Mailbox {
    /// parcels[src][dst] of the exchange under way.
    parcels: Vec<Option<Vec<Vec<u8>>>>,
    posted: usize,
    taken: usize,
}

struct Shared {
    size: usize,
    mailbox: Mutex<Mailbox>,
    changed: Condvar,
}

/// One rank of a set of threads made by [`ThreadRanks::set`].
pub struct ThreadRanks {
    rank: usize,
    shared: Arc<Shared>,
}

impl ThreadRanks {
    /// The [`Ranks`] of `size` ranks, one to hand to each thread.
    pub fn set(size: usize) -> Vec<Ranks> {
        assert!(size > 0, "a run needs at least one rank");
        let shared = Arc::new(Shared {
            size,
            mailbox: Mutex::new(Mailbox {
                parcels: vec![None; size],
                posted: 0,
                taken: 0,
            }),
            changed: Condvar::new(),
        });
        (0..size)
            .map(|rank| {
                Metered::ranks(ThreadRanks {
                    rank,
                    shared: shared.clone(),
                })
            })
            .collect()
    }

    fn wait_until(
        &self,
        what: &str,
        ready: impl Fn(&Mailbox) -> bool,
    ) -> std::sync::MutexGuard<'_, Mailbox> {
        let s = &self.shared;
        let (guard, timeout) = s
            .changed
            .wait_timeout_while(
                s.mailbox
                    .lock()
                    .expect("another rank panicked in an exchange"),
                PATIENCE,
                |m| !ready(m),
            )
            .expect("another rank panicked in an exchange");
        assert!(
            !timeout.timed_out(),
            "rank {} of {} waited {} s for the others to {what}",
            self.rank,
            s.size,
            PATIENCE.as_secs()
        );
        guard
    }
}

impl Transport for ThreadRanks {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.shared.size
    }

    fn all_to_all(&self, parcels: &[Vec<u8>]) -> Vec<Vec<u8>> {
        let n = self.shared.size;
        assert_eq!(parcels.len(), n, "one parcel per rank");
        // Wait until the last exchange is drained, then post.
        let mut m = self.wait_until("finish the last exchange", |m| m.posted < n);
        m.parcels[self.rank] = Some(parcels.to_vec());
        m.posted += 1;
        self.shared.changed.notify_all();
        drop(m);
        let mut m = self.wait_until("post their parcels", |m| m.posted == n);
        let mine = (0..n)
            .map(|src| std::mem::take(&mut m.parcels[src].as_mut().expect("posted")[self.rank]))
            .collect();
        m.taken += 1;
        if m.taken == n {
            m.parcels.iter_mut().for_each(|p| *p = None);
            m.posted = 0;
            m.taken = 0;
            self.shared.changed.notify_all();
        }
        mine
    }

    fn all_gather(&self, local: &[u8]) -> Vec<Vec<u8>> {
        self.all_to_all(&vec![local.to_vec(); self.shared.size])
    }
}
