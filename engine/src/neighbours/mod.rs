//! Neighbour search on spatially sorted particles: a cell grid with periodic
//! images ([`CellGrid`]) and the per-step pair list built from it ([`PairList`]).

mod grid;
mod pairs;

pub use grid::{CellGrid, image_dx};
pub use pairs::PairList;

#[cfg(test)]
mod tests;
