//! Hyperbolic divergence cleaning (Dedner et al. 2002 GLM, Lagrangian form;
//! seed eqs. 1.13–1.14) in the variables of Tricco, Price & Bate (2016, JCP
//! 322, 326): each particle carries ψ̃ = ψ/c_h (DESIGN §1: the seed's discrete
//! ψ equation carries one factor c_h, i.e. it evolves ψ/c_h), and
//!
//! dB_i/dt ∋ −ρ_i Σ_j m_j (c_hψ̃)*_ij (a_i + a_j) e_ij, a_i = |∂W(h_i)/∂r|/(Ω_iρ_i²),
//! dψ̃_i/dt = −c_h,i (∇·B)_i − ψ̃_i/τ_i − ½ ψ̃_i (∇·v)_i,  τ_i = h_i/(σ c_h,i),
//!
//! with (∇·B)_i and (∇·v)_i in the difference form and c_h the largest fast
//! magnetosonic speed (with individual time steps: the largest the particle's
//! own step resolves, see `Speeds`, the larger of the two in a pair's
//! jump term). Why ψ̃: the exchange between B and ψ̃ then conserves
//! E_mag + E_ψ, E_ψ = Σ m ψ̃²/(2ρ), for any c_h that varies between particles and
//! in time, and the ½ψ̃∇·v term (in place of the seed's v·∇ψ) keeps E_ψ unchanged
//! under compression, so cleaning can only remove energy. With ψ itself, a
//! per-particle c_h breaks that balance (Tricco et al. show the runaway). The
//! interface value is the solution of the (B∥, ψ) Riemann problem (Dedner et al.
//! 2002, eq. 42): (c_hψ̃)* = mean − (c_h/2)[B·e], with the mean taken in the
//! energy-conjugate symmetric form (c_h,i ψ̃_i a_i + c_h,j ψ̃_j a_j)/(a_i + a_j)
//! and [B·e] the jump of the states the pair's Riemann problem reconstructed to
//! the midpoint ([`PairFlux::bn_jump`](crate::gspmhd::pair::PairFlux::bn_jump)).
//! The jump term diffuses ∇·B itself.
//! Why the reconstructed jump and not B_j − B_i: summed over all pair
//! orientations the raw jump is a resistivity ~ c_h h (c_h the fastest signal
//! speed anywhere) acting on all of B, not only on its divergent part; it
//! reconnected the field lines bent by the 40 × 80 Rayleigh–Taylor spike at B0 = 0.1
//! (E_kin_y grew to 4.1× its start where field tension stops the growth; 1.0× with
//! the term off). The reconstructed jump is second order in smooth flow and
//! stays first order at discontinuities. The cleaning term moves magnetic energy into ψ̃ (and the
//! damping removes it); that energy is not returned to the gas. It is booked as
//! `E_cleaned`, the running integral of −Σ m B·(dB/dt)_clean/ρ, which enters
//! E_tot and has its own `Energy.dat` column, so E_tot stays conserved; the
//! `E_psi` column is the part of it still held in ψ̃ (E_cleaned − E_psi is what the
//! damping and the jump term dissipated, and never falls).

use crate::gspmhd::force::{FastSpeeds, PairFluxes};
use crate::integrator::timestep::Cfl;
use crate::integrator::{
    AddRateTerm, Booking, ParticleSteps, RateTerm, StateDelta, TermKind, TermSet, Weights, part_of,
    weighted_parts,
};
use bevy_ecs::system::SystemParamItem;
use rayon::prelude::*;
use spmhd_engine::neighbours::image_dx;
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::AllRanks;

/// σ of τ = h/(σ c_h) (`Hydro.DivergenceCleaningDampingParameter`).
#[derive(Resource, Clone, Copy, Debug)]
pub struct GlmCleaning {
    pub sigma: f64,
}

pub struct GlmCleaningPlugin;

impl Plugin for GlmCleaningPlugin {
    fn build(&self, app: &mut App) {
        let sigma = app
            .world()
            .resource::<Params>()
            .f64("Hydro", "DivergenceCleaningDampingParameter");
        app.insert_resource(GlmCleaning { sigma })
            .init_resource::<CleaningSpeeds>()
            .add_systems(
                Step,
                cleaning_speeds.in_set(TermSet::Prepare(TermKind::Cleaning)),
            )
            .add_rate_term::<GlmCleaning>(TermKind::Cleaning)
            .add_systems(Measure, report_psi_energy.in_set(MeasureSet::Cleaning));
    }
}

/// c_h of every particle for this evaluation (with individual steps, after
/// the new steps are assigned: [`TermKind`]).
fn cleaning_speeds(
    arr: Res<ParticleArrays>,
    fast: Res<FastSpeeds>,
    cfl: Res<Cfl>,
    steps: ParticleSteps,
    ranks: AllRanks,
    mut speeds: ResMut<CleaningSpeeds>,
) {
    // The largest fast speed of the whole run, on every rank.
    let c = ranks.max(fast.0.iter().copied().fold(0.0, f64::max));
    speeds.0 = if steps.individual() {
        Speeds::Local(
            (0..arr.len())
                .into_par_iter()
                .with_min_len(1024)
                .map(|i| match steps.step_of(i) {
                    Some(dt) if dt > 0.0 => c.min(cfl.0 * arr.h[i] / dt),
                    _ => c,
                })
                .collect(),
        )
    } else {
        Speeds::Global(c)
    };
}

type CleaningParam = (
    Res<'static, GlmCleaning>,
    Res<'static, PairFluxes>,
    Res<'static, CleaningSpeeds>,
);

/// The pair terms of the B–ψ̃ exchange and the damping of ψ̃; ∇·B is kept for
/// every particle, boundary ones included.
impl RateTerm for GlmCleaning {
    type Param = CleaningParam;
    type Aside = f64;
    const BOOKED: Option<Booking> = Some(Booking::new("E_cleaned", "cleaning"));
    const EVALUATES_BOUNDARY: bool = true;

    fn rates<const W: usize>(
        (glm, fluxes, c_h): &SystemParamItem<CleaningParam>,
        a: &ParticleArrays,
        i: usize,
        w: &impl Weights<W>,
    ) -> ([StateDelta; W], f64) {
        let sums = cleaning_rates(a, fluxes, &c_h.0, i, |j| w.pair(j), |_, _| {});
        finish(a, &c_h.0, glm.sigma, i, sums, w.own())
    }

    const PART_LEN: usize = CleaningPart::LEN;

    fn rates_keeping(
        (glm, fluxes, c_h): &SystemParamItem<CleaningParam>,
        a: &ParticleArrays,
        i: usize,
        parts: &mut [f64],
    ) -> (StateDelta, f64) {
        let start = a.pairs.range(i).start;
        let keep =
            |kk, part: &CleaningPart| part.write(part_of(parts, start, kk, CleaningPart::LEN));
        let sums = cleaning_rates(a, fluxes, &c_h.0, i, |_| [1.0], keep);
        let ([d], divb) = finish(a, &c_h.0, glm.sigma, i, sums, [1.0]);
        (d, divb)
    }

    fn from_parts<const W: usize>(
        (glm, _, c_h): &SystemParamItem<CleaningParam>,
        a: &ParticleArrays,
        i: usize,
        parts: &[f64],
        w: &impl Weights<W>,
    ) -> [StateDelta; W] {
        let sums = sums_from_parts(a, i, parts, w);
        finish(a, &c_h.0, glm.sigma, i, sums, w.own()).0
    }

    fn keep_aside(a: &mut ParticleArrays, i: usize, divb: f64) {
        a.divb[i] = divb;
    }

    /// Magnetic energy into ψ̃: −m B·dB/ρ.
    fn booked(
        _: &SystemParamItem<CleaningParam>,
        a: &ParticleArrays,
        i: usize,
        d: &StateDelta,
    ) -> f64 {
        -(a.mass[i] * a.b[i].dot(d.b) / a.rho[i])
    }
}

fn report_psi_energy(
    psi: Query<(&Mass, &Density, &Psi)>,
    ranks: AllRanks,
    mut report: ResMut<EnergyReport>,
) {
    // Exact: the same bits for any order of the particles and of the ranks.
    let e_psi = ranks.sum(psi.iter().map(|(m, rho, p)| 0.5 * m.0 * p.0 * p.0 / rho.0));
    report.diagnostics.push(("E_psi", e_psi));
}

/// c_h of a particle: the largest fast speed anywhere, or with individual time
/// steps CFL · h_i/Δt_i (Δt_i the longer of its last and next step, known
/// since the cleaning terms are evaluated after the steps are assigned), the
/// speed of a signal that crosses CFL smoothing
/// lengths in the particle's step (as v_sig does in the CFL step), capped at the
/// global value: a global c_h would need every particle to take the global
/// step. It is never below the fastest speed in the particle's neighbourhood
/// (Δt_i ≤ CFL h_i/v_sig,i, v_sig,i ≥ c_f,i + c_f,j).
/// Measured on the Sedov-like blast at 128²: mean h|∇·B|/|B| 3.9e-3, against
/// 4.5e-3 with half this speed.
#[derive(Resource, Default)]
pub struct CleaningSpeeds(Speeds);

/// c_h: one for all particles, or one per particle.
enum Speeds {
    Global(f64),
    Local(Vec<f64>),
}

impl Default for Speeds {
    fn default() -> Self {
        Speeds::Global(0.0)
    }
}

impl Speeds {
    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        match self {
            Speeds::Global(c) => *c,
            Speeds::Local(c) => c[i],
        }
    }
}

/// What pair (i, j) adds to particle i's sums, unweighted (and those sums).
#[derive(Clone, Copy, Default)]
struct CleaningPart {
    divb: f64,
    divv: f64,
    /// The symmetric part of ∇(c_h ψ̃), with the jump term.
    grad_psi: DVec3,
}

impl CleaningPart {
    /// Doubles in a kept part ([`RateTerm::PART_LEN`]).
    const LEN: usize = 5;

    fn write(&self, out: &mut [f64]) {
        let [x, y, z] = self.grad_psi.to_array();
        out.copy_from_slice(&[self.divb, self.divv, x, y, z]);
    }

    fn read(p: &[f64]) -> CleaningPart {
        CleaningPart {
            divb: p[0],
            divv: p[1],
            grad_psi: DVec3::new(p[2], p[3], p[4]),
        }
    }
}

/// `sums[k] += w[k] part` for each of the `W` weightings.
#[inline(always)]
fn add_weighted<const W: usize>(sums: &mut [CleaningPart; W], w: [f64; W], part: &CleaningPart) {
    for (s, w) in sums.iter_mut().zip(w) {
        s.divb += w * part.divb;
        s.divv += w * part.divv;
        s.grad_psi += w * part.grad_psi;
    }
}

/// The cleaning parts of dB/dt and dψ̃/dt from particle i's pair sums, with
/// `own` the damping term's weights; and ∇·B (of the first weighting).
fn finish<const W: usize>(
    a: &ParticleArrays,
    c_h: &Speeds,
    sigma: f64,
    i: usize,
    sums: [CleaningPart; W],
    own: [f64; W],
) -> ([StateDelta; W], f64) {
    let (psii, rhoi, hi) = (a.psi[i], a.rho[i], a.h[i]);
    let ch_i = c_h.at(i);
    let norm = 1.0 / (a.omega[i] * rhoi);
    let deltas = std::array::from_fn(|k| {
        let s = sums[k];
        let divb = s.divb * norm;
        StateDelta {
            b: -rhoi * s.grad_psi,
            psi: -ch_i * divb - own[k] * (sigma * ch_i * psii / hi) - 0.5 * psii * s.divv * norm,
            ..Default::default()
        }
    });
    (deltas, sums[0].divb * norm)
}

/// Particle i's pair sums from the `parts` kept from an evaluation of its
/// pairs (one per entry of its list), weighted by `w`: the same as
/// [`cleaning_rates`] with those weights.
fn sums_from_parts<const W: usize>(
    a: &ParticleArrays,
    i: usize,
    parts: &[f64],
    w: &impl Weights<W>,
) -> [CleaningPart; W] {
    let mut sums = [CleaningPart::default(); W];
    for (w, part) in weighted_parts(a, i, parts, CleaningPart::LEN, w) {
        add_weighted(&mut sums, w, &CleaningPart::read(part));
    }
    sums
}

/// Particle i's pair sums (∇·B and ∇·v times Ω_i ρ_i, the ψ̃ gradient), once
/// for each of the `W` weights:
/// `weights(j)` of pair (i, j) (pairs with all weights zero are skipped);
/// `keep` is given each entry's part.
fn cleaning_rates<const W: usize>(
    a: &ParticleArrays,
    fluxes: &PairFluxes,
    c_h: &Speeds,
    i: usize,
    weights: impl Fn(usize) -> [f64; W],
    mut keep: impl FnMut(usize, &CleaningPart),
) -> [CleaningPart; W] {
    let (xi, bi, vi, psii, rhoi) = (a.pos[i], a.b[i], a.vel[i], a.psi[i], a.rho[i]);
    let fac_i = 1.0 / (a.omega[i] * rhoi * rhoi);
    let ch_i = c_h.at(i);
    let mut sums = [CleaningPart::default(); W];
    for kk in a.pairs.range(i) {
        let j = a.pairs.neighbours[kk] as usize;
        let w = weights(j);
        if w == [0.0; W] {
            continue;
        }
        let dx = image_dx(xi, a.pos[j], a.grid.shift(a.pairs.images[kk]));
        let (wi, wj) = (a.pairs.grad_i[kk], a.pairs.grad_j[kk]);
        let e = dx * -a.pairs.inv_r[kk];
        // Volume-weighted as in the force: m_i a_i and (m_j²/m_i) a_j.
        let mi = a.mass[i];
        let ci = mi * wi * fac_i;
        let cj = a.mass[j] * (a.mass[j] / mi) * wj / (a.omega[j] * a.rho[j] * a.rho[j]);
        // Interface (c_h ψ̃)*: the symmetric part and the jump term −(c_h/2)[B·e].
        let ch_j = c_h.at(j);
        let jump = 0.5 * ch_i.max(ch_j) * fluxes.of_entry(&a.pairs, kk).bn_jump * (ci + cj);
        let part = CleaningPart {
            divb: mi * (a.b[j] - bi).dot(e) * wi,
            divv: mi * (a.vel[j] - vi).dot(e) * wi,
            grad_psi: (ch_i * psii * ci + ch_j * a.psi[j] * cj - jump) * e,
        };
        keep(kk, &part);
        add_weighted(&mut sums, w, &part);
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_particles::{TestWeights, particles, set_moving, uniform};

    /// dE/dt of the cleaning terms: Σ m B·dB/ρ (E_mag) and Σ m ψ̃ dψ̃/ρ (E_ψ).
    fn energy_rates(a: &ParticleArrays, c_h: &Speeds, sigma: f64) -> (f64, f64, f64) {
        let fluxes = PairFluxes::zeros(a.pairs.pair_count());
        let (mut mag, mut psi, mut scale) = (0.0, 0.0, 0.0);
        for i in 0..a.len() {
            let sums = cleaning_rates(a, &fluxes, c_h, i, |_| [1.0], |_, _| {});
            let ([d], _) = finish(a, c_h, sigma, i, sums, [1.0]);
            let (dm, dp) = (
                a.mass[i] * a.b[i].dot(d.b) / a.rho[i],
                a.mass[i] * a.psi[i] * d.psi / a.rho[i],
            );
            mag += dm;
            psi += dp;
            scale += dm.abs() + dp.abs();
        }
        (mag, psi, scale)
    }

    #[test]
    fn exchange_with_psi_conserves_energy_for_per_particle_speeds() {
        let a = particles();
        // c_h over a factor 10 between neighbours, as with individual steps.
        let c_h = Speeds::Local(
            (0..a.len() as u64)
                .map(|i| 0.5 + 4.5 * uniform(37 * i))
                .collect(),
        );
        let (mag, psi, scale) = energy_rates(&a, &c_h, 0.0);
        assert!(
            mag.abs() > 1e-3 * scale,
            "the exchange acts: {mag:.3e} of {scale:.3e}"
        );
        assert!(
            (mag + psi).abs() < 1e-13 * scale,
            "dE_mag/dt {mag:.6e} + dE_psi/dt {psi:.6e}"
        );
        // The damping only removes energy.
        let (mag, psi, _) = energy_rates(&a, &c_h, 0.5);
        assert!(mag + psi < -1e-3 * scale, "with damping: {:.3e}", mag + psi);
    }
    /// The sums from kept parts are those of evaluating the pairs again, to the bit.
    #[test]
    fn kept_parts_give_the_same_sums() {
        let mut a = particles();
        set_moving(&mut a);
        let c_h = Speeds::Local((0..a.len() as u64).map(|i| 1.0 + uniform(71 * i)).collect());
        let fluxes = PairFluxes::random(a.pairs.pair_count());
        let bits = |s: &CleaningPart| {
            [s.divb, s.divv, s.grad_psi.x, s.grad_psi.y, s.grad_psi.z].map(f64::to_bits)
        };
        for i in 0..a.len() {
            let start = a.pairs.range(i).start;
            let mut parts = vec![f64::NAN; a.pairs.range(i).len() * CleaningPart::LEN];
            let keep =
                |kk, p: &CleaningPart| p.write(part_of(&mut parts, start, kk, CleaningPart::LEN));
            cleaning_rates(&a, &fluxes, &c_h, i, |_| [1.0], keep);
            let w = |j| TestWeights.pair(j);
            let again = cleaning_rates(&a, &fluxes, &c_h, i, w, |_, _| {});
            let kept = sums_from_parts(&a, i, &parts, &TestWeights);
            assert_eq!(
                again.map(|s| bits(&s)),
                kept.map(|s| bits(&s)),
                "particle {i}"
            );
        }
    }
}
