//! What stops a run that cannot come to a good end, checked by the run loop
//! after every step: a negative pressure or density (`Hydro.NegativePressure`),
//! an energy error past `Time.MaxEnergyError`, a time step that would need
//! more than `Time.StallSteps` steps to reach `TEnd`, and the wall-clock limit
//! `Time.WallLimit` (a clean stop with a resumable snapshot).

use crate::components::*;
use crate::diagnostics::{EnergyReport, PassiveInternalEnergy};
use crate::params::Params;
use bevy_ecs::prelude::*;
use std::time::{Duration, Instant};

/// A parameter value as a user would write it: plain where that is short,
/// else in exponent form (1e300, not three hundred digits).
fn number(x: f64) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// What a step that leaves unphysical particles does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NegativePolicy {
    Stop,
    Warn,
}

/// Whether a particle's state is unphysical: ρ ≤ 0, P < 0, or u < 0 where
/// the pressure depends on u (`u_floor` = −∞ otherwise), or not finite.
pub fn unphysical(rho: f64, p: f64, u: f64, u_floor: f64) -> bool {
    !(rho > 0.0 && p >= 0.0 && u >= u_floor && u.is_finite())
}

pub(crate) struct Guards {
    negative: NegativePolicy,
    max_energy_error: f64,
    stall_steps: f64,
    wall_limit: Option<Duration>,
    /// Particle-steps counted at the last warning (the next comes when the
    /// count has doubled).
    warned_at: u64,
}

impl Guards {
    pub(crate) fn new(params: &Params) -> Guards {
        let wall = params.f64("Time", "WallLimit");
        Guards {
            negative: if params.str("Hydro", "NegativePressure") == "warn" {
                NegativePolicy::Warn
            } else {
                NegativePolicy::Stop
            },
            max_energy_error: params.f64("Time", "MaxEnergyError"),
            stall_steps: params.f64("Time", "StallSteps"),
            // A limit past what a Duration holds is no limit.
            wall_limit: (wall > 0.0)
                .then(|| Duration::try_from_secs_f64(wall).ok())
                .flatten(),
            warned_at: 0,
        }
    }

    /// The magnitude energies are compared with: the initial terms' summed
    /// magnitudes (E_tot itself may be near zero, e.g. with gravity).
    pub(crate) fn energy_scale(report: &EnergyReport) -> f64 {
        report.e_kin.abs()
            + report.e_th.abs()
            + report.e_mag.abs()
            + report.extra.iter().map(|e| e.1.abs()).sum::<f64>()
    }

    /// A step of `dt` from `t` that could not reach `t_end` in `StallSteps` steps.
    pub(crate) fn stalled(&self, dt: f64, t: f64, t_end: f64) -> Option<String> {
        let steps_left = (t_end - t) / dt;
        (steps_left > self.stall_steps).then(|| {
            format!(
                "the run stalled: at dt = {dt:.3e} it would need {steps_left:.2e} more steps to reach \
                 TEnd = {} (Time.StallSteps = {:.0e})",
                number(t_end),
                self.stall_steps
            )
        })
    }

    /// The energy error of an in-step report against `Time.MaxEnergyError`.
    pub(crate) fn energy_runaway(
        &self,
        report: &EnergyReport,
        e0: f64,
        scale: f64,
    ) -> Option<String> {
        if !report.in_step || scale <= 0.0 {
            return None;
        }
        let err = (report.e_tot() - e0).abs() / scale;
        (err > self.max_energy_error).then(|| {
            format!(
                "the energy error reached {err:.3e} of the initial energy (Time.MaxEnergyError = {}): \
                 the run is no longer trustworthy — try a smaller Hydro.CFL or Hydro.FacSrcTermDivB",
                number(self.max_energy_error)
            )
        })
    }

    pub(crate) fn wall_limit_reached(&self, since: Instant) -> bool {
        self.wall_limit.is_some_and(|w| since.elapsed() >= w)
    }

    /// Unphysical particles after a step: `Err` to stop the run, `Ok(Some)` a
    /// warning to show (on the first and whenever the run's total has doubled).
    pub(crate) fn negative(
        &mut self,
        world: &mut World,
        now: u64,
        total: u64,
    ) -> Result<Option<String>, String> {
        if now == 0 {
            return Ok(None);
        }
        // The worst particle is looked for only when it is reported.
        match self.negative {
            NegativePolicy::Stop => Err(format!(
                "{now} particle(s) with negative pressure or density{}; \
                 set Hydro.NegativePressure = \"warn\" to let such a run go on",
                worst_particle(world)
            )),
            NegativePolicy::Warn if self.warned_at == 0 || total >= 2 * self.warned_at => {
                self.warned_at = total;
                Ok(Some(format!(
                    "{now} particle(s) with negative pressure or density{} \
                     ({total} particle-steps so far; Hydro.NegativePressure = \"warn\")",
                    worst_particle(world)
                )))
            }
            NegativePolicy::Warn => Ok(None),
        }
    }
}

/// The worst unphysical particle, as ": the worst is particle id … (u, P, ρ)".
fn worst_particle(world: &mut World) -> String {
    let u_floor = if world.contains_resource::<PassiveInternalEnergy>() {
        f64::NEG_INFINITY
    } else {
        0.0
    };
    let mut q = world
        .query_filtered::<(&ParticleId, &Density, &Pressure, &InternalEnergy), Without<Frozen>>();
    q.iter(world)
        .filter(|(_, rho, p, u)| unphysical(rho.0, p.0, u.0, u_floor))
        // The lowest u where P follows from it (P is from the last EOS call,
        // before this step's closing kick), else the lowest P.
        .min_by(|a, b| {
            let key = |x: &(&ParticleId, &Density, &Pressure, &InternalEnergy)| {
                if u_floor == 0.0 { x.3.0 } else { x.2.0 }
            };
            key(a).total_cmp(&key(b)).then(a.0.0.cmp(&b.0.0))
        })
        .map(|(id, rho, p, u)| {
            format!(
                ": the worst is particle id {} (u = {:.4e}, P = {:.4e}, rho = {:.4e})",
                id.0, u.0, p.0, rho.0
            )
        })
        .unwrap_or_default()
}
