//! Newtonian cooling, du/dt = −(u − u_eq)/t_cool, as a physics plugin written
//! outside the engine: the worked example of "Writing a physics plugin" in
//! docs/developing.md. It shows the three things such a plugin does:
//!
//! 1. declare its `param.toml` keys (`[Cooling] Enabled, Time, EquilibriumEnergy,
//!    StepFraction`) ([`NewtonianCooling`], a `PhysicsExtension`),
//! 2. add its rate to the gathered arrays in `StepSet::Sources` (and, with
//!    individual time steps, kick the active particles in `StepSet::Kick`),
//! 3. book the energy it removes as an `Energy.dat` column that counts in
//!    E_tot (`E_radiated`), kept across `--resume` in the restart values.

use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float};
use spmhd_engine::prelude::*;
use spmhd_physics::extension::PhysicsExtension;
use spmhd_physics::integrator::{ActiveSet, ParticleStepLimits, StateDelta};

/// Declares the `[Cooling]` keys and adds
/// [`CoolingPlugin`] when `Cooling.Enabled` is true.
pub struct NewtonianCooling;

impl PhysicsExtension for NewtonianCooling {
    fn name(&self) -> &'static str {
        "cooling"
    }

    fn summary(&self) -> &'static str {
        "Newtonian cooling du/dt = -(u - u_eq)/t_cool (Cooling.Enabled = true)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.declare(ParamSpec::new(
            "Cooling",
            "Enabled",
            Bool(false),
            "Relax u towards EquilibriumEnergy on the time scale Time.",
        ))
        .declare(
            ParamSpec::new("Cooling", "Time", Float(1.0), "t_cool (code units).")
                .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Cooling",
                "EquilibriumEnergy",
                Float(0.0),
                "u_eq, specific internal energy the gas relaxes to.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Cooling",
                "StepFraction",
                Float(0.1),
                "Global steps: dt <= StepFraction t_cool.",
            )
            .check(Check::FloatAboveAtMost(0.0, 1.0)),
        );
    }

    fn add_to(&self, sim: &mut Simulation) {
        let p = sim.world().resource::<Params>();
        if p.bool("Cooling", "Enabled") {
            let law = CoolingLaw {
                time: p.f64("Cooling", "Time"),
                u_eq: p.f64("Cooling", "EquilibriumEnergy"),
                step_fraction: p.f64("Cooling", "StepFraction"),
            };
            sim.add_plugins(CoolingPlugin(law));
        }
    }
}

#[derive(Resource, Clone, Copy, Debug)]
pub struct CoolingLaw {
    pub time: f64,
    pub u_eq: f64,
    pub step_fraction: f64,
}

impl CoolingLaw {
    /// du/dt at specific energy u.
    pub fn rate(&self, u: f64) -> f64 {
        -(u - self.u_eq) / self.time
    }
}

/// Energy radiated so far and the rate of the last evaluation (integrated by
/// the trapezoidal rule, as the leap-frog kicks integrate du/dt).
#[derive(Resource, Clone, Copy, Debug, Default)]
struct Radiated {
    total: f64,
    rate: f64,
}

pub struct CoolingPlugin(pub CoolingLaw);

impl Plugin for CoolingPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.0)
            .init_resource::<Radiated>()
            .add_systems(Step, cool.in_set(StepSet::Sources))
            .add_systems(
                Step,
                limit_step
                    .in_set(StepSet::Timestep)
                    .run_if(not(resource_exists::<ActiveSet>)),
            )
            .add_systems(
                Step,
                limit_particle_steps
                    .in_set(TimestepSet::Propose)
                    .run_if(resource_exists::<ActiveSet>),
            )
            .add_systems(
                Step,
                kick.in_set(KickSet::Sources)
                    .run_if(resource_exists::<ActiveSet>),
            )
            .add_systems(Measure, report.in_set(MeasureSet::Extra))
            .add_particle_column::<OpenedCooling>(Persistence::Restored)
            .add_systems(
                Setup,
                restore
                    .in_set(SetupSet::Prepare)
                    .run_if(resource_exists::<RestoreFrom>),
            );
        app.world_mut().resource_mut::<RunMetadata>().0.insert(
            "cooling".into(),
            serde_json::json!({"time": self.0.time, "u_eq": self.0.u_eq}),
        );
    }
}

/// Adds du/dt of every evaluated fluid particle (with a global step: all).
fn cool(
    mut arr: ResMut<ParticleArrays>,
    law: Res<CoolingLaw>,
    clock: Res<SimClock>,
    individual: Option<Res<ActiveSet>>,
    mut radiated: ResMut<Radiated>,
) {
    let a = &mut *arr;
    let mut rate = 0.0;
    for i in (0..a.len()).filter(|&i| a.rated[i] && !a.frozen[i]) {
        let du = law.rate(a.u[i]);
        a.dudt[i] += du;
        rate -= a.mass[i] * du;
    }
    // With individual steps the kicks book it instead.
    if individual.is_none() {
        radiated.total += 0.5 * (radiated.rate + rate) * clock.dt;
        radiated.rate = rate;
    }
}

/// A fraction of the cooling time per step.
fn limit_step(law: Res<CoolingLaw>, mut limit: ResMut<TimestepLimit>) {
    limit.propose(law.step_fraction * law.time, "the cooling time");
}

/// With individual time steps: the same for each active particle.
fn limit_particle_steps(
    arr: Res<ParticleArrays>,
    law: Res<CoolingLaw>,
    set: Res<ActiveSet>,
    mut limits: ResMut<ParticleStepLimits>,
) {
    for i in (0..arr.len()).filter(|&i| set.active[i]) {
        limits.propose(i, law.step_fraction * law.time);
    }
}

spmhd_engine::particle_column!(
    /// With individual time steps: the energy of a particle's last opening half
    /// kick, which its state shows only once its step has closed (recorded and
    /// restored by the store, so a resumed run books the same E_radiated).
    struct OpenedCooling(f64) as "cooling.opened"
);

/// With individual time steps: each active particle's own half-step kicks.
fn kick(
    arr: Res<ParticleArrays>,
    law: Res<CoolingLaw>,
    mut set: ResMut<ActiveSet>,
    mut radiated: ResMut<Radiated>,
    mut opened: Query<&mut OpenedCooling>,
) {
    for i in 0..arr.len() {
        if !set.active[i] || arr.frozen[i] {
            continue;
        }
        let rate = StateDelta {
            u: law.rate(arr.u[i]),
            ..Default::default()
        };
        let [close, open] = set.kick_own(i, rate);
        radiated.total -= arr.mass[i] * (close.u + open.u);
        if let Ok(mut o) = opened.get_mut(arr.entity[i]) {
            o.0 = arr.mass[i] * open.u;
        }
    }
}

fn report(
    radiated: Res<Radiated>,
    opened: Query<&OpenedCooling>,
    mut report: ResMut<EnergyReport>,
    mut keep: ResMut<RestartValues>,
) {
    // Not yet in the particles' u: the opening halves of open steps.
    let pending: f64 = opened.iter().map(|o| o.0).sum();
    report.extra.push(("E_radiated", radiated.total + pending));
    keep.0.insert("cooling.total".into(), radiated.total);
    keep.0.insert("cooling.rate".into(), radiated.rate);
}

fn restore(from: Res<RestoreFrom>, mut radiated: ResMut<Radiated>) {
    radiated.total = from.value("cooling.total").unwrap_or(0.0);
    radiated.rate = from.value("cooling.rate").unwrap_or(0.0);
}
