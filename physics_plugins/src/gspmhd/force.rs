//! The Godunov SPMHD rates of every particle (seed eq. 1.13, DESIGN §2). With
//! e_ij = (x_j − x_i)/|x_j − x_i|, a_i = |∂W(h_i)/∂r|/(Ω_iρ_i²), g_ij = a_i + a_j and
//! T*·e the interface traction of the pair Riemann problem ([`pair`](super::pair)).
//! The formulas are written for equal masses; with unequal masses every pair
//! weight m_j a_i becomes m_i a_i and m_j a_j becomes (m_j²/m_i) a_j, the form that
//! goes with ρ_i = m_i n_i ([`density`](super::density)) and keeps the pair terms
//! antisymmetric:
//!
//! * momentum: dv_i/dt = −Σ_j m_j g_ij T*_ij·e_ij − ξ B_i (∇·B)_i/ρ_i, with the
//!   symmetric (∇·B)_i/ρ_i = Σ_j m_j (B_i·e_ij a_i + B_j·e_ij a_j) of the Børve term;
//! * induction: d(B/ρ)_i/dt = (1/(Ω_iρ_i²)) Σ_j m_j (v_j − v_i)(B_i·∇_iW(h_i)) +
//!   Σ_j m_j U_ij (B_i·e_ij a_i + B_j·e_ij a_j), U_ij the upwind part of the
//!   characteristics' v⊥*; then dB/dt = ρ d(B/ρ)/dt + (B/ρ) dρ/dt with
//!   dρ_i/dt = (1/Ω_i) Σ_j m_j (v_i − v_j)·∇_iW(h_i), the derivative of the summation density;
//! * internal energy: du_i/dt = (P_i/ρ_i²) dρ_i/dt + ½ Σ_j m_j H_ij, where
//!   H_ij = a_i (T*·e − T_i·e)·v_ij + a_j (T*·e − T_j·e)·v_ij − (B_i·e a_i + B_j·e a_j) U_ij·(B_i − B_j)
//!   is the energy the pair dissipates (T_i the particle's own stress tensor,
//!   v_ij = v_i − v_j): the interface stress's work beyond each particle's own,
//!   plus the upwind diffusion of B⊥. H_ij = H_ji, and Σ m_i (du_i + v_i·dv_i +
//!   d(B_i²/2ρ_i)) = 0 term by term, so total energy is conserved by the
//!   semi-discrete equations (the Børve term and cleaning aside). An optional
//!   artificial conductivity ([`RateTerms::alpha_u`]) adds a pairwise, equally
//!   conservative exchange of u, and [`RateTerms::interpolated_volume`] replaces
//!   1/ρ² by the pair's interpolated V²_ij in the gas-pressure terms.
//!
//! Why not the seed's de_i/dt = −Σ_j m_j g_ij e·T*·v*: it conserves the same
//! total, but hands each particle its own side of the pair flux. In a low-β
//! flow the sign-indefinite mismatch between the Riemann stress work and the
//! induction equation's magnetic energy then lands in u, is amplified through the
//! pressure and destroys the Alfvén wave within a few periods (measured: t ≈ 3.7
//! at N = 32, t ≈ 0.8 at N = 128). Sharing each pair's H equally is stable.
//!
//! Equal shares are wrong where the pressures differ a lot, though: next to a
//! hot particle the interface pressure's work is mostly the hot side's, and half
//! of it taken from a cold neighbour drives that neighbour's u below zero (the
//! Sedov-like blast with P 10⁴ : 1 had hundreds of particles with P < 0 in its
//! first steps). So by default ([`HeatSplit::Upwind`]) the gas pressure's part of
//! the interface work goes the seed's way, by the interface velocity v*
//! of the longitudinal Riemann problem: particle i gets g P*_g (v_i − v*)·e in
//! place of ½ g P*_g v_ij·e (g = g_i + g_j, the force's pair weight), i.e.
//! g P*_g (v̄ − v*)·e more, v̄ = (v_i + v_j)/2, and j as much less: still
//! conservative pair by pair. P*_g = P*_tot − B⊥²/2 + B∥²/2 is the interface
//! gas pressure, the traction's normal part with the two particles' mean magnetic
//! pressure taken out, in [0, T*·e]. The magnetic work stays shared equally,
//! which keeps the Alfvén wave (whose gas pressure work is second order) stable.
//! Where the EOS ignores u (barotropic) the default `"auto"` shares equally:
//! the split moves no particle there, and equal shares are cheaper.
//! Pairs with a boundary particle keep equal shares: a wall particle does not
//! integrate its u, and with its unreconstructed hydrostatic pressure v* is not
//! zero at rest, so the upwind share would heat or cool the gas along the wall
//! (RT at 16 × 64 to t = 0.1: energy error 2.3e-5 against 3.3e-6 with equal
//! shares there).
//!
//! Each pair's Riemann problem is solved once, by its owner (the lower sorted
//! index), and both particles use that one traction with opposite signs:
//! momentum is conserved to round-off when ξ = 0.

use super::gradients::PrimitiveField;
use super::pair::{BalsaraFloors, JumpScale, PairFlux, fast_speeds, pair_flux};
use super::reconstruction::{LimiterRule, SeedRule, SlopeLimiter, VanLeerRule, reconstruct};
use super::shear_switch::balsara_factors;
use crate::eos::{Gamma, Gammas};
use crate::integrator::{RateTerm, StateDelta, Weights, part_of, weighted_parts};
use bevy_ecs::system::SystemParamItem;
use rayon::prelude::*;
use spmhd_engine::diagnostics::PassiveInternalEnergy;
use spmhd_engine::neighbours::{PairList, image_dx};
use spmhd_engine::prelude::*;

/// How each pair's Riemann problem is posed: the limiter of the
/// reconstruction to the midpoint (`Hydro.SlopeLimiter`), and which scalings
/// of the velocity jumps are on: `Hydro.LowMachCorrection` (normal jump, by
/// the pair's Mach number, [`pair_flux`]) and `Hydro.BalsaraSwitch` (normal
/// and transverse jumps, by the larger Balsara factor of the two,
/// [`shear_switch`](super::shear_switch)).
#[derive(Resource, Clone, Copy, Debug)]
pub struct PairScheme {
    pub limiter: SlopeLimiter,
    pub low_mach: bool,
    /// With the switch on: the lower bounds of its factor on each jump.
    pub balsara: Option<BalsaraFloors>,
}

/// The optional terms of the rates (`particle_rates`), from `[Hydro]`.
#[derive(Resource, Clone, Copy, Debug)]
pub struct RateTerms {
    /// ξ of the Børve et al. (2001) tensile-instability term (`FacSrcTermDivB`).
    pub xi_borve: f64,
    /// α_u of the artificial thermal conductivity (`ThermalConductivity`,
    /// Price 2008, JCP 227, 10040, eq. 28, signal speed √(|P_i − P_j|/ρ̄)): it
    /// smooths u where the pressure blips at a contact, the blip whose
    /// "surface tension" holds back the roll-up of a KH sheet; 0 = off. Measured
    /// on KH (README, scheme notes) it gains little at N = 64 and loses at N = 256,
    /// so no problem turns it on.
    pub alpha_u: f64,
    /// `InterpolatedVolume`: the pressure force and its work use Inutsuka's
    /// (2002, JCP 179, 238; 1/ρ interpolated linearly along the pair, derived for
    /// the Gaussian kernel) V²_ij(h) = h²C²/4 + D²,
    /// C = (1/ρ_i − 1/ρ_j)/|x_ij|, D = (1/ρ_i + 1/ρ_j)/2, in place of 1/ρ_i² and
    /// 1/ρ_j². Across a contact 1/ρ_i² and 1/ρ_j² differ by the density ratio
    /// squared, and the uneven pair weights push on a uniform P* (the GSPH form of
    /// SPH's surface tension); V²_ij is the same on both sides. The magnetic
    /// parts (own stresses, induction, ∇·B) keep 1/ρ², and the compression
    /// work P_i Σ_j (pair weight) v_ij·e uses the same weights as the force, so
    /// total energy stays conserved term by term.
    pub interpolated_volume: bool,
    /// How each pair's dissipation is shared between its particles (`HeatSplit`).
    pub heat_split: HeatSplit,
    /// `ConservativeInduction`: add v_i (∇·B)_i to the seed's d(B/ρ)/dt (eq.
    /// 1.13), which makes its main term Σ_j (c_i B_i·e v_j + c_j B_j·e v_i):
    /// pairwise antisymmetric, so Σ m B/ρ is exchanged, not made, as in the
    /// conservative (Godunov) form of the induction equation. The seed's form
    /// is that minus v_i (∇·B)_i, the Powell-like source that keeps a uniformly
    /// moving field unchanged on disordered particles but gives wrong jumps at
    /// shocks (Tóth 2000, JCP 161, 605, §5 for the 8-wave scheme): on Brio–Wu
    /// the slow shock's B_y jump misses its Rankine–Hugoniot value by 7%, and the
    /// plateau ahead of it moves at v_x −0.278 against −0.240 (docs/scheme.md).
    pub conservative_induction: bool,
}

/// How a pair's dissipation H_ij goes to its two particles (`Hydro.HeatSplit`,
/// module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeatSplit {
    /// Half to each.
    Equal,
    /// The gas pressure's work by the interface velocity v*, the rest half to each.
    Upwind,
}

impl HeatSplit {
    /// The parameter's values, in the order of [`HeatSplit::from_name`].
    pub const NAMES: [&'static str; 3] = ["auto", "upwind", "equal"];

    /// `"auto"` is upwind, unless the EOS ignores u (`passive_u`, a barotropic
    /// gas): then the split cannot change the flow, only how the conserved
    /// Σ m u is spread, and equal shares cost less (2e4 collapse: 8% less CPU).
    pub fn from_name(name: &str, passive_u: bool) -> Option<HeatSplit> {
        match name {
            "auto" if passive_u => Some(HeatSplit::Equal),
            "auto" | "upwind" => Some(HeatSplit::Upwind),
            "equal" => Some(HeatSplit::Equal),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            HeatSplit::Upwind => "upwind",
            HeatSplit::Equal => "equal",
        }
    }
}

/// Resolves `Hydro.HeatSplit` once every plugin is built (the EOS may be added
/// after the scheme), and records the choice in the run's metadata.
pub fn choose_heat_split(
    params: Res<Params>,
    passive_u: Option<Res<PassiveInternalEnergy>>,
    mut terms: ResMut<RateTerms>,
    mut meta: ResMut<RunMetadata>,
) {
    let name = params.str("Hydro", "HeatSplit");
    terms.heat_split = HeatSplit::from_name(name, passive_u.is_some())
        .expect("Hydro.HeatSplit is checked against HeatSplit::NAMES");
    meta.0
        .insert("heat_split".into(), terms.heat_split.name().into());
}

#[derive(Clone, Copy, Default)]
struct Rates {
    acc: DVec3,
    dudt: f64,
    dbdt: DVec3,
    vsig: f64,
}

impl Rates {
    fn as_kick(&self) -> StateDelta {
        StateDelta {
            v: self.acc,
            u: self.dudt,
            b: self.dbdt,
            psi: 0.0,
        }
    }
}

/// One particle's sums over its pairs, each pair's terms times a weight; the
/// rates are linear in them (the end of [`particle_rates`]).
#[derive(Clone, Copy, Default)]
struct PairSums {
    acc: DVec3,
    // ½ Σ_j m_j H_ij, plus the conductivity's exchange and, with
    // InterpolatedVolume, the compression work Σ_j (pair weight) P_i v_ij·e_ij
    heat: f64,
    db_main: DVec3, // Σ_j m_j (v_j − v_i)(B_i·e) |W'_i|
    db_upwind: DVec3,
    divb_sym: f64, // (∇·B)_i/ρ_i, symmetric form
    drho: f64,     // Ω_i dρ_i/dt
}

impl PairSums {
    /// Doubles in a kept part ([`RateTerm::PART_LEN`]).
    const LEN: usize = 12;

    fn write(&self, out: &mut [f64]) {
        let [a, b, c] = self.acc.to_array();
        let [d, e, f] = self.db_main.to_array();
        let [g, h, k] = self.db_upwind.to_array();
        out.copy_from_slice(&[
            a,
            b,
            c,
            self.heat,
            d,
            e,
            f,
            g,
            h,
            k,
            self.divb_sym,
            self.drho,
        ]);
    }

    fn read(p: &[f64]) -> PairSums {
        PairSums {
            acc: DVec3::new(p[0], p[1], p[2]),
            heat: p[3],
            db_main: DVec3::new(p[4], p[5], p[6]),
            db_upwind: DVec3::new(p[7], p[8], p[9]),
            divb_sym: p[10],
            drho: p[11],
        }
    }

    #[inline(always)]
    fn add(&mut self, w: f64, t: &PairSums) {
        self.acc += w * t.acc;
        self.heat += w * t.heat;
        self.db_main += w * t.db_main;
        self.db_upwind += w * t.db_upwind;
        self.divb_sym += w * t.divb_sym;
        self.drho += w * t.drho;
    }
}

/// Interface fluxes of every pair, solved once by the pair's owner
/// ([`PairList::owns`]), indexed by [`PairList::pair_of`].
#[derive(Resource, Default)]
pub struct PairFluxes {
    flux: Vec<PairFlux>,
}

impl PairFluxes {
    /// `n` pairs with zero fluxes (tests of the loops that read them).
    #[cfg(test)]
    pub(crate) fn zeros(n: usize) -> PairFluxes {
        PairFluxes {
            flux: vec![PairFlux::ZERO; n],
        }
    }

    /// `n` pairs with pseudo-random fluxes (tests of the loops that read them).
    #[cfg(test)]
    pub(crate) fn random(n: usize) -> PairFluxes {
        let r = |k: usize| crate::test_particles::uniform(k as u64) - 0.5;
        let v = |k: usize| DVec3::new(r(k), r(k + 1), r(k + 2));
        PairFluxes {
            flux: (0..n)
                .map(|p| PairFlux {
                    traction: v(10 * p),
                    upwind: v(10 * p + 3),
                    bn_jump: r(10 * p + 6),
                    v_star: r(10 * p + 7),
                })
                .collect(),
        }
    }

    /// The fluxes of pair-list entry `k`, in the orientation of its owner.
    #[inline(always)]
    pub fn of_entry(&self, pairs: &PairList, k: usize) -> &PairFlux {
        &self.flux[pairs.pair_of[k] as usize]
    }
}

/// Particles per parallel work item of the pair solve.
const CHUNK: usize = 256;

/// The fast magnetosonic speed of every particle, for this evaluation's v_sig.
#[derive(Resource, Default)]
pub struct FastSpeeds(pub Vec<f64>);

/// Solves the Riemann problem of every pair with a rated particle (all with a
/// global step, those with an active one with individual steps): what the
/// rates ([`RateTerms`]) of both kinds of step are summed from.
#[allow(clippy::too_many_arguments)]
pub fn solve_riemann_problems(
    arr: Res<ParticleArrays>,
    field: Res<PrimitiveField>,
    gamma: Gamma,
    scheme: Res<PairScheme>,
    mut fluxes: ResMut<PairFluxes>,
    mut speeds: ResMut<FastSpeeds>,
    mut work: ResMut<WorkCounters>,
) {
    let g = gamma.get();
    let shear = scheme
        .balsara
        .map(|floors| (balsara_factors(&arr, &field), floors));
    let jumps = PairJumps {
        low_mach: scheme.low_mach,
        shear: shear.as_ref().map(|(f, floors)| (f.as_slice(), *floors)),
    };
    let solve = match scheme.limiter {
        SlopeLimiter::Seed => solve_pairs::<SeedRule>,
        SlopeLimiter::VanLeer => solve_pairs::<VanLeerRule>,
    };
    solve(&arr, &field, g, jumps, &mut fluxes);
    speeds.0 = fast_speeds(&arr, g);
    // Own particles only: an active halo row is rated (for its pair list)
    // but updated by its owner.
    work.particle_updates += (0..arr.len())
        .filter(|&s| arr.rated[s] && !arr.halo[s])
        .count() as u64;
}

/// The GSPMHD force, induction and heating: pair terms from the pairs'
/// Riemann problems; v_sig is kept for the time step (boundary particles' too).
impl RateTerm for RateTerms {
    type Param = (
        Res<'static, RateTerms>,
        Res<'static, PairFluxes>,
        Res<'static, FastSpeeds>,
    );
    type Aside = f64;
    const EVALUATES_BOUNDARY: bool = true;

    fn rates<const W: usize>(
        (terms, fluxes, cf): &SystemParamItem<Self::Param>,
        a: &ParticleArrays,
        i: usize,
        w: &impl Weights<W>,
    ) -> ([StateDelta; W], f64) {
        let r = particle_rates(a, fluxes, &cf.0, **terms, i, |j| w.pair(j), |_, _| {});
        (r.map(|r| r.as_kick()), r[0].vsig)
    }

    const PART_LEN: usize = PairSums::LEN;

    fn rates_keeping(
        (terms, fluxes, cf): &SystemParamItem<Self::Param>,
        a: &ParticleArrays,
        i: usize,
        parts: &mut [f64],
    ) -> (StateDelta, f64) {
        let start = a.pairs.range(i).start;
        let keep = |kk, part: &PairSums| part.write(part_of(parts, start, kk, PairSums::LEN));
        let [r] = particle_rates(a, fluxes, &cf.0, **terms, i, |_| [1.0], keep);
        (r.as_kick(), r.vsig)
    }

    fn from_parts<const W: usize>(
        (terms, _, _): &SystemParamItem<Self::Param>,
        a: &ParticleArrays,
        i: usize,
        parts: &[f64],
        w: &impl Weights<W>,
    ) -> [StateDelta; W] {
        rates_from_parts(a, **terms, i, parts, w).map(|r| r.as_kick())
    }

    fn keep_aside(a: &mut ParticleArrays, i: usize, vsig: f64) {
        a.vsig[i] = vsig;
    }
}

/// The jump scalings of [`PairScheme`] for one evaluation: with the Balsara
/// switch on, the particles' factors and the floors.
#[derive(Clone, Copy)]
struct PairJumps<'a> {
    low_mach: bool,
    shear: Option<(&'a [f64], BalsaraFloors)>,
}

/// Solves the Riemann problem of every pair (with individual steps: of every
/// pair with an active particle) once, from its owner, with the
/// states reconstructed to the midpoint by the limiter `L`; orientation
/// e = owner → partner.
fn solve_pairs<L: LimiterRule>(
    a: &ParticleArrays,
    field: &PrimitiveField,
    gamma: Gammas,
    jumps: PairJumps,
    out: &mut PairFluxes,
) {
    let n = a.len();
    let pairs = &a.pairs;
    let PairJumps { low_mach, shear } = jumps;
    // The flux buffer is reused between steps (it holds ~10⁷ pairs in 3-D)
    // and only grows (with individual steps the count changes every step);
    // each chunk of particles writes the slice of the pairs it owns.
    if out.flux.len() < pairs.pair_count() {
        out.flux.resize(pairs.pair_count(), PairFlux::ZERO);
    }
    let mut rest = &mut out.flux[..];
    let mut parts = Vec::with_capacity(n.div_ceil(CHUNK));
    for c in 0..n.div_ceil(CHUNK) {
        let own = &pairs.owned_offsets;
        let len = (own[((c + 1) * CHUNK).min(n)] - own[c * CHUNK]) as usize;
        let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
        parts.push((c, mine));
        rest = tail;
    }
    parts.into_par_iter().for_each(|(c, mine)| {
        let mut fluxes = mine.iter_mut();
        for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
            let (qi, gi) = (&field.state[i], &field.grad[i]);
            for k in pairs.range(i) {
                let j = pairs.neighbours[k] as usize;
                let code = pairs.images[k];
                if !PairList::owns(i, j, code) {
                    continue;
                }
                let slot = fluxes.next().expect("one slot per owned pair");
                // With individual steps only the pairs of active particles
                // (on ranks the list holds no pair of two halo rows).
                if !(a.rated[i] || a.rated[j]) {
                    continue;
                }
                let dx = image_dx(a.pos[i], a.pos[j], a.grid.shift(code));
                let e = dx * -pairs.inv_r[k];
                let half = dx * -0.5;
                let (qj, gj) = (&field.state[j], &field.grad[j]);
                let mid_i = reconstruct::<L>(qi, gi, qj, half);
                let mid_j = reconstruct::<L>(qj, gj, qi, -half);
                let scale = match shear {
                    Some((f, floors)) => JumpScale::switched(low_mach, f[i].max(f[j]), floors),
                    None => JumpScale {
                        low_mach,
                        ..JumpScale::NONE
                    },
                };
                *slot = pair_flux(&mid_i, &mid_j, e, gamma.pair(i, j), scale);
            }
        }
    });
}

/// The rates of particle i from its pairs' terms, once for each of the `W`
/// weights `weights(j)` gives pair (i, j) (pairs with all weights zero are
/// skipped, their fluxes may be stale).
#[inline]
fn particle_rates<const W: usize>(
    a: &ParticleArrays,
    fluxes: &PairFluxes,
    cf: &[f64],
    terms: RateTerms,
    i: usize,
    weights: impl Fn(usize) -> [f64; W],
    mut keep: impl FnMut(usize, &PairSums),
) -> [Rates; W] {
    let (xi, vi, bi, rhoi, mi) = (a.pos[i], a.vel[i], a.b[i], a.rho[i], a.mass[i]);
    let fac_i = 1.0 / (a.omega[i] * rhoi * rhoi);
    let bi2 = bi.length_squared();
    let p_mag_i = 0.5 * bi2;
    let p_tot_i = a.pressure[i] + p_mag_i;
    let inv_omega_i = 1.0 / a.omega[i];
    let inv_rho_i = 1.0 / rhoi;
    let RateTerms {
        alpha_u,
        interpolated_volume,
        heat_split,
        ..
    } = terms;
    let hi = a.h[i];
    let mut sums = [PairSums::default(); W];
    let mut vsig = 2.0 * cf[i];
    for kk in a.pairs.range(i) {
        let j = a.pairs.neighbours[kk] as usize;
        let w = weights(j);
        if w == [0.0; W] {
            continue;
        }
        let code = a.pairs.images[kk];
        let (wi, wj) = (a.pairs.grad_i[kk], a.pairs.grad_j[kk]);
        let ai = wi * fac_i;
        let aj = wj / (a.omega[j] * a.rho[j] * a.rho[j]);
        if ai + aj == 0.0 {
            keep(kk, &PairSums::default());
            continue;
        }
        let dx = image_dx(xi, a.pos[j], a.grid.shift(code));
        let e = dx * -a.pairs.inv_r[kk];
        let flux = fluxes.of_entry(&a.pairs, kk);
        let (traction, v_star) = if PairList::owns(i, j, code) {
            (flux.traction, flux.v_star)
        } else {
            (-flux.traction, -flux.v_star)
        };
        // Pair weights m_i a_i and (m_j²/m_i) a_j (m_j a_i, m_j a_j for equal masses).
        let mass_j = a.mass[j] * (a.mass[j] / mi);
        let ci = mi * ai;
        let cj = mass_j * aj;

        let (bj, vij) = (a.b[j], vi - a.vel[j]);
        let bj2 = bj.length_squared();
        let (bni, bnj, vn) = (bi.dot(e), bj.dot(e), vij.dot(e));
        let bracket = bni * ci + bnj * cj;
        vsig = vsig.max(cf[i] + cf[j] + 3.0 * vn.max(0.0));

        // The force's weights g and the pair's dissipation H_ij (module doc).
        // With the interpolated volume the gas parts of T* and of the own
        // stresses take g = m|W'|V²_ij/Ω, the magnetic own stresses keep the
        // induction equation's c, and the compression work joins the pair sum.
        let (gi, gj, h_ij, compress) = if interpolated_volume {
            let inv_j = 1.0 / a.rho[j];
            let c = (inv_rho_i - inv_j) * a.pairs.inv_r[kk];
            let d2 = 0.25 * (inv_rho_i + inv_j) * (inv_rho_i + inv_j);
            let hj = a.h[j];
            let gi = mi * wi * inv_omega_i * (0.25 * hi * hi * c * c + d2);
            // m_j²/m_i |W'_j|/Ω_j = c_j ρ_j², without a second division by Ω_j
            let gj = cj * (a.rho[j] * a.rho[j]) * (0.25 * hj * hj * c * c + d2);
            let mag_i = p_mag_i * e - bni * bi;
            let mag_j = (0.5 * bj2) * e - bnj * bj;
            let t_v = traction.dot(vij);
            let h_ij = gi * (t_v - a.pressure[i] * vn) + gj * (t_v - a.pressure[j] * vn)
                - ci * mag_i.dot(vij)
                - cj * mag_j.dot(vij)
                - bracket * flux.upwind.dot(bi - bj);
            (gi, gj, h_ij, gi * a.pressure[i] * vn)
        } else {
            // Own stresses T·e = P_tot e − B_n B of each particle.
            let own_i = p_tot_i * e - bni * bi;
            let own_j = (a.pressure[j] + 0.5 * bj2) * e - bnj * bj;
            let h_ij = ci * (traction - own_i).dot(vij) + cj * (traction - own_j).dot(vij)
                - bracket * flux.upwind.dot(bi - bj);
            (ci, cj, h_ij, 0.0)
        };
        let conduction = if alpha_u > 0.0 {
            let rho_bar = 0.5 * (rhoi + a.rho[j]);
            let v_u = ((a.pressure[i] - a.pressure[j]).abs() / rho_bar).sqrt();
            let grad = 0.5 * (wi * inv_omega_i + wj / a.omega[j]);
            -alpha_u * a.mass[j] * v_u * (a.u[i] - a.u[j]) * grad / rho_bar
        } else {
            0.0
        };
        let share = match heat_split {
            HeatSplit::Equal => 0.5 * h_ij,
            HeatSplit::Upwind if a.frozen[i] || a.frozen[j] => 0.5 * h_ij,
            HeatSplit::Upwind => {
                let p_eff = traction.dot(e);
                let bn = 0.5 * (bni + bnj);
                let bt2 = 0.5 * (bi2 - bni * bni + bj2 - bnj * bnj);
                let p_gas = (p_eff + 0.5 * (bn * bn - bt2)).clamp(0.0, p_eff.max(0.0));
                let v_mean = 0.5 * (vi + a.vel[j]).dot(e);
                0.5 * h_ij + (gi + gj) * p_gas * (v_mean - v_star)
            }
        };
        let part = PairSums {
            acc: -((gi + gj) * traction),
            heat: share + conduction + compress,
            db_main: -((mi * bni * wi) * vij),
            db_upwind: bracket * flux.upwind,
            divb_sym: bracket,
            drho: mi * vn * wi,
        };
        keep(kk, &part);
        for (s, &w) in sums.iter_mut().zip(&w) {
            s.add(w, &part);
        }
    }
    finish(a, terms, i, sums, vsig)
}

/// Particle i's rates from the parts kept from an evaluation of its pairs
/// (one per entry of its list, as [`particle_rates`] gave them), weighted by
/// `w`: the same as evaluating the pairs again with those weights.
fn rates_from_parts<const W: usize>(
    a: &ParticleArrays,
    terms: RateTerms,
    i: usize,
    kept: &[f64],
    w: &impl Weights<W>,
) -> [Rates; W] {
    let mut sums = [PairSums::default(); W];
    for (w, part) in weighted_parts(a, i, kept, PairSums::LEN, w) {
        let part = PairSums::read(part);
        for (s, &w) in sums.iter_mut().zip(&w) {
            s.add(w, &part);
        }
    }
    finish(a, terms, i, sums, 0.0)
}

/// Particle i's rates from its weighted pair sums (linear in them).
fn finish<const W: usize>(
    a: &ParticleArrays,
    terms: RateTerms,
    i: usize,
    sums: [PairSums; W],
    vsig: f64,
) -> [Rates; W] {
    let (xi_borve, interpolated_volume, conservative_induction) = (
        terms.xi_borve,
        terms.interpolated_volume,
        terms.conservative_induction,
    );
    let (vi, bi, rhoi) = (a.vel[i], a.b[i], a.rho[i]);
    let fac_i = 1.0 / (a.omega[i] * rhoi * rhoi);
    sums.map(|s| {
        let acc = s.acc - (xi_borve * s.divb_sym) * bi;
        let drho_dt = s.drho / a.omega[i];
        let mut db_over_rho = fac_i * s.db_main + s.db_upwind;
        if conservative_induction {
            db_over_rho += vi * s.divb_sym;
        }
        let dbdt = rhoi * db_over_rho + (drho_dt / rhoi) * bi;
        Rates {
            acc,
            dudt: if interpolated_volume {
                s.heat
            } else {
                a.pressure[i] / (rhoi * rhoi) * drho_dt + s.heat
            },
            dbdt,
            vsig,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_particles::{TestWeights, particles, set_moving};

    /// The rates from kept parts are those of evaluating the pairs again, to
    /// the bit, with each option that changes the pair terms.
    #[test]
    fn kept_parts_give_the_same_rates() {
        let mut a = particles();
        set_moving(&mut a);
        let fluxes = PairFluxes::random(a.pairs.pair_count());
        let cf: Vec<f64> = a.pressure.iter().map(|p| 1.0 + p).collect();
        let bits = |r: &Rates| {
            let [x, y, z] = r.acc.to_array();
            let [bx, by, bz] = r.dbdt.to_array();
            [x, y, z, r.dudt, bx, by, bz].map(f64::to_bits)
        };
        for (interpolated_volume, heat_split, conservative_induction) in [
            (false, HeatSplit::Upwind, false),
            (true, HeatSplit::Equal, true),
        ] {
            let terms = RateTerms {
                xi_borve: 0.5,
                alpha_u: 0.1,
                interpolated_volume,
                heat_split,
                conservative_induction,
            };
            for i in 0..a.len() {
                let start = a.pairs.range(i).start;
                let mut parts = vec![f64::NAN; a.pairs.range(i).len() * PairSums::LEN];
                let keep =
                    |kk, p: &PairSums| p.write(part_of(&mut parts, start, kk, PairSums::LEN));
                particle_rates(&a, &fluxes, &cf, terms, i, |_| [1.0], keep);
                let w = |j| TestWeights.pair(j);
                let again = particle_rates(&a, &fluxes, &cf, terms, i, w, |_, _| {});
                let kept = rates_from_parts(&a, terms, i, &parts, &TestWeights);
                assert_eq!(
                    again.map(|r| bits(&r)),
                    kept.map(|r| bits(&r)),
                    "particle {i}"
                );
            }
        }
    }

    #[test]
    fn auto_shares_equally_only_where_the_eos_ignores_u() {
        assert_eq!(HeatSplit::from_name("auto", false), Some(HeatSplit::Upwind));
        assert_eq!(HeatSplit::from_name("auto", true), Some(HeatSplit::Equal));
        assert_eq!(
            HeatSplit::from_name("upwind", true),
            Some(HeatSplit::Upwind)
        );
        assert_eq!(HeatSplit::from_name("equal", false), Some(HeatSplit::Equal));
        assert_eq!(HeatSplit::from_name("half", false), None);
    }
}
