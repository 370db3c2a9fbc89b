//! Gravity plugins. A problem adds the one it needs.
//!
//! * [`constant`]: a uniform acceleration g (the Rayleigh–Taylor problem).
//! * [`self_gravity`]: Newtonian self-gravity by a Barnes–Hut [`octree`],
//!   softened with the SPH kernel ([`softening`]) — the collapse problem.

pub mod constant;
pub mod octree;
pub mod self_gravity;
pub mod softening;

pub use constant::ConstantGravityPlugin;
pub use self_gravity::SelfGravityPlugin;

/// Default Barnes–Hut opening angle θ (`Gravity.OpeningAngle`): rms relative
/// force error 4.0e-4 with a walk per particle, 2.2e-4 with the engine's
/// grouped walk, on a clumpy sphere of 10⁴ particles (octree tests).
pub const DEFAULT_OPENING_ANGLE: f64 = 0.5;
