//! [`OccupancyGrid`]: a 2-D grid of occupancy values with ROS `nav_msgs/OccupancyGrid` semantics.

use crate::error::{Error, Result};

/// Occupancy of an unknown cell, as in `nav_msgs/OccupancyGrid`.
pub const UNKNOWN: i8 = -1;
/// Occupancy of a free cell.
pub const FREE: i8 = 0;
/// Occupancy of an occupied cell.
pub const OCCUPIED: i8 = 100;
/// Cells with occupancy at or above this are obstacles for planning and ray casting (ROS costmaps treat
/// values from 50 up as lethal when they read a scale-mode map; trinary maps only hold 0, 100 and -1).
pub const OBSTACLE_AT: i8 = 50;

/// A planar pose: position in metres and heading (yaw) in radians.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise from the x axis.
    pub yaw: f64,
}

/// A grid cell: column `x` (0 at the left) and row `y` (0 at the bottom, as in ROS maps).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct Cell {
    /// Column.
    pub x: usize,
    /// Row, counted from the bottom.
    pub y: usize,
}

impl Cell {
    /// The cell at column `x`, row `y`.
    pub const fn new(x: usize, y: usize) -> Self {
        Self { x, y }
    }

    /// Chebyshev (king-move) distance to another cell.
    pub fn chebyshev(self, other: Cell) -> usize {
        self.x.abs_diff(other.x).max(self.y.abs_diff(other.y))
    }

    /// Euclidean distance to another cell, in cells.
    pub fn euclidean(self, other: Cell) -> f64 {
        let dx = self.x.abs_diff(other.x) as f64;
        let dy = self.y.abs_diff(other.y) as f64;
        dx.hypot(dy)
    }
}

/// An occupancy grid: `width` x `height` cells of `resolution` metres, the cell (0, 0) at `origin`
/// (its lower-left corner), values −1 (unknown) or 0..=100 (probability of occupancy in percent).
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution: f64,
    origin: Pose2,
    data: Vec<i8>,
}

impl OccupancyGrid {
    /// A grid with every cell free.
    pub fn free(width: usize, height: usize, resolution: f64) -> Result<Self> {
        Self::from_data(width, height, resolution, Pose2::default(), vec![FREE; width * height])
    }

    /// A grid from row-major data (row 0 at the bottom), checked: the length must be `width * height`,
    /// values in −1..=100, the resolution positive and finite.
    pub fn from_data(
        width: usize,
        height: usize,
        resolution: f64,
        origin: Pose2,
        data: Vec<i8>,
    ) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::Grid(format!("the grid is {width}x{height}; both sides must be at least 1")));
        }
        if data.len() != width * height {
            return Err(Error::Grid(format!(
                "{} values for a {width}x{height} grid (expected {})",
                data.len(),
                width * height
            )));
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(Error::Grid(format!("resolution {resolution} must be a positive number of metres")));
        }
        if let Some(i) = data.iter().position(|&v| !(UNKNOWN..=OCCUPIED).contains(&v)) {
            return Err(Error::Grid(format!("cell {i} holds {}; values are -1 or 0..=100", data[i])));
        }
        Ok(Self { width, height, resolution, origin, data })
    }

    /// Columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Always false: a grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Pose of the lower-left corner of cell (0, 0).
    pub fn origin(&self) -> Pose2 {
        self.origin
    }

    /// Sets the origin.
    pub fn set_origin(&mut self, origin: Pose2) {
        self.origin = origin;
    }

    /// The values, row-major, row 0 at the bottom.
    pub fn data(&self) -> &[i8] {
        &self.data
    }

    /// Index of a cell in [`data`](Self::data).
    pub fn index(&self, cell: Cell) -> usize {
        cell.y * self.width + cell.x
    }

    /// The cell of an index.
    pub fn cell(&self, index: usize) -> Cell {
        Cell::new(index % self.width, index / self.width)
    }

    /// The cell at signed coordinates, if inside the grid.
    pub fn checked_cell(&self, x: i64, y: i64) -> Option<Cell> {
        (x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| Cell::new(x as usize, y as usize))
    }

    /// The cell, or an error naming `what` when it is outside the grid.
    pub fn require(&self, what: &str, x: i64, y: i64) -> Result<Cell> {
        self.checked_cell(x, y).ok_or_else(|| Error::OutOfGrid {
            what: what.to_string(),
            x,
            y,
            width: self.width,
            height: self.height,
        })
    }

    /// Value of a cell (−1 unknown, 0..=100).
    pub fn get(&self, cell: Cell) -> i8 {
        self.data.get(self.index(cell)).copied().unwrap_or(UNKNOWN)
    }

    /// Sets a cell's value (clamped to −1..=100); cells outside the grid are ignored.
    pub fn set(&mut self, cell: Cell, value: i8) {
        let i = self.index(cell);
        if cell.x < self.width
            && let Some(v) = self.data.get_mut(i)
        {
            *v = value.clamp(UNKNOWN, OCCUPIED);
        }
    }

    /// Whether a robot may be in the cell: known and below [`OBSTACLE_AT`].
    pub fn is_free(&self, cell: Cell) -> bool {
        let v = self.get(cell);
        (FREE..OBSTACLE_AT).contains(&v)
    }

    /// Whether the cell blocks sight and motion (at or above [`OBSTACLE_AT`]). Unknown cells do not block sight.
    pub fn is_obstacle(&self, cell: Cell) -> bool {
        self.get(cell) >= OBSTACLE_AT
    }

    /// All free cells, in index order.
    pub fn free_cells(&self) -> impl Iterator<Item = Cell> + '_ {
        (0..self.data.len()).map(|i| self.cell(i)).filter(|&c| self.is_free(c))
    }

    /// The cell containing a world point, if inside the grid.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<Cell> {
        let (s, c) = (-self.origin.yaw).sin_cos();
        let (dx, dy) = (x - self.origin.x, y - self.origin.y);
        let gx = ((dx * c - dy * s) / self.resolution).floor();
        let gy = ((dx * s + dy * c) / self.resolution).floor();
        if !(gx.is_finite() && gy.is_finite()) {
            return None;
        }
        self.checked_cell(gx as i64, gy as i64)
    }

    /// The world position of a cell's centre.
    pub fn cell_center(&self, cell: Cell) -> (f64, f64) {
        let gx = (cell.x as f64 + 0.5) * self.resolution;
        let gy = (cell.y as f64 + 0.5) * self.resolution;
        let (s, c) = self.origin.yaw.sin_cos();
        (self.origin.x + gx * c - gy * s, self.origin.y + gx * s + gy * c)
    }

    /// The 8-connected neighbours of a cell that are inside the grid.
    pub fn neighbours8(&self, cell: Cell) -> impl Iterator<Item = Cell> + '_ {
        const STEPS: [(i64, i64); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)];
        STEPS.iter().filter_map(move |&(dx, dy)| self.checked_cell(cell.x as i64 + dx, cell.y as i64 + dy))
    }

    /// Whether the straight segment between two cell centres crosses no obstacle (Bresenham's line; the end
    /// cells themselves are not tested). This is the occlusion test of a camera or laser on the grid.
    pub fn line_of_sight(&self, from: Cell, to: Cell) -> bool {
        let (mut x, mut y) = (from.x as i64, from.y as i64);
        let (x1, y1) = (to.x as i64, to.y as i64);
        let dx = (x1 - x).abs();
        let dy = -(y1 - y).abs();
        let sx = if x < x1 { 1 } else { -1 };
        let sy = if y < y1 { 1 } else { -1 };
        let mut err = dx + dy;
        loop {
            if (x, y) == (x1, y1) {
                return true;
            }
            if (x, y) != (from.x as i64, from.y as i64)
                && self.checked_cell(x, y).is_none_or(|c| self.is_obstacle(c))
            {
                return false;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// A coarser grid: each block of `factor` x `factor` cells becomes one cell, occupied when more than
    /// `max_blocked` of its known cells are obstacles, unknown when all are unknown, free otherwise. The
    /// visual-search planner reasons over such scene cells.
    pub fn coarsen(&self, factor: usize, max_blocked: f64) -> Result<OccupancyGrid> {
        if factor == 0 {
            return Err(Error::Grid("the coarsening factor must be at least 1".into()));
        }
        let w = self.width.div_ceil(factor);
        let h = self.height.div_ceil(factor);
        let mut data = vec![UNKNOWN; w * h];
        for cy in 0..h {
            for cx in 0..w {
                let (mut known, mut blocked) = (0usize, 0usize);
                for y in cy * factor..((cy + 1) * factor).min(self.height) {
                    for x in cx * factor..((cx + 1) * factor).min(self.width) {
                        let v = self.get(Cell::new(x, y));
                        if v != UNKNOWN {
                            known += 1;
                            if v >= OBSTACLE_AT {
                                blocked += 1;
                            }
                        }
                    }
                }
                data[cy * w + cx] = if known == 0 {
                    UNKNOWN
                } else if blocked as f64 > max_blocked * known as f64 {
                    OCCUPIED
                } else {
                    FREE
                };
            }
        }
        Self::from_data(w, h, self.resolution * factor as f64, self.origin, data)
    }
}
