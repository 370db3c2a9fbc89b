//! The ranks of a distributed run and how they talk: a [`Transport`] moves
//! bytes between them (MPI in `mpi`, built with the feature of that name;
//! threads of one process in [`threads`]), and [`Ranks`] is the resource through which the rest of the
//! engine reaches it. A run without the resource is one rank.
//!
//! Only two collective operations are needed, and everything else (key
//! gathers, reductions, halo parcels) is built on them, so a new transport
//! implements two functions.

#[cfg(feature = "mpi")]
pub mod mpi;
pub mod threads;

use crate::exact_sum::ExactSum;
use bevy_ecs::prelude::*;
use std::sync::Arc;

/// Collective byte exchange among the ranks of a run. Every rank must make
/// the same calls in the same order.
pub trait Transport: Send + Sync {
    fn rank(&self) -> usize;
    fn size(&self) -> usize;
    /// Sends `parcels[r]` to rank r and returns what each rank sent here, by
    /// rank (`parcels.len()` must be `size()`).
    fn all_to_all(&self, parcels: &[Vec<u8>]) -> Vec<Vec<u8>>;
    /// Every rank's `local` bytes, by rank, on every rank.
    fn all_gather(&self, local: &[u8]) -> Vec<Vec<u8>>;
    /// What this rank's collective calls have cost so far (none counted
    /// unless the transport is [`Metered`]).
    fn traffic(&self) -> Traffic {
        Traffic::default()
    }
}

/// The cost of one rank's collective calls: how many, the bytes it sent to
/// other ranks, and the wall seconds spent in them (waiting for the slowest
/// rank included: the load imbalance shows up here too).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Traffic {
    pub calls: u64,
    pub bytes_sent: u64,
    pub seconds: f64,
}

/// A transport that counts its [`Traffic`].
pub struct Metered {
    inner: Box<dyn Transport>,
    counted: std::sync::Mutex<Traffic>,
}

impl Metered {
    pub fn ranks(inner: impl Transport + 'static) -> Ranks {
        Ranks(Arc::new(Metered {
            inner: Box::new(inner),
            counted: Default::default(),
        }))
    }

    fn count<T>(&self, bytes: usize, call: impl FnOnce() -> T) -> T {
        let t0 = std::time::Instant::now();
        let out = call();
        let mut c = self.counted.lock().expect("the meter is never poisoned");
        c.calls += 1;
        c.bytes_sent += bytes as u64;
        c.seconds += t0.elapsed().as_secs_f64();
        out
    }
}

impl Transport for Metered {
    fn rank(&self) -> usize {
        self.inner.rank()
    }

    fn size(&self) -> usize {
        self.inner.size()
    }

    fn all_to_all(&self, parcels: &[Vec<u8>]) -> Vec<Vec<u8>> {
        let me = self.rank();
        let bytes = parcels
            .iter()
            .enumerate()
            .filter(|(r, _)| *r != me)
            .map(|(_, p)| p.len())
            .sum();
        self.count(bytes, || self.inner.all_to_all(parcels))
    }

    fn all_gather(&self, local: &[u8]) -> Vec<Vec<u8>> {
        let bytes = local.len() * (self.size() - 1);
        self.count(bytes, || self.inner.all_gather(local))
    }

    fn traffic(&self) -> Traffic {
        *self.counted.lock().expect("the meter is never poisoned")
    }
}

/// The run's ranks (absent: one rank, the whole run in this process).
#[derive(Resource, Clone)]
pub struct Ranks(pub Arc<dyn Transport>);

/// A value that crosses between ranks as little-endian bytes.
pub trait Wire: Copy {
    const BYTES: usize;
    fn put(self, out: &mut Vec<u8>);
    fn take(bytes: &[u8]) -> Self;
}

macro_rules! wire_number {
    ($($t:ty),*) => {$(
        impl Wire for $t {
            const BYTES: usize = std::mem::size_of::<$t>();
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn take(bytes: &[u8]) -> Self {
                <$t>::from_le_bytes(bytes.try_into().expect("a value's width"))
            }
        }
    )*};
}
wire_number!(u8, u32, u64, i64, f64);

/// The bytes of a slice of values.
pub fn to_wire<T: Wire>(values: &[T]) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * T::BYTES);
    values.iter().for_each(|v| v.put(&mut out));
    out
}

/// The values of bytes made by [`to_wire`].
pub fn from_wire<T: Wire>(bytes: &[u8]) -> Vec<T> {
    bytes.chunks_exact(T::BYTES).map(T::take).collect()
}

impl Ranks {
    pub fn rank(&self) -> usize {
        self.0.rank()
    }

    pub fn size(&self) -> usize {
        self.0.size()
    }

    /// Every rank's `local` values, concatenated in rank order.
    pub fn gather<T: Wire>(&self, local: &[T]) -> Vec<T> {
        self.0
            .all_gather(&to_wire(local))
            .iter()
            .flat_map(|b| from_wire::<T>(b))
            .collect()
    }

    /// The smallest of every rank's `x` (exact: any order gives the same bits).
    pub fn min(&self, x: f64) -> f64 {
        self.gather(&[x]).into_iter().fold(f64::INFINITY, f64::min)
    }

    /// The largest of every rank's `x`.
    pub fn max(&self, x: f64) -> f64 {
        self.gather(&[x])
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The sum of every rank's count.
    pub fn total(&self, n: u64) -> u64 {
        self.gather(&[n]).into_iter().sum()
    }

    /// The exact totals over the ranks of each rank's `sums`, rounded once:
    /// the same bits as one process summing every term.
    pub fn exact_sums(&self, sums: &[ExactSum]) -> Vec<f64> {
        let (limbs, special): (Vec<Vec<i64>>, Vec<f64>) =
            sums.iter().map(ExactSum::to_parts).unzip();
        let width = limbs.first().map_or(0, Vec::len);
        let all_limbs = self.gather(&limbs.concat());
        let all_special = self.gather(&special);
        (0..sums.len())
            .map(|k| {
                let mut total = ExactSum::new();
                for r in 0..self.size() {
                    let at = (r * sums.len() + k) * width;
                    total.merge(&ExactSum::from_parts(
                        &all_limbs[at..at + width],
                        all_special[r * sums.len() + k],
                    ));
                }
                total.value()
            })
            .collect()
    }

    /// Whether every rank's `ok` is true.
    pub fn all(&self, ok: bool) -> bool {
        self.gather(&[ok as u8]).into_iter().all(|b| b == 1)
    }

    /// This rank's traffic so far.
    pub fn traffic(&self) -> Traffic {
        self.0.traffic()
    }
}

/// Reductions over the ranks for systems: the value itself when the run
/// has one rank.
#[derive(bevy_ecs::system::SystemParam)]
pub struct AllRanks<'w> {
    ranks: Option<Res<'w, Ranks>>,
}

impl AllRanks<'_> {
    pub fn ranks(&self) -> Option<&Ranks> {
        self.ranks.as_deref().filter(|r| r.size() > 1)
    }

    pub fn min(&self, x: f64) -> f64 {
        self.ranks().map_or(x, |r| r.min(x))
    }

    pub fn max(&self, x: f64) -> f64 {
        self.ranks().map_or(x, |r| r.max(x))
    }

    /// Whether every rank's `ok` is true.
    pub fn all(&self, ok: bool) -> bool {
        self.ranks().map_or(ok, |r| r.all(ok))
    }

    /// The exact sum of every rank's terms (the same bits however the terms
    /// are split between ranks, or ordered).
    pub fn sum(&self, terms: impl IntoIterator<Item = f64>) -> f64 {
        self.total(&terms.into_iter().collect())
    }

    /// The value of every rank's `sum` added exactly.
    pub fn total(&self, sum: &ExactSum) -> f64 {
        match self.ranks() {
            Some(r) => r.exact_sums(std::slice::from_ref(sum))[0],
            None => sum.value(),
        }
    }
}

#[cfg(test)]
mod tests;
