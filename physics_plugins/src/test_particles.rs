//! Random particles for the unit tests of the pair loops.

use crate::integrator::Weights;
use spmhd_engine::kernels::{CubicSpline, KernelEval};
use spmhd_engine::neighbours::{CellGrid, PairList, Search};
use spmhd_engine::prelude::*;

/// A deterministic pseudo-random number in [0, 1).
pub fn uniform(k: u64) -> f64 {
    let x = k
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((x >> 11) as f64) / (1u64 << 53) as f64
}

/// 300 particles of unequal masses and densities in a periodic 2-D box, at
/// rest, with random B and ψ̃ (the cubic spline's pair list).
pub fn particles() -> ParticleArrays {
    let domain = Domain::periodic_box(2, DVec3::ZERO, DVec3::ONE);
    let n: u64 = 300;
    let pos: Vec<DVec3> = (0..n)
        .map(|i| DVec3::new(uniform(3 * i), uniform(3 * i + 1), 0.0))
        .collect();
    let (grid, perm) = CellGrid::build(&domain, &pos, 0.2);
    let mut a = ParticleArrays::default();
    a.pos = perm.iter().map(|&p| pos[p as usize]).collect();
    a.h = (0..n).map(|i| 0.07 + 0.02 * uniform(7 * i)).collect();
    let kernel = KernelEval::<CubicSpline>::new(2);
    a.pairs = PairList::build(Search::Grid(&grid), &a.pos, &a.h, &kernel);
    a.grid = grid;
    let r = |k: u64| uniform(k) - 0.5;
    for i in 0..n {
        a.mass.push((1.0 + r(11 * i)) / n as f64);
        a.rho.push(1.0 + r(13 * i));
        a.omega.push(1.0 + 0.2 * r(17 * i));
        a.vel.push(DVec3::ZERO);
        a.b.push(DVec3::new(r(19 * i), r(23 * i), r(29 * i)));
        a.psi.push(0.1 * r(31 * i));
    }
    a
}

/// Random velocities, pressures and u for `particles()`, for loops that
/// need a moving gas.
pub fn set_moving(a: &mut ParticleArrays) {
    let r = |k: u64| uniform(k) - 0.5;
    for i in 0..a.len() as u64 {
        a.vel[i as usize] = DVec3::new(r(41 * i), r(43 * i), r(47 * i));
    }
    a.pressure = (0..a.len() as u64).map(|i| 1.0 + r(53 * i)).collect();
    a.u = (0..a.len() as u64).map(|i| 1.5 + r(59 * i)).collect();
    a.frozen = vec![false; a.len()];
}

/// Pseudo-random pair weights, a third of them all zero (skipped pairs).
pub struct TestWeights;

impl Weights<2> for TestWeights {
    fn pair(&self, j: usize) -> [f64; 2] {
        let j = j as u64;
        if j.is_multiple_of(3) {
            return [0.0; 2];
        }
        [uniform(61 * j) - 0.5, uniform(67 * j)]
    }
    fn own(&self) -> [f64; 2] {
        [0.3, 0.7]
    }
}
