use super::schema::{Check, ParamSchema, ParamSpec};
use super::value::ParamValue::{Float, Int, Str};
use crate::kernels::KernelKind;

/// The keys the core itself reads: particle count, output, end time, kernel
/// and smoothing length (seed §2.1.3).
pub fn declare_core_params(schema: &mut ParamSchema) {
    schema
        .declare(
            ParamSpec::new(
                "Mode",
                "NParticles",
                Int(64),
                "Particles along the problem's reference axis (see the problem's description); not always the total.",
            )
            .check(Check::IntAtLeast(4)),
        )
        .declare(
            ParamSpec::new(
                "Mode",
                "RelaxationSteps",
                Int(0),
                "Quenched steps (v = 0, the set-up's pressure re-imposed) that relax the initial positions before t = 0; 0 = none.",
            )
            .check(Check::IntRange(0, 100_000)),
        )
        .declare(
            ParamSpec::new("IO", "OutDir", Str("runs/run".into()), "Folder of one run's outputs (created if missing); an earlier run's files there are replaced only with --overwrite (see docs/outputs.md).")
                .check(Check::NonEmptyStr),
        )
        .declare(
            ParamSpec::new("IO", "RunName", Str("run".into()), "Name of the run's files RunName.mcap and RunName.log: a file name (no '/', no leading '.', at most 200 bytes).")
                .check(Check::NonEmptyStr),
        )
        .declare(
            ParamSpec::new(
                "IO",
                "OutputFileNumber",
                Int(10),
                "Snapshots written up to TEnd, evenly spaced by TEnd/OutputFileNumber (plus t = 0).",
            )
            .check(Check::IntRange(1, 100_000)),
        )
        .declare(
            ParamSpec::new(
                "IO",
                "LogInterval",
                Float(30.0),
                "Wall-clock seconds between progress lines (step, t, dt, energy error, ETA): on stderr when it is not a terminal, and always in OutDir/RunName.log.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "IO",
                "dNstepOutput",
                Int(1),
                "If > 1, write a snapshot every dNstepOutput steps instead of at even times.",
            )
            .check(Check::IntAtLeast(1)),
        )
        .declare(
            ParamSpec::new("Time", "TEnd", Float(1.0), "End time of the run (code units).")
                .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Time",
                "WallLimit",
                Float(0.0),
                "Wall-clock seconds after which the run stops cleanly with a resumable snapshot (as Phantom's twallmax); 0 = no limit.",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Time",
                "MaxEnergyError",
                Float(1.0),
                "The run stops (exit 1) when |E_tot - E_0| exceeds this fraction of the initial energy terms' summed magnitudes (checked where every particle is in step).",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Time",
                "StallSteps",
                Float(1e9),
                "The run stops (exit 1) when its time step would need more than this many steps to reach TEnd (a stalled run).",
            )
            .check(Check::FloatAbove(1.0)),
        )
        .declare(
            ParamSpec::new(
                "Hydro",
                "NegativePressure",
                Str("stop".into()),
                "What a step that leaves a particle with P < 0, u < 0 or rho <= 0 does: \"stop\" (the run ends, exit 1, naming the particle) or \"warn\" (it goes on, with warnings on stderr; summary.json's n_negative counts them).",
            )
            .check(Check::StrOneOf(&["stop", "warn"])),
        )
        .declare(
            ParamSpec::new(
                "Hydro",
                "SelectKernelType",
                Int(5),
                "Kernel: 1 = cubic spline (support 2h), 2 = Wendland C2 (2h), 5 = Gaussian exp(-r^2/h^2) (3h).",
            )
            .check(Check::IntOneOf(&KernelKind::NUMBERS, "1 (cubic spline), 2 (Wendland C2), 5 (Gaussian)")),
        )
        .declare(
            ParamSpec::new(
                "Hydro",
                "KernelEvaluationType",
                Int(1),
                "How h is found: 1 = h and rho solved together by Newton iteration (the only choice for SPMHD).",
            )
            .check(Check::IntOneOf(&[1], "1 (Newton iteration of h and rho)")),
        )
        .declare(
            ParamSpec::new("Hydro", "KernelEta", Float(1.2), "eta in h = eta (m/rho)^(1/d); at most 4 (beyond, a kernel holds thousands of neighbours in 3-D), and above the kernel's floor 1.05 W(0, 1)^(1/d) (Gaussian 0.59, cubic spline 0.71 in 2-D), below which no h solves the density.")
                .check(Check::FloatAboveAtMost(0.0, 4.0)),
        );
}
