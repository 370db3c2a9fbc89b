//! Global diagnostics measured after every step: the `Energy.dat` columns,
//! total momentum, and what problems add to `summary.json`.

use crate::components::*;
use crate::exact_sum::ExactSum;
use crate::particles::ParticleArrays;
use crate::ranks::AllRanks;
use bevy_ecs::prelude::*;
use glam::DVec3;
use std::collections::BTreeMap;

/// Energies as volume integrals (Σ m q, with dV = m/ρ), comparable with a
/// grid code's history file (Athena++'s KE and ME columns are ∫ ½ρv² dV, ∫ ½B² dV).
#[derive(Resource, Clone, Debug, Default)]
pub struct EnergyReport {
    pub e_kin: f64,
    pub e_th: f64,
    pub e_mag: f64,
    pub e_kin_y: f64,
    pub e_mag_y: f64,
    /// Mean and max over magnetised particles of h|∇·B|/|B|.
    pub divb_mean: f64,
    pub divb_max: f64,
    /// Σ m v.
    pub momentum: DVec3,
    /// Whether every particle was evaluated at this time. Always, except
    /// between the block ends of individual time steps: there the terms a
    /// particle keeps from its last evaluation (its φ in E_grav) lag, so E_tot
    /// is approximate and only in-step rows check conservation.
    pub in_step: bool,
    /// Particles with ρ ≤ 0, P < 0 or u < 0 (or not finite) now; u only
    /// where the pressure depends on it (not with [`PassiveInternalEnergy`]).
    pub n_negative: u64,
    /// Further energy terms plugins add during `Diagnostics` (e.g. E_grav);
    /// they enter E_tot and get their own Energy.dat columns.
    pub extra: Vec<(&'static str, f64)>,
    /// Further columns that are not energies (e.g. a collapse's central
    /// density), added by problems during `Measure`; in `Energy.dat` after the
    /// extra energies and in the recording's diagnostics, not in E_tot.
    pub diagnostics: Vec<(&'static str, f64)>,
}

impl EnergyReport {
    pub fn e_tot(&self) -> f64 {
        self.e_kin + self.e_th + self.e_mag + self.extra.iter().map(|e| e.1).sum::<f64>()
    }

    /// The measured columns by name, in the order both `Energy.dat` (which
    /// puts t first and dt after `divB_max`) and the recording's diagnostics
    /// use: the core's energies and ∇·B figures, E_tot, the extra energies,
    /// then the plugins' diagnostics.
    pub fn columns(&self) -> Vec<(&'static str, f64)> {
        let mut out = vec![
            ("E_kin", self.e_kin),
            ("E_th", self.e_th),
            ("E_mag", self.e_mag),
            ("E_tot", self.e_tot()),
            ("E_kin_y", self.e_kin_y),
            ("E_mag_y", self.e_mag_y),
            ("divB_mean", self.divb_mean),
            ("divB_max", self.divb_max),
        ];
        out.extend(self.extra.iter().chain(&self.diagnostics).copied());
        out
    }

    /// How many of [`columns`](Self::columns) come before the extra energies.
    pub const CORE_COLUMNS: usize = 8;

    pub fn is_finite(&self) -> bool {
        self.e_tot().is_finite() && self.momentum.is_finite()
    }
}

/// Inserted by an equation of state whose pressure does not depend on u (a
/// barotropic gas): u is then only the integrated work, with no natural
/// zero, and its sign is not a failure.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct PassiveInternalEnergy;

/// Extra `summary.json` entries, filled by problems in the `Finalize` schedule.
#[derive(Resource, Clone, Debug, Default)]
pub struct SummaryExtras(pub BTreeMap<String, serde_json::Value>);

type MeasuredState = (
    &'static Mass,
    &'static Velocity,
    &'static InternalEnergy,
    &'static MagneticField,
    &'static Density,
    &'static SmoothingLength,
    &'static DivergenceB,
    &'static Pressure,
    Has<Frozen>,
);

/// The sums of one pass over the particles, each exact ([`ExactSum`]): the
/// figures depend neither on the order of the rows nor on how the particles
/// are split between ranks.
#[derive(Default)]
struct Sums {
    /// E_kin, E_kin,y, E_th, E_mag, E_mag,y, p_x, p_y, p_z, Σ h|∇·B|/|B|.
    terms: [ExactSum; 9],
    n_negative: u64,
    n_mag: u64,
    divb_max: f64,
}

pub fn measure_energies(
    q: Query<MeasuredState>,
    passive_u: Option<Res<PassiveInternalEnergy>>,
    arr: Res<ParticleArrays>,
    ranks: AllRanks,
    mut report: ResMut<EnergyReport>,
) {
    let u_floor = if passive_u.is_some() {
        f64::NEG_INFINITY
    } else {
        0.0
    };
    let mut s = Sums::default();
    for (m, v, u, b, rho, h, divb, p, frozen) in &q {
        if frozen {
            continue;
        }
        if crate::run_guards::unphysical(rho.0, p.0, u.0, u_floor) {
            s.n_negative += 1;
        }
        let (m, v, b) = (m.0, v.0, b.0);
        let vol = m / rho.0;
        let bmag = b.length();
        let divb_error = if bmag > 0.0 {
            s.n_mag += 1;
            let e = h.0 * divb.0.abs() / bmag;
            s.divb_max = s.divb_max.max(e);
            e
        } else {
            0.0
        };
        let terms = [
            0.5 * m * v.length_squared(),
            0.5 * m * v.y * v.y,
            m * u.0,
            0.5 * vol * b.length_squared(),
            0.5 * vol * b.y * b.y,
            m * v.x,
            m * v.y,
            m * v.z,
            divb_error,
        ];
        for (sum, t) in s.terms.iter_mut().zip(terms) {
            sum.add(t);
        }
    }
    let (t, n_negative, n_mag, divb_max) = match ranks.ranks() {
        Some(r) => (
            r.exact_sums(&s.terms),
            r.total(s.n_negative),
            r.total(s.n_mag),
            r.max(s.divb_max),
        ),
        None => (
            s.terms.iter().map(ExactSum::value).collect(),
            s.n_negative,
            s.n_mag,
            s.divb_max,
        ),
    };
    *report = EnergyReport {
        // Halo rows are other ranks' to evaluate.
        in_step: (0..arr.len()).all(|i| arr.rated[i] || arr.frozen[i] || arr.halo[i]),
        e_kin: t[0],
        e_kin_y: t[1],
        e_th: t[2],
        e_mag: t[3],
        e_mag_y: t[4],
        momentum: DVec3::new(t[5], t[6], t[7]),
        divb_mean: if n_mag > 0 { t[8] / n_mag as f64 } else { 0.0 },
        divb_max,
        n_negative,
        ..Default::default()
    };
}
