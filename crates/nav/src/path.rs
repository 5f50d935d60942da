//! Paths on a grid: [`astar`] between two cells and a [`DistanceField`] from one cell to all others.
//!
//! Moves are 8-connected (straight cost 1, diagonal √2, in cells) and never cut a corner: a diagonal step
//! needs both cells beside it free, as a round robot would.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::grid::{Cell, OccupancyGrid};

/// Integer cost units per cell (A* in `pathfinding` wants an `Ord` cost).
const UNIT: u64 = 10_000;
const DIAGONAL: u64 = 14_142;

/// A path between two cells.
#[derive(Clone, Debug, PartialEq)]
pub struct GridPath {
    /// The cells from start to goal, both included.
    pub cells: Vec<Cell>,
    /// Length in cells (diagonal steps count √2).
    pub length: f64,
}

impl GridPath {}

fn successors(grid: &OccupancyGrid, c: Cell) -> impl Iterator<Item = (Cell, u64)> + '_ {
    grid.neighbours8(c).filter_map(move |n| {
        if !grid.is_free(n) {
            return None;
        }
        if n.x != c.x && n.y != c.y {
            let side_a = Cell::new(n.x, c.y);
            let side_b = Cell::new(c.x, n.y);
            if !(grid.is_free(side_a) && grid.is_free(side_b)) {
                return None;
            }
            return Some((n, DIAGONAL));
        }
        Some((n, UNIT))
    })
}

fn octile(a: Cell, b: Cell) -> u64 {
    let dx = a.x.abs_diff(b.x) as u64;
    let dy = a.y.abs_diff(b.y) as u64;
    let (lo, hi) = (dx.min(dy), dx.max(dy));
    lo * DIAGONAL + (hi - lo) * UNIT
}

/// The shortest path between two free cells, or `None` when the goal cannot be reached (or either end is
/// not free).
pub fn astar(grid: &OccupancyGrid, start: Cell, goal: Cell) -> Option<GridPath> {
    if start.x >= grid.width() || goal.x >= grid.width() || !grid.is_free(start) || !grid.is_free(goal) {
        return None;
    }
    let (cells, cost) = pathfinding::directed::astar::astar(
        &start,
        |&c| successors(grid, c),
        |&c| octile(c, goal),
        |&c| c == goal,
    )?;
    Some(GridPath { cells, length: cost as f64 / UNIT as f64 })
}

/// Shortest path lengths (in cells) from one cell to every cell of a grid; unreachable cells have none.
///
/// Dijkstra over flat arrays, written here because the visual-search planner asks for the distance to every
/// cell at once on grids of up to a million cells, where `pathfinding`'s map-based `dijkstra_all` is several
/// times slower.
#[derive(Clone, Debug)]
pub struct DistanceField {
    source: Cell,
    width: usize,
    cost: Vec<u64>,
}

impl DistanceField {
    /// Distances from `source` over the free cells of `grid`.
    pub fn new(grid: &OccupancyGrid, source: Cell) -> Self {
        let mut cost = vec![u64::MAX; grid.len()];
        let mut heap = BinaryHeap::new();
        if source.x < grid.width() && grid.is_free(source) {
            cost[grid.index(source)] = 0;
            heap.push(Reverse((0u64, grid.index(source))));
        }
        while let Some(Reverse((d, i))) = heap.pop() {
            if d > cost[i] {
                continue;
            }
            for (n, step) in successors(grid, grid.cell(i)) {
                let j = grid.index(n);
                let nd = d + step;
                if nd < cost[j] {
                    cost[j] = nd;
                    heap.push(Reverse((nd, j)));
                }
            }
        }
        Self { source, width: grid.width(), cost }
    }

    /// Where the distances are measured from.
    pub fn source(&self) -> Cell {
        self.source
    }

    /// Path length in cells to a cell, or `None` when it cannot be reached.
    pub fn distance(&self, cell: Cell) -> Option<f64> {
        self.cost
            .get(cell.y * self.width + cell.x)
            .filter(|&&c| c != u64::MAX && cell.x < self.width)
            .map(|&c| c as f64 / UNIT as f64)
    }

    /// Path length by cell index, `f64::INFINITY` when unreachable.
    pub fn distance_at(&self, index: usize) -> f64 {
        match self.cost.get(index) {
            Some(&c) if c != u64::MAX => c as f64 / UNIT as f64,
            _ => f64::INFINITY,
        }
    }

    /// Whether a cell can be reached.
    pub fn reachable(&self, cell: Cell) -> bool {
        self.distance(cell).is_some()
    }

    /// The field on a coarser grid (blocks of `factor` x `factor` cells, as [`OccupancyGrid::coarsen`]):
    /// each block's distance is the shortest distance to any of its cells, in coarse cells. Paths stay
    /// the fine grid's, so a thin wall or a closed door that vanishes when coarsened still blocks.
    pub fn coarsen(&self, factor: usize) -> DistanceField {
        let factor = factor.max(1);
        let height = self.cost.len() / self.width.max(1);
        let (w, h) = (self.width.div_ceil(factor), height.div_ceil(factor));
        let mut cost = vec![u64::MAX; w * h];
        for (i, &c) in self.cost.iter().enumerate() {
            if c != u64::MAX {
                let j = (i / self.width / factor) * w + (i % self.width) / factor;
                cost[j] = cost[j].min(c / factor as u64);
            }
        }
        let source = Cell::new(self.source.x / factor, self.source.y / factor);
        DistanceField { source, width: w, cost }
    }
}
