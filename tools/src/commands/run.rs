//! `engine --problem NAME [--param FILE] [--set K=V]...`: one run.

use crate::Failure;
use crate::app::catalogue;
use crate::cli::{RunArgs, with_threads};
use crate::progress::Bar;
use crate::ranks::{is_first, ranks};
use crate::recording::{FrameChoice, Recording};
use spmhd_engine::params::{ParamValue, Params};
use spmhd_engine::recording::Snapshot;
use spmhd_engine::restart::RestoreFrom;
use spmhd_engine::run::{Output, RunSummary, Simulation};
use spmhd_problems::{Catalogue, Problem};

/// Looks a problem up by name in the application's catalogue.
pub fn find_problem(name: &str) -> Result<&'static dyn Problem, Failure> {
    find_problem_in(catalogue(), name)
}

/// Looks a problem up by name; unknown names get the nearest and the list.
pub fn find_problem_in(cat: &Catalogue, name: &str) -> Result<&'static dyn Problem, Failure> {
    cat.find(name).ok_or_else(|| {
        let names: Vec<&str> = cat.problems().iter().map(|p| p.name()).collect();
        let near = names
            .iter()
            .map(|n| (strsim::levenshtein(name, n), *n))
            .min()
            .filter(|(d, _)| *d <= 4)
            .map(|(_, n)| format!("did you mean '{n}'? "))
            .unwrap_or_default();
        Failure::input(format!(
            "unknown problem '{name}'; {near}(problems: {})",
            names.join(", ")
        ))
    })
}

/// The effective parameters of a run of `problem`.
pub fn resolve_params(problem: &dyn Problem, args: &RunArgs) -> Result<Params, Failure> {
    Ok(catalogue()
        .schema_for(problem)
        .resolve(args.param.as_deref(), &args.set)?)
}

pub fn run(args: &RunArgs) -> Result<(), Failure> {
    if args.list_problems {
        for p in catalogue().problems() {
            println!("{:<14} {}", p.name(), p.summary());
        }
        return Ok(());
    }
    if args.list_physics {
        for x in catalogue().physics() {
            println!("{:<14} {}", x.name(), x.summary());
        }
        return Ok(());
    }
    if args.markdown {
        print!("{}", super::params_reference::markdown(catalogue()));
        return Ok(());
    }
    if let Some(recording) = &args.resume {
        return resume(args, recording);
    }
    for (given, flag) in [
        (args.frame.is_some(), "--frame"),
        (args.salvage, "--salvage"),
    ] {
        if given {
            return Err(Failure::input(format!(
                "{flag} applies to --resume RUN.mcap only"
            )));
        }
    }
    let name = match (&args.problem, &args.ic) {
        (Some(p), _) => p.as_str(),
        (None, Some(_)) => "user_ic",
        (None, None) => {
            return Err(Failure::input(
                "no problem given: use --problem NAME (see --list-problems)",
            ));
        }
    };
    let problem = find_problem(name)?;
    let mut params = resolve_params(problem, args)?;
    if let Some(ic) = &args.ic {
        params = params.with("Mode", "ICFFile", ParamValue::Str(ic.display().to_string()))?;
    }
    if args.print_params {
        print!("{}", params.to_toml());
        return Ok(());
    }
    spmhd_problems::check_size(problem, &params).map_err(Failure::input)?;
    let (quiet, overwrite) = (args.quiet || !is_first(), args.overwrite);
    let summary = with_threads(args.threads, move || {
        let mut sim = on_ranks(catalogue().simulation(problem, params));
        sim.run(Output::Files { overwrite }, &mut Bar::new(quiet))
    })??;
    report(name, &summary, quiet)
}

/// The simulation on this process's ranks, if it has several.
pub(crate) fn on_ranks(mut sim: Simulation) -> Simulation {
    if let Some(r) = ranks() {
        sim.world_mut().insert_resource(r.clone());
    }
    sim
}

/// `--resume RUN.mcap [--frame N|last]`: the recorded parameters (and any
/// `--param`/`--set` on top), the recorded particles and run state, a new
/// recording in `OutDir/resume_from_FFFF` unless IO.OutDir is set.
fn resume(args: &RunArgs, recording: &std::path::Path) -> Result<(), Failure> {
    let rec = Recording::open_with(recording, args.salvage)?;
    let problem = find_problem(rec.problem())?;
    let choice = args.frame.unwrap_or(FrameChoice::Last);
    if choice == FrameChoice::All {
        return Err(Failure::input(
            "--frame all: resume from one frame (a number or 'last')",
        ));
    }
    let (index, snapshot) = rec.frames(choice)?.into_iter().next().expect("one frame");
    let schema = catalogue().schema_for(problem);
    let (mut params, from) = restore_point(&rec, index, snapshot)?;
    let recorded_dir = params.str("IO", "OutDir").to_string();
    let recorded = params.clone();
    if let Some(file) = &args.param {
        let text = spmhd_engine::input_file::read_text(file).map_err(|e| {
            Failure::input(format!(
                "cannot read parameter file '{}': {e}",
                file.display()
            ))
        })?;
        schema.apply_toml(&mut params, &text, &file.display().to_string())?;
    }
    for o in &args.set {
        schema.apply_override(&mut params, o)?;
    }
    refuse_setup_changes(&recorded, &params)?;
    let t_frame = from.snapshot.time;
    let t_end = params.f64("Time", "TEnd");
    if t_end <= t_frame * (1.0 + 1e-12) {
        return Err(Failure::input(format!(
            "Time.TEnd = {t_end} is not after frame {index}'s t = {t_frame}: nothing to run \
             (set a later Time.TEnd to continue the run)"
        )));
    }
    if params.str("IO", "OutDir") == recorded_dir {
        let dir = std::path::Path::new(&recorded_dir).join(format!("resume_from_{index:04}"));
        params = params.with("IO", "OutDir", ParamValue::Str(dir.display().to_string()))?;
    }
    let (quiet, overwrite) = (args.quiet || !is_first(), args.overwrite);
    let name = problem.name();
    let summary = with_threads(args.threads, move || {
        let mut sim = on_ranks(catalogue().simulation(problem, params));
        sim.resume_from(from);
        sim.run(Output::Files { overwrite }, &mut Bar::new(quiet))
    })??;
    report(name, &summary, quiet)
}

/// The sections whose keys make the particles (`[Mode]`: their number, the
/// initial-condition file, the relaxation; `[Domain]`: the box): a resumed run
/// restores its particles, so these cannot change.
const SET_BY_THE_RECORDING: [&str; 2] = ["Mode", "Domain"];

/// Refuses a resume whose `--param`/`--set` change keys the recording fixes.
fn refuse_setup_changes(recorded: &Params, params: &Params) -> Result<(), Failure> {
    let (was, now) = (recorded.to_json(), params.to_json());
    let mut changed = Vec::new();
    for section in SET_BY_THE_RECORDING {
        let (Some(was), Some(now)) = (was[section].as_object(), now[section].as_object()) else {
            continue;
        };
        for (key, v) in now {
            if was.get(key) != Some(v) {
                changed.push(format!("{section}.{key}"));
            }
        }
    }
    if changed.is_empty() {
        return Ok(());
    }
    Err(Failure::input(format!(
        "--resume restores the recorded particles and box, so {} cannot change (remove it, \
         or start a new run)",
        changed.join(", ")
    )))
}

/// The recorded parameters of `rec` and the restart of its frame `index`,
/// with the recorded problem's parameter schema from this engine's catalogue.
pub fn restore_point(
    rec: &Recording,
    index: usize,
    snapshot: Snapshot,
) -> Result<(Params, RestoreFrom), Failure> {
    let schema = catalogue().schema_for(find_problem(rec.problem())?);
    Ok(rec.restore_point(index, snapshot, &schema)?)
}

fn report(name: &str, summary: &RunSummary, quiet: bool) -> Result<(), Failure> {
    if !is_first() {
        return Ok(());
    }
    let dir = summary
        .out_dir
        .as_ref()
        .map(|d| d.display().to_string())
        .unwrap_or_default();
    if summary.interrupted {
        return Err(Failure::interrupted(format!(
            "{name}: interrupted at t = {:.6}; the recording and summary.json in {dir} are complete up to there (resume with --resume)",
            summary.f64("t_end").unwrap_or(0.0)
        )));
    }
    if summary.wall_limited {
        eprintln!(
            "{name}: reached Time.WallLimit at t = {:.6}; the recording in {dir} ends with a resumable snapshot \
             (continue with --resume {dir}/{}.mcap --frame last)",
            summary.f64("t_end").unwrap_or(0.0),
            summary.json["run_name"].as_str().unwrap_or("RUN")
        );
    }
    let negative = summary.json["n_negative"].as_u64().unwrap_or(0);
    if negative > 0 {
        eprintln!(
            "warning: {name}: {negative} particle-steps had negative pressure or density (summary.json n_negative)"
        );
    }
    if !quiet {
        eprintln!(
            "{}: {} particles, {} steps to t = {:.6}; energy error {:.2e}; outputs in {dir}",
            name,
            summary.json["n_particles"],
            summary.json["steps"],
            summary.f64("t_end").unwrap_or(0.0),
            summary.f64("energy_rel_error").unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
