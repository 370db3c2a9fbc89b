//! Newtonian self-gravity of the gas (seed §2.2.6), G = 1 in the seed's units
//! (DESIGN §4): a Barnes–Hut [`Octree`] of all fluid particles is built each
//! evaluation and walked for every rated particle, kernel-softened with the
//! particle's own smoothing length ([`Softening`]), so gravity and
//! hydrodynamics soften alike. The box is isolated: no periodic images.
//!
//! E_grav = ½ Σ m_i φ_i goes into `Energy.dat` and E_tot. With individual time
//! steps only the active particles' forces and potentials are evaluated; an
//! inactive particle's φ is that of its last evaluation (the `E_grav` rows
//! between block ends are approximate, like its predicted state).
//!
//! Boundary ([`Frozen`]) particles neither attract nor are attracted.
//!
//! On several ranks the tree is of the rank's own particles, and the other
//! ranks' parts of the field come from their locally essential trees
//! ([`TargetBox`], `octree/essential.rs`): the field is then the single
//! tree's to its accuracy, not to its bits.
//!
//! Adaptive softening (Price & Monaghan 2007, §2.3): h_i varies with ρ_i, so
//! the softened potential energy depends on the positions through h as well;
//! its gradient adds, over the SPH neighbours,
//!
//! a_i ∋ ½ Σ_j [m_i ζ_i/Ω_i |W′(h_i)| + (m_j²/m_i) ζ_j/Ω_j |W′(h_j)|] e_ij,
//! ζ_i = (∂h_i/∂ρ_i) Σ_j m_j ∂φ(r_ij, h_i)/∂h_i,  ∂h/∂ρ = −h/(3ρ),
//!
//! (with the pair weights of the engine's number-density ρ_i = m_i Σ_j W_ij(h_i)),
//! without which the total energy drifts as the core's h shrinks.

use super::octree::{Field, Octree, TargetBox};
use super::softening::Softening;
use crate::integrator::{AddRateTerm, RateTerm, StateDelta, TermKind, TermSet, Weights};
use rayon::prelude::*;
use spmhd_engine::decomposition::step::HaloRows;
use spmhd_engine::neighbours::image_dx;
use spmhd_engine::prelude::*;
use spmhd_engine::ranks::{AllRanks, Ranks, from_wire, to_wire};

spmhd_engine::particle_column!(
    /// Gravitational potential φ at the particle from its last evaluation (G = 1).
    pub struct GravitationalPotential(f64) as "gravity.potential"
);

spmhd_engine::particle_column!(
    /// ζ from the particle's last evaluation: with individual time steps an
    /// inactive neighbour of a rated particle has no list of all its own
    /// neighbours to sum it from (restored, so a resumed block is bitwise).
    pub struct KeptZeta(f64) as "gravity.zeta"
);

/// The run's softening table and opening angle.
#[derive(Resource, Clone, Debug)]
pub struct SelfGravity {
    pub softening: Softening,
    pub opening_angle: f64,
}

/// This evaluation's gravity, in the sorted order of the [`ParticleArrays`]
/// (zero for particles not evaluated).
#[derive(Resource, Default)]
struct GravityField {
    acc: Vec<DVec3>,
    potential: Vec<f64>,
}

/// Adds self-gravity with `Gravity.OpeningAngle`.
pub struct SelfGravityPlugin;

impl Plugin for SelfGravityPlugin {
    fn build(&self, app: &mut App) {
        let params = app.world().resource::<Params>();
        let theta = params.f64("Gravity", "OpeningAngle");
        let kernel = app.world().resource::<KernelChoice>().0;
        let softening = spmhd_engine::with_kernel!(kernel, K => Softening::of_kernel::<K>());
        app.insert_resource(SelfGravity {
            softening,
            opening_angle: theta,
        })
        .init_resource::<GravityField>()
        // φ of a particle not evaluated this step is its last one's: a
        // particle that moves to another rank takes it along (E_grav of the
        // rows inside a block), a halo row needs none.
        .add_particle_column::<GravitationalPotential>(Persistence::Carried.owner_only())
        // A halo row's ζ is its owner's, shared after it is made.
        .add_particle_column::<KeptZeta>(Persistence::Restored.owner_only())
        .add_systems(Setup, require_isolated_3d.in_set(SetupSet::Prepare))
        .add_systems(
            Setup,
            potential_on_resume
                .in_set(SetupSet::Prepare)
                .run_if(resource_exists::<RestoreFrom>),
        )
        .add_systems(
            Step,
            evaluate_field.in_set(TermSet::Prepare(TermKind::Sources)),
        )
        .add_rate_term::<GravityField>(TermKind::Sources)
        .add_systems(Step, store_potential.in_set(StepSet::Scatter))
        .add_systems(Measure, report_potential_energy.in_set(MeasureSet::Gravity));
        app.world_mut().resource_mut::<RunMetadata>().0.insert(
            "gravity".into(),
            serde_json::json!({"self": {"G": 1.0, "opening_angle": theta}}),
        );
    }
}

fn require_isolated_3d(
    domain: Res<Domain>,
    earlier: Option<Res<SetupError>>,
    mut commands: Commands,
) {
    // A failed spawn leaves the default box: report its error, not this one.
    if earlier.is_none() && (domain.dim != 3 || domain.periodic.iter().any(|&p| p)) {
        commands.insert_resource(SetupError(format!(
            "self-gravity needs an isolated 3-D box (no periodic axis); this problem's box is {}-D with periodic axes {:?}",
            domain.dim, domain.periodic
        )));
    }
}

/// A recording does not hold φ: a resumed run evaluates it at the restored
/// positions, so that its first `Energy.dat` row has E_grav (all particles
/// are in step at a snapshot, so this is the φ the uninterrupted run had;
/// on several ranks, to the tree's accuracy).
fn potential_on_resume(
    gravity: Res<SelfGravity>,
    ranks: AllRanks,
    mut q: Query<
        (
            &ParticleId,
            &Position,
            &Mass,
            &SmoothingLength,
            &mut GravitationalPotential,
        ),
        Without<Frozen>,
    >,
) {
    let mut rows: Vec<_> = q.iter_mut().collect();
    rows.sort_by_key(|r| r.0.0);
    let pos: Vec<DVec3> = rows.iter().map(|r| r.1.0).collect();
    let mass: Vec<f64> = rows.iter().map(|r| r.2.0).collect();
    let h: Vec<f64> = rows.iter().map(|r| r.3.0).collect();
    let fields = tree_fields(&gravity, ranks.ranks(), &pos, &mass, &h, |_| true);
    for (r, f) in rows.iter_mut().zip(fields) {
        r.4.0 = f.potential;
    }
}

/// The field at each source particle `t` for which `wanted(t)` holds (zero
/// elsewhere), each skipping itself: from one tree of all of them, and on
/// several ranks (`ranks`) — the sources being this rank's own particles —
/// also from the other ranks' essential trees for the box of this rank's
/// wanted ones ([`TargetBox`]). Every rank must call it at the same point.
fn tree_fields(
    gravity: &SelfGravity,
    ranks: Option<&Ranks>,
    pos: &[DVec3],
    mass: &[f64],
    h: &[f64],
    wanted: impl Fn(usize) -> bool + Sync,
) -> Vec<Field> {
    let soft = &gravity.softening;
    let tree = Octree::build(pos, mass, h, soft, gravity.opening_angle);
    let Some(ranks) = ranks else {
        return tree.fields_where(wanted, soft);
    };
    let mine = TargetBox::to_values(&tree.target_boxes(&wanted));
    let me = ranks.rank();
    let parcels: Vec<Vec<u8>> = ranks
        .0
        .all_gather(&to_wire(&mine))
        .iter()
        .enumerate()
        .map(|(r, b)| {
            let boxes = TargetBox::from_values(&from_wire::<f64>(b));
            if r == me || boxes.is_empty() || pos.is_empty() {
                Vec::new()
            } else {
                to_wire(&tree.essential_for(&boxes).to_values())
            }
        })
        .collect();
    let imported: Vec<Octree> = ranks
        .0
        .all_to_all(&parcels)
        .iter()
        .filter(|b| !b.is_empty())
        .map(|b| Octree::from_values(&from_wire::<f64>(b)))
        .collect();
    tree.fields_with(&imported, wanted, soft)
}

/// Builds the tree and evaluates the gravity of every rated fluid particle
/// (this rank's own: the halo's rows are their owners' to evaluate).
fn evaluate_field(
    mut sorted: Sorted<&mut KeptZeta>,
    gravity: Res<SelfGravity>,
    ranks: AllRanks,
    halo: HaloRows,
    mut field: ResMut<GravityField>,
) {
    let a = sorted.arrays();
    let sources: Vec<usize> = (0..a.len())
        .filter(|&i| !a.frozen[i] && !a.halo[i])
        .collect();
    let pick = |v: &Vec<f64>| sources.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let pos: Vec<DVec3> = sources.iter().map(|&i| a.pos[i]).collect();
    let results = tree_fields(
        &gravity,
        ranks.ranks(),
        &pos,
        &pick(&a.mass),
        &pick(&a.h),
        |t| a.rated[sources[t]],
    );
    let mut zeta = zeta(a, &gravity.softening);
    sorted.keep_rated_recall_near(&mut zeta, |k| &mut k.0);
    // A halo row's list may lack neighbours: its owner's ζ.
    halo.share(sorted.arrays(), &mut zeta);
    let a = sorted.arrays();
    field.acc.clear();
    field.acc.resize(a.len(), DVec3::ZERO);
    field.potential.clear();
    field.potential.resize(a.len(), 0.0);
    for (&i, f) in sources.iter().zip(results) {
        if !a.rated[i] {
            continue;
        }
        let g = f.acc + softening_gradient(a, &zeta, i);
        field.acc[i] = g;
        field.potential[i] = f.potential;
    }
}

/// Gravity is a particle's own term: its acceleration.
impl RateTerm for GravityField {
    type Param = Res<'static, GravityField>;
    type Aside = ();

    fn rates<const W: usize>(
        field: &Res<GravityField>,
        _a: &ParticleArrays,
        i: usize,
        w: &impl Weights<W>,
    ) -> ([StateDelta; W], ()) {
        (w.own().map(|w| StateDelta::dv(w * field.acc[i])), ())
    }
}

/// ζ_i of every rated fluid particle of this rank (zero otherwise: only
/// these have lists of all their neighbours; a halo row's comes from its owner).
fn zeta(a: &ParticleArrays, soft: &Softening) -> Vec<f64> {
    (0..a.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|i| {
            if a.frozen[i] || !a.rated[i] || a.halo[i] {
                return 0.0;
            }
            let mut sum = 0.0;
            for k in a.pairs.range(i) {
                let j = a.pairs.neighbours[k] as usize;
                if !a.frozen[j] {
                    sum += a.mass[j] * soft.potential_dh(a.pairs.distance(k), a.h[i]);
                }
            }
            -a.h[i] / (3.0 * a.rho[i]) * sum
        })
        .collect()
}

/// The ζ term of particle i's acceleration.
fn softening_gradient(a: &ParticleArrays, zeta: &[f64], i: usize) -> DVec3 {
    let mi = a.mass[i];
    let ci = mi * zeta[i] / a.omega[i];
    let mut acc = DVec3::ZERO;
    for k in a.pairs.range(i) {
        let j = a.pairs.neighbours[k] as usize;
        if a.frozen[j] {
            continue;
        }
        let cj = a.mass[j] * a.mass[j] / mi * zeta[j] / a.omega[j];
        let e = image_dx(a.pos[i], a.pos[j], DVec3::ZERO) * a.pairs.inv_r[k];
        acc += (0.5 * (ci * a.pairs.grad_i[k] + cj * a.pairs.grad_j[k])) * e;
    }
    acc
}

fn store_potential(field: Res<GravityField>, mut sorted: Sorted<&mut GravitationalPotential>) {
    sorted.for_each_mut_where(
        |a, s| a.rated[s] && !a.frozen[s],
        |_, s, mut phi| {
            phi.0 = field.potential[s];
        },
    );
}

/// E_grav = ½ Σ m φ, summed exactly (independent of the thread count and of
/// how the particles are split between ranks).
fn report_potential_energy(
    q: Query<(&Mass, &GravitationalPotential), Without<Frozen>>,
    ranks: AllRanks,
    mut report: ResMut<EnergyReport>,
) {
    let e = ranks.sum(q.iter().map(|(m, phi)| 0.5 * m.0 * phi.0));
    report.extra.push(("E_grav", e));
}
