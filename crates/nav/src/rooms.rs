//! Rooms and doors of a map: [`MapLayout`], read from a YAML file beside the map.
//!
//! ```yaml
//! rooms:
//!   - name: kitchen
//!     cells: [2, 3, 10, 9]      # inclusive rectangle x0, y0, x1, y1 (cells, row 0 at the bottom)
//! doors:
//!   - name: kitchen-door
//!     cells: [10, 5, 10, 6]
//! ```
//!
//! A closed door is a set of cells that become occupied ([`MapLayout::close_door`]); opening restores them.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::grid::{Cell, FREE, OCCUPIED, OccupancyGrid};

/// An inclusive rectangle of cells, written `[x0, y0, x1, y1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "[usize; 4]", into = "[usize; 4]")]
pub struct CellRect {
    /// Lowest column.
    pub x0: usize,
    /// Lowest row.
    pub y0: usize,
    /// Highest column (inclusive).
    pub x1: usize,
    /// Highest row (inclusive).
    pub y1: usize,
}

impl From<[usize; 4]> for CellRect {
    fn from([x0, y0, x1, y1]: [usize; 4]) -> Self {
        Self { x0: x0.min(x1), y0: y0.min(y1), x1: x0.max(x1), y1: y0.max(y1) }
    }
}

impl From<CellRect> for [usize; 4] {
    fn from(r: CellRect) -> Self {
        [r.x0, r.y0, r.x1, r.y1]
    }
}

impl CellRect {
    /// Whether the rectangle holds the cell.
    pub fn contains(&self, c: Cell) -> bool {
        (self.x0..=self.x1).contains(&c.x) && (self.y0..=self.y1).contains(&c.y)
    }

    /// Its cells, row by row.
    pub fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        (self.y0..=self.y1).flat_map(move |y| (self.x0..=self.x1).map(move |x| Cell::new(x, y)))
    }
}

/// A named room.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    /// Its name ("kitchen", "room 3").
    pub name: String,
    /// The rectangle it covers.
    pub cells: CellRect,
}

/// A named door.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Door {
    /// Its name.
    pub name: String,
    /// The cells that become occupied when it closes.
    pub cells: CellRect,
}

/// The rooms and doors of a map.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapLayout {
    /// Rooms.
    #[serde(default)]
    pub rooms: Vec<Room>,
    /// Doors.
    #[serde(default)]
    pub doors: Vec<Door>,
}

impl MapLayout {
    /// Parses a layout; `path` names the source in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        serde_saphyr::from_str(text).map_err(|e| Error::Yaml {
            path: path.to_path_buf(),
            message: format!(
                "{e} (a layout has `rooms` and `doors`, each a list of {{name, cells: [x0, y0, x1, y1]}})"
            ),
        })
    }

    /// Reads a layout file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        Self::read_with(path.as_ref(), &|p: &Path| std::fs::read(p))
    }

    /// [`MapLayout::read`] with the file read by `read` instead of the file system.
    pub fn read_with(path: &Path, read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>) -> Result<Self> {
        Self::parse(&crate::map_file::read_text(path, read)?, path)
    }

    /// Writes a layout file.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = self.to_yaml();
        std::fs::write(path, text).map_err(|source| Error::Io { path: path.into(), source })
    }

    /// The layout as YAML text (rectangles as flow lists).
    pub fn to_yaml(&self) -> String {
        let mut text = String::new();
        for (key, items) in [
            ("rooms", self.rooms.iter().map(|r| (&r.name, r.cells)).collect::<Vec<_>>()),
            ("doors", self.doors.iter().map(|d| (&d.name, d.cells)).collect::<Vec<_>>()),
        ] {
            if items.is_empty() {
                text.push_str(&format!("{key}: []\n"));
                continue;
            }
            text.push_str(&format!("{key}:\n"));
            for (name, r) in items {
                let name = serde_json::to_string(name).unwrap_or_default();
                text.push_str(&format!(
                    "  - name: {name}\n    cells: [{}, {}, {}, {}]\n",
                    r.x0, r.y0, r.x1, r.y1
                ));
            }
        }
        text
    }

    /// The whole of `grid` as one room named `name`, without doors: the layout of a map nobody divided.
    pub fn whole(grid: &OccupancyGrid, name: &str) -> MapLayout {
        let cells = CellRect {
            x0: 0,
            y0: 0,
            x1: grid.width().saturating_sub(1),
            y1: grid.height().saturating_sub(1),
        };
        MapLayout { rooms: vec![Room { name: name.to_string(), cells }], doors: Vec::new() }
    }

    /// Checks that every room and door lies inside the grid and that names are unique.
    pub fn check(&self, grid: &OccupancyGrid) -> Result<()> {
        let mut names = std::collections::HashSet::new();
        let rects = self
            .rooms
            .iter()
            .map(|r| ("room", &r.name, r.cells))
            .chain(self.doors.iter().map(|d| ("door", &d.name, d.cells)));
        for (kind, name, rect) in rects {
            if !names.insert((kind, name.clone())) {
                return Err(Error::Grid(format!("two {kind}s are named `{name}`; names must be unique")));
            }
            grid.require(&format!("{kind} `{name}`"), rect.x1 as i64, rect.y1 as i64)?;
        }
        Ok(())
    }

    /// The room with this name.
    pub fn room(&self, name: &str) -> Result<&Room> {
        self.rooms.iter().find(|r| r.name == name).ok_or_else(|| Error::UnknownName {
            kind: "room",
            name: name.to_string(),
            known: self.rooms.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    /// The door with this name.
    pub fn door(&self, name: &str) -> Result<&Door> {
        self.doors.iter().find(|d| d.name == name).ok_or_else(|| Error::UnknownName {
            kind: "door",
            name: name.to_string(),
            known: self.doors.iter().map(|d| d.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    /// The room a cell is in, if any.
    pub fn room_of(&self, cell: Cell) -> Option<&Room> {
        self.rooms.iter().find(|r| r.cells.contains(cell))
    }

    /// Closes a door: its cells become occupied.
    pub fn close_door(&self, grid: &mut OccupancyGrid, name: &str) -> Result<()> {
        let door = self.door(name)?;
        door.cells.cells().for_each(|c| grid.set(c, OCCUPIED));
        Ok(())
    }

    /// Opens a door: its cells become free.
    pub fn open_door(&self, grid: &mut OccupancyGrid, name: &str) -> Result<()> {
        let door = self.door(name)?;
        door.cells.cells().for_each(|c| grid.set(c, FREE));
        Ok(())
    }
}
