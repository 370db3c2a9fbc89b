//! The core plugin: schedules, ordered step sets, core resources and the
//! scheme-independent systems (gather, pair list, scatter, diagnostics).

use crate::decomposition::step;
use crate::diagnostics::{EnergyReport, SummaryExtras, measure_energies};
use crate::domain::Domain;
use crate::kernels::{KernelChoice, KernelKind};
use crate::params::Params;
use crate::particles::{ParticleArrays, build_pair_list, gather_particles, scatter_particles};
use crate::restart::{RestartValues, RestoreFrom, restore_particles};
use crate::schedule::{
    ClosingKickSet, Finalize, GatherSet, KickSet, Measure, MeasureSet, Setup, SetupSet, Step,
    StepSet, TimestepSet,
};
use crate::time::{SimClock, TimestepLimit, WorkCounters};
use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use std::collections::BTreeMap;

/// Facts about the run that go into the recording's `/run/info` and
/// `summary.json`; plugins add theirs (e.g. γ) while they build.
#[derive(Resource, Clone, Debug, Default)]
pub struct RunMetadata(pub BTreeMap<String, serde_json::Value>);

/// Smoothing-length parameter η of h = η (m/ρ)^(1/d).
#[derive(Resource, Clone, Copy, Debug)]
pub struct KernelEta(pub f64);

pub struct CorePlugin;

impl Plugin for CorePlugin {
    fn build(&self, app: &mut App) {
        let params = app.world().resource::<Params>().clone();
        let kernel = KernelKind::from_number(params.i64("Hydro", "SelectKernelType"))
            .expect("SelectKernelType validated against the kernel list");
        app.init_schedule(Setup)
            .init_schedule(Step)
            .init_schedule(Finalize)
            .init_schedule(Measure)
            .configure_sets(
                Setup,
                (
                    SetupSet::Spawn,
                    SetupSet::Restore,
                    SetupSet::Distribute,
                    SetupSet::Prepare,
                )
                    .chain(),
            )
            .configure_sets(
                Setup,
                SetupSet::Spawn.run_if(not(resource_exists::<RestoreFrom>)),
            )
            .add_systems(
                Setup,
                restore_particles
                    .in_set(SetupSet::Restore)
                    .run_if(resource_exists::<RestoreFrom>),
            )
            .add_systems(
                Setup,
                step::keep_own_range
                    .in_set(SetupSet::Distribute)
                    .run_if(step::distributed),
            )
            .init_resource::<RestartValues>()
            .insert_resource(KernelChoice(kernel))
            .insert_resource(KernelEta(params.f64("Hydro", "KernelEta")))
            .init_resource::<Domain>()
            .init_resource::<SimClock>()
            .init_resource::<TimestepLimit>()
            .init_resource::<WorkCounters>()
            .init_resource::<ParticleArrays>()
            .init_resource::<EnergyReport>()
            .init_resource::<SummaryExtras>()
            .init_resource::<RunMetadata>()
            .add_systems(Step, reset_timestep_limit.in_set(StepSet::OpeningKick))
            .add_systems(Step, gather_particles.in_set(GatherSet::Build))
            .add_systems(Step, build_pair_list.in_set(StepSet::PairList))
            .add_systems(Step, scatter_particles.in_set(StepSet::Scatter))
            .add_systems(
                Step,
                (
                    step::exchange_for_step.in_set(GatherSet::Exchange),
                    step::share_density.in_set(StepSet::ShareDensity),
                    step::agree_on_timestep.in_set(TimestepSet::Agree),
                    step::drop_halo
                        .in_set(StepSet::Scatter)
                        .after(scatter_particles),
                )
                    .run_if(step::distributed),
            )
            .add_systems(Step, end_frame.after(StepSet::ClosingKick))
            .add_systems(Measure, measure_energies.in_set(MeasureSet::Core));
        for pair in StepSet::ORDER.windows(2) {
            app.configure_sets(Step, pair[1].after(pair[0]));
        }
        app.configure_sets(
            Step,
            (GatherSet::Exchange, GatherSet::Build, GatherSet::Select)
                .chain()
                .in_set(StepSet::Gather),
        )
        .configure_sets(
            Step,
            (
                TimestepSet::Propose,
                TimestepSet::Assign,
                TimestepSet::Agree,
            )
                .chain()
                .in_set(StepSet::Timestep),
        )
        .configure_sets(
            Step,
            (KickSet::Hydro, KickSet::Cleaning, KickSet::Sources)
                .chain()
                .in_set(StepSet::Kick),
        )
        .configure_sets(
            Step,
            (ClosingKickSet::Kick, ClosingKickSet::Split)
                .chain()
                .in_set(StepSet::ClosingKick),
        )
        .configure_sets(
            Measure,
            (
                MeasureSet::Core,
                MeasureSet::Gravity,
                MeasureSet::Problem,
                MeasureSet::Cleaning,
                MeasureSet::Extra,
            )
                .chain(),
        );
        crate::step_timing::add_stamps(app);
        let mut meta = app.world_mut().resource_mut::<RunMetadata>();
        meta.0.insert(
            "kernel".into(),
            serde_json::json!({"number": kernel.number(), "name": kernel.name()}),
        );
        // A problem in physical units replaces this (crate::units::declare_units).
        meta.0.insert(
            "units".into(),
            crate::units::CodeUnits::dimensionless().to_json(),
        );
    }
}

fn reset_timestep_limit(mut limit: ResMut<TimestepLimit>) {
    limit.reset();
}

/// The end of a step, the engine's frame: bevy's trackers are cleared, as an
/// App's update does every frame (the engine runs its schedules itself).
/// Each despawn leaves a removal message per component of the entity, kept
/// until then; nothing reads them, and without this they pile up on every
/// step that despawns (on ranks each step drops its halo: on the 2e4
/// collapse a rank's memory grew by ~5 MB a step).
fn end_frame(world: &mut World) {
    world.clear_trackers();
}
