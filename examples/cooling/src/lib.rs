//! Newtonian cooling, du/dt = −(u − u_eq)/t_cool, as a physics plugin written
//! outside the engine: the worked example of "Writing a physics plugin" in
//! docs/developing.md. It declares its `[Cooling]` keys and states its term:
//! the rate, a step limit, and that the energy it removes is booked as
//! `E_radiated` (a column of `Energy.dat` that counts in E_tot). The integrator
//! applies the term with either kind of time step, and books the energy and
//! keeps it across `--resume`.

use spmhd_engine::params::{Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float};
use spmhd_engine::prelude::*;
use spmhd_physics::extension::PhysicsExtension;
use spmhd_physics::integrator::{AddRateTerm, Booking, RateTerm, StateDelta, TermKind, Weights};

/// Declares the `[Cooling]` keys and adds the term when `Cooling.Enabled`.
pub struct NewtonianCooling;

impl PhysicsExtension for NewtonianCooling {
    fn name(&self) -> &'static str {
        "cooling"
    }

    fn summary(&self) -> &'static str {
        "Newtonian cooling du/dt = -(u - u_eq)/t_cool (Cooling.Enabled = true)"
    }

    #[rustfmt::skip]
    fn declare_params(&self, s: &mut ParamSchema) {
        for (key, value, doc, check) in [
            ("Enabled", Bool(false), "Relax u to EquilibriumEnergy in Time.", Check::None),
            ("Time", Float(1.0), "t_cool (code units).", Check::FloatAbove(0.0)),
            ("EquilibriumEnergy", Float(0.0), "u_eq.", Check::FloatAtLeast(0.0)),
            ("StepFraction", Float(0.1), "dt <= StepFraction t_cool.", Check::FloatAboveAtMost(0.0, 1.0)),
        ] {
            s.declare(ParamSpec::new("Cooling", key, value, doc).check(check));
        }
    }

    fn add_to(&self, sim: &mut Simulation) {
        let p = sim.world().resource::<Params>();
        let [time, u_eq, fraction] =
            ["Time", "EquilibriumEnergy", "StepFraction"].map(|k| p.f64("Cooling", k));
        let step = fraction * time;
        if p.bool("Cooling", "Enabled") {
            sim.app.insert_resource(Cooling { time, u_eq, step });
            sim.app.add_rate_term::<Cooling>(TermKind::Sources);
        }
    }
}

/// t_cool, u_eq and the longest step.
#[derive(Resource, Clone, Copy, Debug)]
pub struct Cooling {
    pub time: f64,
    pub u_eq: f64,
    pub step: f64,
}

impl RateTerm for Cooling {
    type Param = Res<'static, Cooling>;
    type Aside = ();
    const BOOKED: Option<Booking> = Some(Booking::new("E_radiated", "cooling"));
    const LIMIT_REASON: &'static str = "the cooling time";

    fn rates<const W: usize>(
        c: &Res<Cooling>,
        a: &ParticleArrays,
        i: usize,
        w: &impl Weights<W>,
    ) -> ([StateDelta; W], ()) {
        let du = -(a.u[i] - c.u_eq) / c.time;
        (w.own().map(|w| StateDelta::du(w * du)), ())
    }

    fn step_limit(c: &Res<Cooling>, _: &ParticleArrays, _: usize) -> f64 {
        c.step
    }
}
