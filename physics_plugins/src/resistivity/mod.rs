//! Ohmic resistivity: dB/dt ∋ η∇²B with its Joule heating in the energy
//! equation, for any problem (`[Physics] Ohmic = true`).
//!
//! * [`diffusion`]: the SPH operator (Brookshaw 1985 Laplacian with the
//!   mean kernel gradient, as in the SPMHD resistivity of Price 2012, JCP 231,
//!   759, §4.6, and Tsukamoto, Iwasaki & Inutsuka 2013, MNRAS 434, 2593) and a
//!   heating term that returns exactly the magnetic energy the operator removes.
//! * Explicit (default): the terms are added to the rates in `Sources` and the
//!   step obeys dt ≤ C h²/η (`Physics.OhmicCourant`).
//! * Super-time-stepping (`Physics.OhmicSTS`): the diffusion is split off and
//!   integrated after each ideal-MHD step with [`super_steps`] (Alexiades,
//!   Amiez & Gremaud 1996; ν = `OhmicSTSNu`, at most `OhmicSTSMaxSubsteps`
//!   sub-steps before the step itself is limited), as Tsukamoto et al. 2013 do.
//!
//! * Individual time steps (explicit only): the pair terms are kicked with the
//!   pair's half steps like the MHD force (`integrator::active_set`), and each
//!   particle's step obeys C h_i²/η (`integrator::ParticleStepLimits`).
//!
//! η is uniform (`Physics.OhmicEta`, code units of length²/time).

pub mod diffusion;
pub mod super_steps;

use crate::extension::PhysicsExtension;
use crate::integrator::{AddRateTerm, RateTerm, StateDelta, TermKind, Weights};
use diffusion::{explicit_step, ohmic_rates, ohmic_terms};
use rayon::prelude::*;
use spmhd_engine::params::{
    Check, ParamSchema, ParamSpec, ParamValue::Bool, ParamValue::Float, ParamValue::Int,
};
use spmhd_engine::prelude::*;
use super_steps::SuperSteps;

/// The extension that declares the `[Physics] Ohmic*` keys and adds
/// [`OhmicResistivityPlugin`] when `Physics.Ohmic` is true.
pub struct Ohmic;

impl PhysicsExtension for Ohmic {
    fn name(&self) -> &'static str {
        "ohmic"
    }

    fn summary(&self) -> &'static str {
        "Ohmic resistivity eta nabla^2 B with Joule heating (Physics.Ohmic = true, Physics.OhmicEta)"
    }

    fn declare_params(&self, s: &mut ParamSchema) {
        s.declare(ParamSpec::new(
            "Physics",
            "Ohmic",
            Bool(false),
            "Ohmic resistivity: dB/dt += eta nabla^2 B, with the Joule heating in du/dt.",
        ))
        .declare(
            ParamSpec::new(
                "Physics",
                "OhmicEta",
                Float(0.01),
                "Uniform resistivity eta (code units: length^2/time).",
            )
            .check(Check::FloatAtLeast(0.0)),
        )
        .declare(
            ParamSpec::new(
                "Physics",
                "OhmicCourant",
                Float(diffusion::DEFAULT_COURANT),
                "C of the explicit diffusion step dt = C min h^2/eta (also the base step of the super-steps).",
            )
            .check(Check::FloatAboveAtMost(0.0, 1.0)),
        )
        .declare(ParamSpec::new(
            "Physics",
            "OhmicSTS",
            Bool(false),
            "Integrate the diffusion by super-time-stepping after each MHD step instead of limiting the step to C h^2/eta (global time steps only).",
        ))
        .declare(
            ParamSpec::new(
                "Physics",
                "OhmicSTSNu",
                Float(0.01),
                "nu of the super-steps (0 < nu < 1): smaller is longer super-steps, less damping of the stiff modes.",
            )
            .check(Check::FloatAboveAtMost(0.0, 0.999)),
        )
        .declare(
            ParamSpec::new(
                "Physics",
                "OhmicSTSMaxSubsteps",
                Int(5),
                "Sub-steps per super-step before the MHD step itself is limited.",
            )
            .check(Check::IntAtLeast(1)),
        );
    }

    fn add_to(&self, sim: &mut Simulation) {
        let p = sim.world().resource::<Params>();
        if !p.bool("Physics", "Ohmic") {
            return;
        }
        let plugin = OhmicResistivityPlugin(Resistivity {
            eta: p.f64("Physics", "OhmicEta"),
            courant: p.f64("Physics", "OhmicCourant"),
            super_steps: p.bool("Physics", "OhmicSTS").then(|| SuperSteps {
                nu: p.f64("Physics", "OhmicSTSNu"),
                max_substeps: p.usize("Physics", "OhmicSTSMaxSubsteps"),
            }),
        });
        sim.add_plugins(plugin);
    }
}

/// Adds Ohmic diffusion with the given settings.
pub struct OhmicResistivityPlugin(pub Resistivity);

/// Ohmic diffusion with resistivity `eta`, explicit or super-time-stepped.
#[derive(Resource, Clone, Copy, Debug)]
pub struct Resistivity {
    pub eta: f64,
    /// C of the explicit step C h²/η.
    pub courant: f64,
    /// Split off and super-time-stepped if set.
    pub super_steps: Option<SuperSteps>,
}

impl Plugin for OhmicResistivityPlugin {
    fn build(&self, app: &mut App) {
        let r = self.0;
        let individual = app
            .world()
            .resource::<Params>()
            .bool("Time", "IndividualTimeSteps");
        app.insert_resource(r);
        match (r.super_steps, individual) {
            (Some(_), _) => {
                app.add_systems(Setup, refuse_individual_steps.in_set(SetupSet::Prepare))
                    .add_systems(
                        Step,
                        (
                            limit_super_step.in_set(TimestepSet::Propose),
                            diffuse_split.in_set(ClosingKickSet::Split),
                        ),
                    );
            }
            (None, _) => {
                app.add_rate_term::<Resistivity>(TermKind::Sources);
            }
        }
        let sts = r
            .super_steps
            .map(|s| serde_json::json!({"nu": s.nu, "max_substeps": s.max_substeps}));
        app.world_mut().resource_mut::<RunMetadata>().0.insert(
            "ohmic".into(),
            serde_json::json!({"eta": r.eta, "courant": r.courant, "super_steps": sts}),
        );
    }
}

fn refuse_individual_steps(
    params: Res<Params>,
    earlier: Option<Res<SetupError>>,
    mut commands: Commands,
) {
    if earlier.is_none() && params.bool("Time", "IndividualTimeSteps") {
        commands.insert_resource(SetupError(
            "Physics.OhmicSTS = true needs Time.IndividualTimeSteps = false (super-steps are split off the global step; explicit resistivity works with individual steps)".into(),
        ));
    }
}

/// Explicit: η∇²B and its heating, a pair term (with individual steps each
/// pair's field change and heating balance, kicked with the pair's half steps).
impl RateTerm for Resistivity {
    type Param = (Res<'static, Resistivity>, Res<'static, SimClock>);
    type Aside = ();
    const LIMIT_REASON: &'static str = "the Ohmic diffusion condition";

    fn rates<const W: usize>(
        (ohmic, clock): &(Res<Resistivity>, Res<SimClock>),
        a: &ParticleArrays,
        i: usize,
        w: &impl Weights<W>,
    ) -> ([StateDelta; W], ()) {
        if clock.relaxing || ohmic.eta == 0.0 {
            return ([StateDelta::default(); W], ());
        }
        let terms = ohmic_terms(a, &a.b, &a.b, ohmic.eta, i, |j| w.pair(j));
        (
            terms.map(|(b, u)| StateDelta {
                b,
                u,
                ..Default::default()
            }),
            (),
        )
    }

    /// dt ≤ C h_i²/η.
    fn step_limit(
        (ohmic, _): &(Res<Resistivity>, Res<SimClock>),
        a: &ParticleArrays,
        i: usize,
    ) -> f64 {
        if ohmic.eta <= 0.0 {
            return f64::INFINITY;
        }
        ohmic.courant * a.h[i] * a.h[i] / ohmic.eta
    }
}

fn limit_super_step(
    arr: Res<ParticleArrays>,
    ohmic: Res<Resistivity>,
    mut limit: ResMut<TimestepLimit>,
) {
    let sts = ohmic.super_steps.expect("added with super-steps only");
    let dt = explicit_step(&arr, ohmic.eta, ohmic.courant);
    limit.propose(
        sts.longest(dt),
        "the Ohmic super-step condition (OhmicSTSMaxSubsteps)",
    );
}

/// Super-time-stepping: after the ideal-MHD step, diffuse B over the step's dt
/// in sub-steps on the positions and densities of t + dt (the arrays of this
/// step's evaluation), heating each particle by exactly the magnetic energy
/// its sub-step removes (see [`diffusion`]).
fn diffuse_split(
    ohmic: Res<Resistivity>,
    clock: Res<SimClock>,
    mut sorted: Sorted<(&mut MagneticField, &mut InternalEnergy)>,
) {
    if clock.dt == 0.0 || clock.relaxing || ohmic.eta == 0.0 {
        return;
    }
    let sts = ohmic.super_steps.expect("added with super-steps only");
    // B after this step's kicks (the arrays hold that of its evaluation).
    let mut b = vec![DVec3::ZERO; sorted.arrays().len()];
    sorted.for_each_mut(|_, s, (field, _)| b[s] = field.0);
    let a = sorted.arrays();
    let mut du = vec![0.0; a.len()];
    let base = explicit_step(a, ohmic.eta, ohmic.courant);
    for tau in sts.substeps(clock.dt, base) {
        let new: Vec<DVec3> = (0..a.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|i| {
                if a.frozen[i] {
                    b[i]
                } else {
                    b[i] + tau * ohmic_rates(a, &b, &b, ohmic.eta, i).0
                }
            })
            .collect();
        let mid: Vec<DVec3> = b.iter().zip(&new).map(|(o, n)| 0.5 * (*o + *n)).collect();
        du.par_iter_mut()
            .enumerate()
            .with_min_len(64)
            .filter(|(i, _)| !a.frozen[*i])
            .for_each(|(i, du)| *du += tau * ohmic_rates(a, &b, &mid, ohmic.eta, i).1);
        b = new;
    }
    sorted.for_each_mut(|_, s, (mut field, mut u)| {
        field.0 = b[s];
        u.0 += du[s];
    });
}
