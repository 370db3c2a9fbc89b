//! When a run writes its snapshots and which times its steps land on exactly:
//! `IO.OutputFileNumber` outputs evenly spaced to `Time.TEnd`, or one every
//! `IO.dNstepOutput` steps (then only TEnd is a landing).

use crate::params::Params;

#[derive(Clone, Copy, Debug)]
pub(crate) struct Cadence {
    t_end: f64,
    n_out: usize,
    every_steps: usize,
}

impl Cadence {
    pub(crate) fn of(params: &Params) -> Cadence {
        Cadence {
            t_end: params.f64("Time", "TEnd"),
            n_out: params.usize("IO", "OutputFileNumber"),
            every_steps: params.usize("IO", "dNstepOutput"),
        }
    }

    pub(crate) fn t_end(&self) -> f64 {
        self.t_end
    }

    fn by_steps(&self) -> bool {
        self.every_steps > 1
    }

    /// Time of output k (1-based).
    fn t_out(&self, k: usize) -> f64 {
        self.t_end * k as f64 / self.n_out as f64
    }

    /// Every time a step must land on, known before the first rate
    /// evaluation (for integrators that plan ahead).
    pub(crate) fn landings(&self) -> Vec<f64> {
        if self.by_steps() {
            vec![self.t_end]
        } else {
            (1..=self.n_out).map(|k| self.t_out(k)).collect()
        }
    }

    /// Index of the first output after t. A recorded output index counts the
    /// recorded TEnd and OutputFileNumber; a resumed run may change them.
    pub(crate) fn next_after(&self, t: f64) -> usize {
        (1..=self.n_out)
            .find(|&k| self.t_out(k) > t)
            .unwrap_or(self.n_out)
    }

    /// Whether t is at TEnd (to round-off).
    pub(crate) fn finished(&self, t: f64) -> bool {
        t >= self.t_end * (1.0 - 1e-12)
    }

    /// The time the next step must land on, with output `next_out` next.
    pub(crate) fn target(&self, next_out: usize) -> f64 {
        if self.by_steps() {
            self.t_end
        } else {
            self.t_out(next_out).min(self.t_end)
        }
    }

    /// Whether landing moves on to the next output index.
    pub(crate) fn counts_landings(&self) -> bool {
        !self.by_steps()
    }

    /// Whether the step that just ended (at `step`, time t, `landed` on its
    /// target or not) writes a snapshot.
    pub(crate) fn snapshot_due(&self, step: u64, t: f64, landed: bool) -> bool {
        if self.by_steps() {
            step.is_multiple_of(self.every_steps as u64) || self.finished(t)
        } else {
            landed
        }
    }
}

/// The step to take from t towards `target` when the physics asks for `dt`:
/// the remaining time if that is within reach (landing exactly), half of it
/// if one step would leave a sliver (unless the step is `exact`, which a
/// planning integrator needs as it is), else `dt`. Returns (step, landed).
pub(crate) fn step_towards(dt: f64, t: f64, target: f64, exact: bool) -> (f64, bool) {
    let remaining = target - t;
    // Within round-off of t itself (≈ 1e-16 t per step, summed) a step
    // lands: a relative test on `remaining` alone missed targets just
    // ahead after short steps (individual steps then had to take a
    // sliver of 1e-16).
    if dt >= remaining - 1e-12 * target.abs().max(remaining) {
        (remaining, true)
    } else if 2.0 * dt > remaining && !exact {
        // Two equal steps to the target rather than one step and a sliver.
        (0.5 * remaining, false)
    } else {
        (dt, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_land_on_the_target_without_slivers() {
        assert_eq!(step_towards(0.3, 0.0, 1.0, false), (0.3, false));
        assert_eq!(step_towards(0.6, 0.0, 1.0, false), (0.5, false));
        assert_eq!(step_towards(0.6, 0.0, 1.0, true), (0.6, false));
        assert_eq!(step_towards(1.2, 0.0, 1.0, false), (1.0, true));
        // Short of the target by round-off of t: lands.
        let (dt, landed) = step_towards(1e-3, 1.0 - 1e-3 - 1e-15, 1.0, false);
        assert!(landed && (dt - 1e-3).abs() < 1e-14);
    }
}
