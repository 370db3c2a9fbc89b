//! Gravity plugins. A problem adds the one it needs.

pub mod constant;

pub use constant::ConstantGravityPlugin;
