//! Draws the two office maps shipped in `maps/` (a ROS map, YAML + PGM, and a layout of rooms and doors).
//!
//! `cargo run -p hri-nav --example make_maps -- maps` rewrites `maps/office` and `maps/office-large`.

use std::path::Path;

use hri_nav::{CellRect, Door, MapLayout, OCCUPIED, OccupancyGrid, Pose2, Room, write_map};

/// A rectangular building with a corridor across the middle and rooms above and below it, each with a door
/// onto the corridor, and a table in every other room.
struct Building {
    width_m: f64,
    height_m: f64,
    rooms_top: usize,
    rooms_bottom: usize,
    resolution: f64,
}

fn fill(grid: &mut OccupancyGrid, r: CellRect) {
    r.cells().for_each(|c| grid.set(c, OCCUPIED));
}

impl Building {
    fn draw(&self) -> Result<(OccupancyGrid, MapLayout), hri_nav::Error> {
        let cells = |m: f64| (m / self.resolution).round() as usize;
        let (w, h) = (cells(self.width_m), cells(self.height_m));
        let mut grid = OccupancyGrid::free(w, h, self.resolution)?;
        grid.set_origin(Pose2 { x: 0.0, y: 0.0, yaw: 0.0 });
        let wall = 2; // 0.1 m
        fill(&mut grid, CellRect::from([0, 0, w - 1, wall - 1]));
        fill(&mut grid, CellRect::from([0, h - wall, w - 1, h - 1]));
        fill(&mut grid, CellRect::from([0, 0, wall - 1, h - 1]));
        fill(&mut grid, CellRect::from([w - wall, 0, w - 1, h - 1]));
        let corridor_lo = h / 2 - cells(0.75);
        let corridor_hi = h / 2 + cells(0.75);
        let mut layout = MapLayout::default();
        layout.rooms.push(Room {
            name: "corridor".into(),
            cells: CellRect::from([wall, corridor_lo, w - wall - 1, corridor_hi - 1]),
        });
        let door_w = cells(1.0);
        let mut index = 1;
        for (count, top) in [(self.rooms_bottom, false), (self.rooms_top, true)] {
            let room_w = (w - 2 * wall) / count;
            let (y0, y1, wall_y) = if top {
                (corridor_hi + wall, h - wall - 1, corridor_hi)
            } else {
                (wall, corridor_lo - wall - 1, corridor_lo - wall)
            };
            fill(&mut grid, CellRect::from([0, wall_y, w - 1, wall_y + wall - 1]));
            for k in 0..count {
                let x0 = wall + k * room_w;
                let x1 = if k + 1 == count { w - wall - 1 } else { x0 + room_w - 1 };
                if k > 0 {
                    fill(&mut grid, CellRect::from([x0, y0, x0 + wall - 1, y1]));
                }
                let name = format!("room {index}");
                let rx0 = if k > 0 { x0 + wall } else { x0 };
                layout.rooms.push(Room { name: name.clone(), cells: CellRect::from([rx0, y0, x1, y1]) });
                let door_x0 = (rx0 + x1) / 2 - door_w / 2;
                let door = CellRect::from([door_x0, wall_y, door_x0 + door_w - 1, wall_y + wall - 1]);
                door.cells().for_each(|c| grid.set(c, 0));
                layout.doors.push(Door { name: format!("door {index}"), cells: door });
                if index % 2 == 1 {
                    // A table (1.2 m x 0.6 m) near the far wall: it hides what lies behind it.
                    let ty = if top { y1 - cells(1.4) } else { y0 + cells(0.8) };
                    let tx = rx0 + cells(0.8);
                    fill(&mut grid, CellRect::from([tx, ty, tx + cells(1.2) - 1, ty + cells(0.6) - 1]));
                }
                index += 1;
            }
        }
        Ok((grid, layout))
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::env::args().nth(1).unwrap_or_else(|| "maps".into());
    let maps = [
        (
            "office",
            Building { width_m: 12.0, height_m: 8.0, rooms_top: 3, rooms_bottom: 2, resolution: 0.05 },
        ),
        (
            "office-large",
            Building { width_m: 36.0, height_m: 20.0, rooms_top: 6, rooms_bottom: 5, resolution: 0.05 },
        ),
    ];
    for (name, building) in maps {
        let dir = Path::new(&root).join(name);
        std::fs::create_dir_all(&dir)?;
        let (grid, layout) = building.draw()?;
        layout.check(&grid)?;
        write_map(&grid, dir.join(format!("{name}.yaml")))?;
        layout.write(dir.join(format!("{name}.layout.yaml")))?;
        println!(
            "{name}: {}x{} cells, {} rooms, {} doors",
            grid.width(),
            grid.height(),
            layout.rooms.len(),
            layout.doors.len()
        );
    }
    Ok(())
}
