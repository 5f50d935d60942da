//! # hri-nav: occupancy grids, ROS maps, doors and paths
//!
//! - [`OccupancyGrid`]: cells with `nav_msgs/OccupancyGrid` values (−1 unknown, 0..=100), world/cell
//!   conversion, line of sight on the grid, coarsening into scene cells.
//! - [`read_map`] / [`write_map`]: ROS `map_server` maps (YAML + PGM/PNG) with `negate`, both thresholds and
//!   the `trinary`, `scale` and `raw` modes; errors name the file and the field.
//! - [`MapLayout`]: named rooms and doors (a YAML file beside the map); closing a door blocks its cells.
//! - [`astar`] between two cells and [`DistanceField`] from one cell to all (reachability and path length).
//! - [`Amcl`]: Monte Carlo localisation (odometry motion model, likelihood-field laser model over
//!   [`ObstacleDistance`], low-variance resampling, optional recovery particles) and a simulated [`LaserScan`].
//! - [`MoveBase`]: goals to velocity commands over the inflated map, replanning around obstacles the laser
//!   sees; each goal ends [`MoveResult::Arrived`], `Canceled` or `NotArrived`.
//!
//! ```
//! use hri_nav::{Cell, MapLayout, OccupancyGrid, astar, CellRect, Door};
//!
//! // A 10x5 room split by a wall at x = 5 with a one-cell door at y = 2.
//! let mut grid = OccupancyGrid::free(10, 5, 0.1)?;
//! for y in 0..5 {
//!     if y != 2 {
//!         grid.set(Cell::new(5, y), hri_nav::OCCUPIED);
//!     }
//! }
//! let layout = MapLayout {
//!     rooms: vec![],
//!     doors: vec![Door { name: "door".into(), cells: CellRect::from([5, 2, 5, 2]) }],
//! };
//! let path = astar(&grid, Cell::new(0, 0), Cell::new(9, 4)).expect("the door is open");
//! assert!(path.length > 9.0);
//! layout.close_door(&mut grid, "door")?;
//! assert!(astar(&grid, Cell::new(0, 0), Cell::new(9, 4)).is_none());
//! # Ok::<(), hri_nav::Error>(())
//! ```

pub mod amcl;
pub mod error;
pub mod grid;
pub mod map_file;
pub mod move_base;
pub mod path;
pub mod rooms;

pub use amcl::{
    Amcl, AmclParams, LaserScan, ObstacleDistance, Particle, PoseEstimate, raycast, sample_normal,
    simulate_scan, wrap_angle,
};
pub use error::{Error, Result};
pub use grid::{Cell, FREE, OBSTACLE_AT, OCCUPIED, OccupancyGrid, Pose2, UNKNOWN};
pub use map_file::{MapMetadata, MapMode, read_map, write_map};
pub use move_base::{MoveBase, MoveBaseParams, MoveBaseStep, MoveResult, Twist, inflate, nearest_free};
pub use path::{DistanceField, GridPath, astar};
pub use rooms::{CellRect, Door, MapLayout, Room};
