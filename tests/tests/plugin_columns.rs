//! A plugin's own per-particle column goes into every snapshot of the
//! recording, under its name, with no edit of the core (the store's
//! `add_particle_column`); a scratch column stays out.

use spmhd_engine::prelude::*;
use spmhd_tools::recording::Recording;

spmhd_engine::particle_column!(
    /// Time since the start, advanced by the plugin every step.
    struct Age(f64) as "test.age"
);

spmhd_engine::particle_column!(
    /// Attached, never recorded.
    struct Workspace(u64) as "test.workspace"
);

fn grow_older(clock: Res<SimClock>, mut q: Query<(&mut Age, &mut Workspace)>) {
    for (mut age, mut w) in &mut q {
        age.0 += clock.dt;
        w.0 += 1;
    }
}

struct AgePlugin;

impl Plugin for AgePlugin {
    fn build(&self, app: &mut App) {
        app.add_particle_column::<Age>(Persistence::Restored)
            .add_particle_column::<Workspace>(Persistence::Scratch)
            .add_systems(Step, grow_older.in_set(ClosingKickSet::Split));
    }
}

#[test]
fn a_plugin_column_is_recorded_in_every_snapshot() {
    let dir = std::env::temp_dir().join(format!("plugin_columns_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let out = format!("IO.OutDir={}", dir.display());
    let sets = [
        "Mode.NParticles=16",
        "Time.TEnd=0.05",
        "IO.OutputFileNumber=4",
        &out,
    ];
    let mut sim = spmhd_tools::Engine::new()
        .simulation("mhd_alfven", &sets)
        .unwrap();
    sim.add_plugins(AgePlugin);
    sim.run(Output::Files { overwrite: false }, &mut Silent)
        .expect("the run succeeds");
    let frames = Recording::open(&dir.join("mhd_alfven.mcap"))
        .unwrap()
        .snapshots()
        .unwrap();
    assert_eq!(frames.len(), 5, "t = 0 and four outputs");
    let mut sum_dt_checked = 0;
    for s in &frames {
        let Some(spmhd_engine::recording::Column::F64(age)) = s.column("test.age") else {
            panic!("frame at t = {} lacks the column test.age", s.time);
        };
        assert_eq!(age.len(), s.n());
        for &a in age {
            assert!(
                (a - s.time).abs() <= 1e-12 * s.time.max(1.0),
                "age {a} at t = {}",
                s.time
            );
        }
        assert!(
            s.column("test.workspace").is_none(),
            "scratch columns are not recorded"
        );
        sum_dt_checked += 1;
    }
    assert_eq!(sum_dt_checked, frames.len());
    std::fs::remove_dir_all(&dir).ok();
}
