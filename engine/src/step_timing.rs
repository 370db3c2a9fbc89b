//! Wall time spent in each [`StepSet`] over the run: a stamp system sits
//! between every two consecutive sets (the `Step` schedule runs its sets one
//! after another, so the time between two stamps is the set's own), and the
//! totals go into `summary.json` as `step_set_seconds`. Cheap: one clock read
//! per set per step. On several ranks each set's seconds inside collective
//! calls (waits for the slowest rank included) are charged too.

use crate::ranks::Ranks;
use crate::schedule::{Step, StepSet};
use bevy_app::App;
use bevy_ecs::prelude::*;
use std::time::Instant;

/// Seconds spent in each set, in [`StepSet::ORDER`].
#[derive(Resource, Clone, Debug, Default)]
pub struct StepTimings {
    pub seconds: [f64; StepSet::ORDER.len()],
    /// Of `seconds`, those inside the ranks' collective calls.
    pub collective: [f64; StepSet::ORDER.len()],
    last: Option<(Instant, f64)>,
}

impl StepTimings {
    /// Charges the time since the last stamp to set `k − 1` (nothing before
    /// the first set) and starts the clock of set `k`; `in_collectives`:
    /// the seconds this rank has spent in collective calls so far.
    fn stamp(&mut self, k: usize, in_collectives: f64) {
        let now = Instant::now();
        if let (Some((last, c)), Some(prev)) = (self.last, k.checked_sub(1)) {
            self.seconds[prev] += (now - last).as_secs_f64();
            self.collective[prev] += in_collectives - c;
        }
        self.last = Some((now, in_collectives));
    }

    /// `{set name: seconds}` for the summary.
    pub fn to_json(&self) -> serde_json::Value {
        Self::named(&self.seconds)
    }

    /// `{set name: value}` of per-set values in [`StepSet::ORDER`].
    pub fn named(values: &[f64]) -> serde_json::Value {
        StepSet::ORDER
            .iter()
            .zip(values)
            .map(|(set, s)| (format!("{set:?}"), serde_json::json!(s)))
            .collect::<serde_json::Map<_, _>>()
            .into()
    }
}

/// Adds the stamps: one before the first set, one between every two, one after the last.
pub(crate) fn add_stamps(app: &mut App) {
    let order = StepSet::ORDER;
    app.init_resource::<StepTimings>();
    for k in 0..=order.len() {
        let stamp = move |mut t: ResMut<StepTimings>, ranks: Option<Res<Ranks>>| {
            t.stamp(k, ranks.map_or(0.0, |r| r.traffic().seconds))
        };
        match (k.checked_sub(1).map(|p| order[p]), order.get(k)) {
            (None, Some(&next)) => app.add_systems(Step, stamp.before(next)),
            (Some(prev), Some(&next)) => app.add_systems(Step, stamp.after(prev).before(next)),
            (Some(prev), None) => app.add_systems(Step, stamp.after(prev)),
            (None, None) => unreachable!("StepSet::ORDER is not empty"),
        };
    }
}
