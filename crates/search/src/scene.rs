//! [`SceneMap`]: a scene grid with its sensor model and every cell's field of view, computed once per map
//! (and again when the map changes, e.g. a door closes).

use hri_nav::{Cell, DistanceField, OccupancyGrid};

use crate::error::Result;
use crate::sensor::SensorModel;

/// A grid of scene cells, the sensor, and the cells visible from each free cell.
///
/// Built from a scene grid directly ([`SceneMap::new`]) or from a fine robot map ([`SceneMap::from_map`]),
/// where each scene cell is a block of map cells: then sight lines and travel distances use the fine map,
/// so thin walls and closed doors still block them.
#[derive(Clone, Debug)]
pub struct SceneMap {
    grid: OccupancyGrid,
    sensor: SensorModel,
    views: Vec<Vec<u32>>,
    fine: Option<(OccupancyGrid, usize)>,
}

impl SceneMap {
    /// Checks the sensor and computes every free cell's view.
    pub fn new(grid: OccupancyGrid, sensor: SensorModel) -> Result<Self> {
        sensor.check()?;
        let views = (0..grid.len())
            .map(|i| {
                let c = grid.cell(i);
                if grid.is_free(c) {
                    sensor.visible(&grid, c).into_iter().map(|v| v as u32).collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        Ok(Self { grid, sensor, views, fine: None })
    }

    /// Scene cells of `factor` x `factor` map cells (a scene cell is free when at most half of its known
    /// cells are obstacles); a cell sees another when the straight line between the free map cells
    /// nearest their centres crosses no obstacle of the map.
    pub fn from_map(map: &OccupancyGrid, factor: usize, sensor: SensorModel) -> Result<Self> {
        sensor.check()?;
        let grid = map.coarsen(factor, 0.5)?;
        let anchors: Vec<Option<Cell>> = (0..grid.len()).map(|i| anchor(map, grid.cell(i), factor)).collect();
        let r = sensor.range as i64;
        let views = (0..grid.len())
            .map(|i| {
                let c = grid.cell(i);
                let Some(from) = anchors[i].filter(|_| grid.is_free(c)) else { return Vec::new() };
                let mut view = vec![i as u32];
                for dy in -r..=r {
                    for dx in -r..=r {
                        let Some(o) = grid.checked_cell(c.x as i64 + dx, c.y as i64 + dy) else { continue };
                        let j = grid.index(o);
                        if j != i
                            && grid.is_free(o)
                            && let Some(to) = anchors[j]
                            && map.line_of_sight(from, to)
                        {
                            view.push(j as u32);
                        }
                    }
                }
                view
            })
            .collect();
        Ok(Self { grid, sensor, views, fine: Some((map.clone(), factor)) })
    }

    /// Path lengths, in scene cells, from the robot's scene cell to every scene cell (on the fine map when
    /// there is one).
    pub fn distances_from(&self, robot: Cell) -> DistanceField {
        match &self.fine {
            Some((map, factor)) => match anchor(map, robot, *factor) {
                Some(start) => DistanceField::new(map, start).coarsen(*factor),
                None => DistanceField::new(&self.grid, robot),
            },
            None => DistanceField::new(&self.grid, robot),
        }
    }

    /// The grid.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// The sensor model.
    pub fn sensor(&self) -> &SensorModel {
        &self.sensor
    }

    /// Cells visible from a cell (empty for non-free cells), by index.
    pub fn view(&self, cell: Cell) -> &[u32] {
        if cell.x >= self.grid.width() {
            return &[];
        }
        self.views.get(self.grid.index(cell)).map(Vec::as_slice).unwrap_or_default()
    }
}

/// The free map cell nearest the centre of a scene block, if the block has one.
fn anchor(map: &OccupancyGrid, block: Cell, factor: usize) -> Option<Cell> {
    let (x0, y0) = (block.x * factor, block.y * factor);
    let (cx, cy) = (x0 + factor / 2, y0 + factor / 2);
    let mut best: Option<(usize, Cell)> = None;
    for y in y0..(y0 + factor).min(map.height()) {
        for x in x0..(x0 + factor).min(map.width()) {
            let c = Cell::new(x, y);
            if map.is_free(c) {
                let d = x.abs_diff(cx).pow(2) + y.abs_diff(cy).pow(2);
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, c));
                }
            }
        }
    }
    best.map(|(_, c)| c)
}
