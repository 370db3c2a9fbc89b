//! Cutting the Morton curve into one key range per rank, balanced by work.

/// Rank r holds the particles whose key lies in `[cuts[r], cuts[r + 1])`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Decomposition {
    cuts: Vec<u64>,
}

impl Decomposition {
    /// Cuts the curve so that each of `ranks` ranks holds about the same sum of
    /// `work` (per particle, e.g. its pair count times whether it is active):
    /// rank r starts at the first particle, in key order, whose preceding work
    /// reaches r/ranks of the total. Particles with equal keys stay together.
    /// The result does not depend on the order of the particles given (so
    /// not on which rank held which, when they were gathered from ranks).
    pub fn balanced(keys: &[u64], work: &[f64], ranks: usize) -> Decomposition {
        assert_eq!(keys.len(), work.len(), "one work figure per key");
        let ranks = ranks.max(1);
        let order = key_order(keys, work);
        let total: f64 = order.iter().map(|&i| work[i as usize]).sum();
        let mut cuts = vec![0u64; ranks + 1];
        cuts[ranks] = u64::MAX;
        let mut done = 0.0;
        let mut r = 1;
        for &i in &order {
            while r < ranks && done >= total * r as f64 / ranks as f64 {
                cuts[r] = keys[i as usize].max(cuts[r - 1]);
                r += 1;
            }
            done += work[i as usize];
        }
        // Ranks left without work (fewer particles than ranks) start at the end.
        for c in cuts.iter_mut().take(ranks).skip(r) {
            *c = u64::MAX;
        }
        Decomposition { cuts }
    }

    pub fn ranks(&self) -> usize {
        self.cuts.len() - 1
    }

    /// The rank holding key `k`.
    pub fn rank_of(&self, k: u64) -> usize {
        // The last rank whose range starts at or before k.
        self.cuts[1..self.ranks()].partition_point(|&c| c <= k)
    }

    /// Each rank's summed work, in key order.
    pub fn work_per_rank(&self, keys: &[u64], work: &[f64]) -> Vec<f64> {
        let order = key_order(keys, work);
        self.work_by_rank(order.iter().map(|&i| (keys[i as usize], work[i as usize])))
    }

    /// Each rank's summed work of `(key, work)` pairs, in the order given.
    pub fn work_by_rank(&self, pairs: impl Iterator<Item = (u64, f64)>) -> Vec<f64> {
        let mut sums = vec![0.0; self.ranks()];
        for (k, w) in pairs {
            sums[self.rank_of(k)] += w;
        }
        sums
    }

    /// The largest rank's work over the mean (1: perfectly balanced).
    pub fn imbalance(&self, keys: &[u64], work: &[f64]) -> f64 {
        let sums = self.work_per_rank(keys, work);
        let mean = sums.iter().sum::<f64>() / sums.len() as f64;
        if mean > 0.0 {
            sums.iter().cloned().fold(0.0, f64::max) / mean
        } else {
            1.0
        }
    }
}

/// Particle indices in key order. Ties break by work, so that a sum over
/// this order is the same whatever order the particles came in (tied ones
/// with equal work add the same numbers in any order).
fn key_order(keys: &[u64], work: &[f64]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..keys.len() as u32).collect();
    order.sort_by_key(|&i| (keys[i as usize], work[i as usize].to_bits(), i));
    order
}
