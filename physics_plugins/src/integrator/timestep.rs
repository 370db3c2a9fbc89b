//! The global time step: dt = CFL · min_i h_i / v_sig,i, with
//! v_sig,i = max_j (c_f,i + c_f,j − 3 min(0, v_ij·e_ij)) (Monaghan 1997), and the
//! acceleration limit dt = CFL · min_i √(h_i/|a_i|).

use spmhd_engine::prelude::*;

#[derive(Resource, Clone, Copy, Debug)]
pub struct Cfl(pub f64);

pub fn propose_timestep(arr: Res<ParticleArrays>, cfl: Res<Cfl>, mut limit: ResMut<TimestepLimit>) {
    let mut dt_signal = f64::INFINITY;
    let mut dt_acc = f64::INFINITY;
    for i in (0..arr.len()).filter(|&i| !arr.frozen[i]) {
        let h = arr.h[i];
        if arr.vsig[i] > 0.0 {
            dt_signal = dt_signal.min(h / arr.vsig[i]);
        }
        let a = arr.acc[i].length();
        if a > 0.0 {
            dt_acc = dt_acc.min((h / a).sqrt());
        }
    }
    limit.propose(cfl.0 * dt_signal, "the signal-speed (CFL) condition");
    limit.propose(cfl.0 * dt_acc, "the acceleration condition");
}

/// One particle's own step: CFL · min(h/v_sig, √(h/|a|)) (∞ if neither limits it).
pub fn particle_timestep(arr: &ParticleArrays, i: usize, cfl: f64) -> f64 {
    let h = arr.h[i];
    let mut dt = f64::INFINITY;
    if arr.vsig[i] > 0.0 {
        dt = dt.min(h / arr.vsig[i]);
    }
    let a = arr.acc[i].length();
    if a > 0.0 {
        dt = dt.min((h / a).sqrt());
    }
    cfl * dt
}
