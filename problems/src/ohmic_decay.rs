//! Resistive decay of a sinusoidal field: the test problem of the Ohmic
//! resistivity extension (`spmhd_physics::resistivity`).
//!
//! Unit box \[0,1\]², periodic, square lattice of `NParticles` per side; ρ = 1,
//! P = `Problem.Pressure`, v = 0, B = (0, B0 sin kx, 0) with k = 2π `Problem.Modes`.
//! B0 = `Problem.InitialFieldStrength` = 0.01 makes the magnetic pressure 2e-5 of
//! the gas pressure, so the field hardly moves the gas and only diffuses:
//! B_y = B0 e^{−ηk²t} sin kx. `Physics.Ohmic` is on here, η = 0.1, and TEnd
//! = 0.2533 is one e-folding time 1/(ηk²) at the defaults.
//!
//! `Energy.dat` adds `by_amplitude`, A = 2 Σ (m/ρ) B_y sin kx / Σ (m/ρ), and
//! `by_amplitude_exact`. `summary.json` adds `decay_rate` (least-squares slope
//! of −ln A over every step), `decay_rate_exact` (ηk²), `decay_rate_rel_error`
//! (|fit − ηk²|/ηk²), `amplitude_max_rel_error` (max over steps of
//! |A/A_exact − 1|) and `heat_balance_rel_error` (|ΔE_tot|/|ΔE_mag|: the
//! magnetic energy lost against the heat gained).

use crate::Problem;
use crate::lattice;
use spmhd_engine::exact_sum::ExactSum;
use spmhd_engine::params::{
    Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float, ParamValue::Int,
};
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::AllRanks;
use std::f64::consts::PI;

pub struct OhmicDecay;

/// η of the default run; TEnd is its e-folding time for one mode.
const DEFAULT_ETA: f64 = 0.1;

impl Problem for OhmicDecay {
    fn name(&self) -> &'static str {
        "ohmic_decay"
    }

    fn summary(&self) -> &'static str {
        "resistive decay of B_y = B0 sin(kx), 2-D periodic, exact solution (Ohmic resistivity test)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.set_default("Mode", "NParticles", Int(64))
            .set_default("Time", "TEnd", Float(1.0 / (DEFAULT_ETA * 4.0 * PI * PI)))
            .set_default("Physics", "Ohmic", Bool(true))
            .set_default("Physics", "OhmicEta", Float(DEFAULT_ETA));
        s.declare(
            ParamSpec::new(
                "Problem",
                "InitialFieldStrength",
                Float(0.01),
                "B0, the amplitude of B_y.",
            )
            .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new("Problem", "Pressure", Float(1.0), "Gas pressure.")
                .check(Check::FloatAbove(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Problem",
                "Modes",
                Int(1),
                "Wavelengths per box: k = 2 pi Modes.",
            )
            .check(Check::IntAtLeast(1)),
        );
    }

    fn particle_count(&self, params: &Params) -> Option<(f64, String)> {
        let n = params.i64("Mode", "NParticles") as f64;
        Some((
            n * n,
            format!("Mode.NParticles = {}", params.i64("Mode", "NParticles")),
        ))
    }

    fn add_to(&self, sim: &mut Simulation) {
        sim.add_plugins(DecayPlugin);
    }

    fn error_key(&self) -> Option<&'static str> {
        Some("decay_rate_rel_error")
    }
}

/// The decaying mode and the amplitudes measured so far.
#[derive(Resource, Clone, Debug)]
pub struct DecayingMode {
    pub k: f64,
    /// ηk² (0 if the resistivity is off).
    pub rate: f64,
    /// (t, A) after every step, from t = 0.
    pub series: Vec<(f64, f64)>,
    /// E_mag and E_tot at t = 0.
    pub start: Option<(f64, f64)>,
}

struct DecayPlugin;

impl Plugin for DecayPlugin {
    fn build(&self, app: &mut App) {
        let p = app.world().resource::<Params>();
        let k = 2.0 * PI * p.i64("Problem", "Modes") as f64;
        let eta = if p.bool("Physics", "Ohmic") {
            p.f64("Physics", "OhmicEta")
        } else {
            0.0
        };
        app.insert_resource(DecayingMode {
            k,
            rate: eta * k * k,
            series: Vec::new(),
            start: None,
        })
        .add_systems(Setup, spawn.in_set(SetupSet::Spawn))
        .add_systems(Measure, measure_amplitude.in_set(MeasureSet::Problem))
        .add_systems(Finalize, summarise);
    }
}

fn spawn(
    mut commands: Commands,
    params: Res<Params>,
    mode: Res<DecayingMode>,
    mut domain: ResMut<Domain>,
) {
    let n = params.usize("Mode", "NParticles");
    *domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
    let pos = lattice::cartesian(2, [n, n, 1], DVec3::ZERO, DVec3::ONE);
    let mass = 1.0 / pos.len() as f64;
    let u = params.f64("Problem", "Pressure") / (params.f64("Hydro", "Gamma") - 1.0);
    let b0 = params.f64("Problem", "InitialFieldStrength");
    let h = params.f64("Hydro", "KernelEta") / n as f64;
    commands.spawn_batch(
        pos.into_iter()
            .enumerate()
            .map(move |(id, x)| {
                let b = DVec3::new(0.0, b0 * (mode.k * x.x).sin(), 0.0);
                ParticleBundle::new(id as u64, mass, x, DVec3::ZERO, u, b, h)
            })
            .collect::<Vec<_>>(),
    );
}

/// A = 2 Σ (m/ρ) B_y sin kx / Σ (m/ρ): the mode's amplitude.
/// 2 Σ V B_y sin(kx) / Σ V, summed exactly over every rank's particles.
fn amplitude(
    q: &Query<(&Mass, &Density, &Position, &MagneticField)>,
    k: f64,
    ranks: &AllRanks,
) -> f64 {
    let (mut num, mut vol) = (ExactSum::new(), ExactSum::new());
    for (m, rho, x, b) in q {
        let v = m.0 / rho.0;
        num.add(v * b.0.y * (k * x.0.x).sin());
        vol.add(v);
    }
    2.0 * ranks.total(&num) / ranks.total(&vol)
}

fn measure_amplitude(
    q: Query<(&Mass, &Density, &Position, &MagneticField)>,
    clock: Res<SimClock>,
    ranks: AllRanks,
    mut mode: ResMut<DecayingMode>,
    mut report: ResMut<EnergyReport>,
) {
    let a = amplitude(&q, mode.k, &ranks);
    if mode.start.is_none() {
        mode.start = Some((report.e_mag, report.e_tot()));
    }
    let a0 = mode.series.first().map_or(a, |s| s.1);
    if mode.series.last().is_none_or(|s| s.0 < clock.t) {
        mode.series.push((clock.t, a));
    }
    report.diagnostics.extend([
        ("by_amplitude", a),
        ("by_amplitude_exact", a0 * (-mode.rate * clock.t).exp()),
    ]);
}

fn summarise(
    mode: Res<DecayingMode>,
    report: Res<EnergyReport>,
    mut extras: ResMut<SummaryExtras>,
) {
    let s = &mode.series;
    let fit = decay_rate_fit(s);
    let a0 = s.first().map_or(0.0, |p| p.1);
    let max_err = s
        .iter()
        .map(|&(t, a)| (a / (a0 * (-mode.rate * t).exp()) - 1.0).abs())
        .fold(0.0, f64::max);
    let (e_mag0, e_tot0) = mode.start.unwrap_or((report.e_mag, report.e_tot()));
    let lost = e_mag0 - report.e_mag;
    let figures = [
        ("decay_rate", fit),
        ("decay_rate_exact", mode.rate),
        ("decay_rate_rel_error", (fit - mode.rate).abs() / mode.rate),
        ("amplitude_max_rel_error", max_err),
        (
            "heat_balance_rel_error",
            (report.e_tot() - e_tot0).abs() / lost.abs(),
        ),
    ];
    for (k, v) in figures {
        extras.0.insert(k.into(), v.into());
    }
}

/// The least-squares slope of −ln A against t.
fn decay_rate_fit(series: &[(f64, f64)]) -> f64 {
    let n = series.len() as f64;
    let (st, sy) = series
        .iter()
        .fold((0.0, 0.0), |(st, sy), &(t, a)| (st + t, sy + a.abs().ln()));
    let (mt, my) = (st / n, sy / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for &(t, a) in series {
        sxy += (t - mt) * (a.abs().ln() - my);
        sxx += (t - mt) * (t - mt);
    }
    -sxy / sxx
}
