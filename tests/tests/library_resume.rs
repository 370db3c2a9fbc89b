//! A script records, reads back and resumes a run through the library alone
//! (no command line): `Recording::open`, `Recording::restore_point`,
//! `Simulation::resume_from`. The resumed run ends bitwise where the
//! uninterrupted one does.

use spmhd_engine::prelude::*;
use spmhd_engine::recording::{FrameChoice, Recording};
use spmhd_problems::Catalogue;

#[test]
fn a_run_resumed_through_the_library_is_bitwise_the_uninterrupted_one() {
    let dir = std::env::temp_dir().join(format!("library_resume_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let (full, resumed) = (dir.join("full"), dir.join("resumed"));
    let catalogue = Catalogue::builtin();
    let problem = catalogue.find("mhd_alfven").expect("a built-in problem");
    let schema = catalogue.schema_for(problem);
    let out = format!("IO.OutDir={}", full.display());
    let sets: Vec<String> = [
        "Mode.NParticles=16",
        "Time.TEnd=0.1",
        "IO.OutputFileNumber=4",
        &out,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let params = schema.resolve(None, &sets).expect("valid parameters");
    let whole = catalogue
        .simulation(problem, params)
        .run(Output::Files { overwrite: false }, &mut Silent)
        .expect("the run succeeds");

    let rec = Recording::open(&full.join("mhd_alfven.mcap")).expect("a complete recording");
    let (index, snapshot) = rec
        .frames(FrameChoice::Index(2))
        .expect("frame 2")
        .pop()
        .unwrap();
    let (params, from) = rec
        .restore_point(index, snapshot, &schema)
        .expect("a restart state");
    let params = params
        .with(
            "IO",
            "OutDir",
            ParamValue::Str(resumed.display().to_string()),
        )
        .unwrap();
    let mut sim = catalogue.simulation(problem, params);
    sim.resume_from(from);
    let rest = sim
        .run(Output::Files { overwrite: false }, &mut Silent)
        .expect("the resumed run succeeds");
    assert_eq!(rest.json["resumed"], true);
    assert_eq!(
        rest.json["final_state_hash"],
        whole.json["final_state_hash"]
    );
    std::fs::remove_dir_all(&dir).ok();
}
