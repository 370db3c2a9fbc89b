//! Domain decomposition for runs on several ranks (MPI): the particles are
//! ordered along a space-filling curve (Morton keys, [`keys`]), the curve is
//! cut into one contiguous key range per rank so that each holds about the
//! same measured work ([`split`]), and each rank learns which particles of the
//! others lie within the interaction radius of its own ([`halo()`]).
//!
//! Everything here is a function of the whole particle set and is computed
//! the same way on every rank and for any number of threads: sums run in key
//! order, ties break by particle index.

pub mod collective;
pub mod halo;
pub mod keys;
pub mod split;
pub mod step;

pub use halo::{DomainBox, HaloParticle, RankBoxes, domain_boxes, halo};
pub use keys::KeyFrame;
pub use split::Decomposition;

#[cfg(test)]
mod tests;
