//! # hri-sim: the simulated office
//!
//! [`World`] is an office over a ROS map, read from a world file ([`world::WorldFile`], YAML): named rooms and
//! doors with a schedule of doors closing and opening, objects (class, colour, size, place, optionally moving
//! on a path), people who answer questions with a reliability and a delay, and each room's light over time.
//! [`Body`] is the robot's differential drive with drifting odometry and a noisy laser; [`camera::render`]
//! draws an RGB image of what the camera sees, lit by the room's light, with the label of each pixel.
//! [`World::office`] is the built-in office (`worlds/office.yaml` and its map, compiled in); [`World::read`]
//! reads any world file. [`teaching::teaching_frames`] renders a person pushing an object through the
//! camera's view, which the robot learns the object from. Everything is deterministic for a seed. The robot that lives in it is assembled from nodes in
//! `hri-runtime`.
//!
//! ```
//! use hri_sim::{Body, BodyParams, World};
//! use hri_nav::Twist;
//!
//! let world = World::office(3)?; // the built-in office, compiled in
//! let mut body = Body::new(world.start, BodyParams::default(), 3)?;
//! for _ in 0..10 {
//!     body.step(&world.map, Twist { linear: 0.5, angular: 0.0 }, 0.1);
//! }
//! assert!((body.distance - 0.5).abs() < 1e-9);
//! assert_eq!(world.target_object().class, "blue box");
//! # Ok::<(), hri_sim::Error>(())
//! ```

pub mod body;
pub mod camera;
pub mod synthetic;
pub mod teaching;
pub mod world;

use std::path::PathBuf;

pub use body::{Body, BodyParams};
pub use world::{DoorEvent, NearObject, Person, World, WorldFile, WorldObject};

/// Everything that can fail in `hri-sim`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A map or layout problem.
    #[error(transparent)]
    Nav(#[from] hri_nav::Error),
    /// A world file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A world file is not valid YAML of the expected shape.
    #[error("{}: {message}", path.display())]
    Yaml {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A world file's field has a value that cannot be used.
    #[error("{}: field `{field}`: {message}", path.display())]
    World {
        /// The file.
        path: PathBuf,
        /// The field, e.g. `objects[2].place.room`.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The vision engine failed in a check.
    #[error(transparent)]
    Vision(#[from] hri_vision::Error),
    /// A parameter is out of range; the message names the field.
    #[error("invalid parameter `{field}`: {message}")]
    Param {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn param(field: &'static str, message: impl Into<String>) -> Error {
    Error::Param { field, message: message.into() }
}
