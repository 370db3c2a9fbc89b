//! Neighbour search on spatially sorted particles: a cell grid with periodic
//! images ([`CellGrid`]), an octree for boxes without periodic axes
//! ([`NeighbourTree`]), one of them chosen per run ([`Search`]), and the
//! per-step pair list built from it ([`PairList`]).

mod grid;
pub(crate) mod morton;
mod pairs;
mod tree;

pub use grid::{CellGrid, CellReach, image_dx};
pub use morton::morton_order;
pub use pairs::PairList;
pub use tree::{NearLeaves, NeighbourTree};

use glam::DVec3;

/// The search structure of a step: the cell grid (any box; its cells are as
/// wide as the largest kernel) or, in a box with no periodic axis, the octree
/// (cost independent of how widely h varies).
#[derive(Clone, Copy, Debug)]
pub enum Search<'a> {
    Grid(&'a CellGrid),
    Tree(&'a NeighbourTree),
}

impl<'a> Search<'a> {
    /// The tree if there is one, else the grid.
    pub fn of(grid: &'a CellGrid, tree: Option<&'a NeighbourTree>) -> Search<'a> {
        tree.map_or(Search::Grid(grid), Search::Tree)
    }

    /// `f(j, image code, dx, r²)` for every particle image with |dx| < radius,
    /// in a fixed order.
    #[inline]
    pub fn for_each_within<F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        radius: f64,
        f: F,
    ) {
        match self {
            Search::Grid(g) => g.for_each_within(pos, x, radius, f),
            Search::Tree(t) => t.for_each_within(pos, x, radius, f),
        }
    }

    /// The largest radius a search may ask for: the grid codes periodic
    /// images up to a few box lengths away (∞ in a box without periodic axes).
    pub fn max_radius(&self) -> f64 {
        match self {
            Search::Grid(g) => g.max_radius(),
            Search::Tree(_) => f64::INFINITY,
        }
    }

    /// What a pair search needs to know of every h (`h` in sorted order): the
    /// grid's largest h per cell; nothing for the tree, whose nodes keep theirs.
    pub fn cell_reach(&self, h: &[f64]) -> CellReach {
        match self {
            Search::Grid(g) => g.cell_reach(h),
            Search::Tree(_) => CellReach::default(),
        }
    }

    /// A superset (in a fixed order) of the particle images j with
    /// |dx| < radius·max(h, h_j), `reach` from [`cell_reach`](Self::cell_reach).
    #[inline]
    pub fn for_each_pair_candidate<F: FnMut(u32, u16, DVec3, f64)>(
        &self,
        pos: &[DVec3],
        x: DVec3,
        h: f64,
        reach: &CellReach,
        radius: f64,
        f: F,
    ) {
        match self {
            Search::Grid(g) => g.for_each_pair_candidate(pos, x, h, reach, radius, f),
            Search::Tree(t) => t.for_each_pair_candidate(pos, x, h, radius, f),
        }
    }
}

#[cfg(test)]
mod tests;
