//! The world file: an office over a ROS map, as YAML ([`WorldFile`]), and the [`World`] it makes for a seed.
//!
//! ```yaml
//! map: ../maps/office/office.yaml             # a ROS map_server YAML, relative to this file
//! layout: ../maps/office/office.layout.yaml   # rooms and doors over the map
//! start: {room: corridor, x: 0.8}             # or {x: 0.8, y: 4.0, yaw: 0.0}; x/y alone offset a room's corner
//! target: blue box                            # the class the robot looks for (`hri run --target` overrides)
//! objects:
//!   - class: blue box
//!     colour: [40, 60, 190]                   # RGB under the reference light
//!     radius: 0.2                             # an upright cylinder, metres
//!     height: 0.5
//!     texture: textures/blue-box.png          # optional: its surface (PNG or JPEG, relative to this
//!                                             #   file), wrapped once round it, top row at the top
//!     place: {rooms: [room 1, room 2]}        # a free cell in one of these rooms, drawn from the seed
//!                                             #   (`weights: [3, 1]`: how often in each, its habits)
//!   - class: red cup                          #   (or {room: room 3}, or {x: 3.0, y: 4.5})
//!     colour: [200, 40, 40]
//!     radius: 0.12
//!     height: 0.3
//!     place: {x: 3.0, y: 4.5}
//!     path: [[3.0, 4.5], [5.0, 4.5]]          # optional: moves along these points and back
//!     speed: 0.2                              #   at this speed (m/s)
//! doors:
//!   - {door: door 4, close_at_s: 90}          # and optionally open_at_s
//! people:
//!   - name: person
//!     reliability: 0.85                       # answers rightly this often
//!     answer_seconds: 8
//!     moves:                                  # optional: objects this person carries elsewhere
//!       - {object: red cup, at_s: 60, to: {room: room 2}}
//!     calls:                                  # optional: calls the robot over (`navigation_goals`)
//!       - {at_s: 120, to: {room: room 5}}
//! lights:
//!   - {room: room 3, gains: [0.8, 0.8, 0.75]}           # from the start
//!   - {room: room 5, gains: [1.1, 1.0, 0.9], from_s: 120}   # from 120 s on
//!   - {room: room 1, gains: [1.2, 1.0, 0.7], mix: [[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.15, 0.75]]}
//!     # optional `mix`: cross-talk between channels before the gains (a lamp of a narrow spectrum)
//! ```
//!
//! A `rooms` list gives each object placed with it a room no earlier such object is in, while one is left.

use std::path::{Path, PathBuf};

use hri_nav::{Cell, MapLayout, OccupancyGrid, Pose2};
use rand::distr::Distribution;
use rand::distr::weighted::WeightedIndex;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::camera::{Light, SceneObject};
use crate::{Error, Result};

/// Where an object or the robot is put: one of `room`, `rooms`, or `x`/`y` (with `room`: offsets from the
/// room's lower-left corner).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Place {
    /// A room by name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub room: Option<String>,
    /// One of these rooms, drawn from the seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rooms: Option<Vec<String>>,
    /// With `rooms`: how often the object is in each (its habits, which a person of the office knows and
    /// the robot does not), relative weights in the order of `rooms`; the room is drawn with them from
    /// the rooms no earlier object was given. Without: each equally often.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// Metres (map frame, or from the room's corner with `room`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    /// Metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// Heading, radians (the robot's start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<f64>,
}

/// An object of the world file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Its class, unique in the world ("blue box").
    pub class: String,
    /// RGB under the reference light.
    pub colour: [u8; 3],
    /// Radius of the upright cylinder, metres.
    pub radius: f64,
    /// Height, metres.
    pub height: f64,
    /// An image of its surface (PNG, JPEG or PNM; relative to the world file), wrapped once around the
    /// cylinder with its top row at the object's top; without it the object is drawn in `colour`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<PathBuf>,
    /// Where it starts.
    pub place: Place,
    /// Points it moves along, and back.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 2]>,
    /// Its speed along the path, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
}

/// A door's schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorSpec {
    /// The door's name in the layout.
    pub door: String,
    /// Seconds after the start it closes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub close_at_s: Option<f64>,
    /// Seconds after the start it opens again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub open_at_s: Option<f64>,
}

/// A person who answers questions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonSpec {
    /// Their name.
    pub name: String,
    /// Probability that an answer is right.
    pub reliability: f64,
    /// Seconds from the question to the answer.
    pub answer_seconds: f64,
    /// Objects this person carries elsewhere during the run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub moves: Vec<MoveSpec>,
    /// Times this person calls the robot over (a goal on `navigation_goals`; the first person's only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub calls: Vec<CallSpec>,
}

/// A person calling the robot to a place ("come to room 2").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CallSpec {
    /// Seconds after the start.
    pub at_s: f64,
    /// Where the robot is called to (a room, a room list drawn from the seed, or x/y).
    pub to: Place,
}

/// A person carrying an object to another place (it is there from `at_s` on and stays).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveSpec {
    /// The object's class.
    pub object: String,
    /// Seconds after the start.
    pub at_s: f64,
    /// Where it is put (a room, a room list drawn from the seed, or x/y).
    pub to: Place,
}

/// A room's light from a time on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSpec {
    /// The room.
    pub room: String,
    /// Channel gains (1 = the reference light).
    pub gains: [f64; 3],
    /// Cross-talk before the gains: a row per channel seen, its share of each reference channel (rows
    /// summing to 1 keep greys grey; default none, the identity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mix: Option<[[f64; 3]; 3]>,
    /// From this many seconds after the start (default 0).
    #[serde(default)]
    pub from_s: f64,
}

/// The world file as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// The ROS map YAML, relative to the world file.
    pub map: PathBuf,
    /// The layout (rooms and doors), relative to the world file.
    pub layout: PathBuf,
    /// The robot's start.
    pub start: Place,
    /// The class the robot looks for.
    pub target: String,
    /// The objects.
    pub objects: Vec<ObjectSpec>,
    /// Door schedules.
    #[serde(default)]
    pub doors: Vec<DoorSpec>,
    /// People (the first answers the robot's questions).
    #[serde(default)]
    pub people: Vec<PersonSpec>,
    /// Light changes.
    #[serde(default)]
    pub lights: Vec<LightSpec>,
}

/// How the built-in office's world file is named in messages (its map paths are relative to it).
pub const OFFICE_PATH: &str = "<built-in>/worlds/office.yaml";

/// The first component of the built-in files' paths.
const BUILT_IN: &str = "<built-in>";

/// The built-in office's files, compiled in: the path each has under the repository root, and its bytes.
const OFFICE_FILES: [(&str, &[u8]); 9] = [
    ("worlds/office.yaml", include_bytes!("../../../worlds/office.yaml")),
    ("maps/office/office.yaml", include_bytes!("../../../maps/office/office.yaml")),
    ("maps/office/office.pgm", include_bytes!("../../../maps/office/office.pgm")),
    ("maps/office/office.layout.yaml", include_bytes!("../../../maps/office/office.layout.yaml")),
    ("worlds/textures/blue-box.png", include_bytes!("../../../worlds/textures/blue-box.png")),
    ("worlds/textures/blue-bin.png", include_bytes!("../../../worlds/textures/blue-bin.png")),
    ("worlds/textures/red-cup.png", include_bytes!("../../../worlds/textures/red-cup.png")),
    ("worlds/textures/green-plant.png", include_bytes!("../../../worlds/textures/green-plant.png")),
    ("worlds/textures/purple-bag.png", include_bytes!("../../../worlds/textures/purple-bag.png")),
];

/// A file of the built-in office, by its path under `<built-in>/` (`..` steps folded).
fn builtin_file(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::path::Component;
    let mut parts: Vec<&std::ffi::OsStr> = Vec::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                parts.pop();
            }
            Component::Normal(p) => parts.push(p),
            _ => {}
        }
    }
    let not_found = || std::io::Error::from(std::io::ErrorKind::NotFound);
    // Only paths under `<built-in>` name built-in files (a `..` that leaves it names none).
    match parts.split_first() {
        Some((root, rel)) if Path::new(root) == Path::new(BUILT_IN) => {
            let rel: PathBuf = rel.iter().collect();
            OFFICE_FILES
                .iter()
                .find(|(p, _)| Path::new(p) == rel)
                .map(|(_, b)| b.to_vec())
                .ok_or_else(not_found)
        }
        _ => Err(not_found()),
    }
}

impl WorldFile {
    /// The built-in office's world file (the repository's `worlds/office.yaml`, compiled in).
    pub fn office() -> Result<WorldFile> {
        let text = String::from_utf8_lossy(OFFICE_FILES[0].1);
        WorldFile::parse(&text, Path::new(OFFICE_PATH))
    }

    /// Parses the YAML text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<WorldFile> {
        serde_saphyr::from_str(text).map_err(|e| Error::Yaml {
            path: path.into(),
            message: format!("{e} (see `hri-sim`'s world module for the format, or worlds/office.yaml)"),
        })
    }

    /// The YAML text.
    pub fn to_yaml(&self) -> Result<String> {
        serde_saphyr::to_string(self)
            .map_err(|e| Error::Yaml { path: PathBuf::from("<world>"), message: e.to_string() })
    }
}

/// Reads and decodes a texture image; the message says what is wrong.
fn read_texture(
    path: &Path,
    read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> std::result::Result<hri_vision::Frame, String> {
    let bytes = read(path).map_err(|e| format!("cannot read it ({e})"))?;
    let frame = hri_vision::Frame::decode(&bytes, path)
        .map_err(|e| format!("not an image this reads ({e}); give a PNG, JPEG or PNM file"))?;
    if frame.width < 2 || frame.height < 2 || frame.width > 8192 || frame.height > 8192 {
        return Err(format!("{}x{} pixels; a texture is 2x2 to 8192x8192 pixels", frame.width, frame.height));
    }
    Ok(frame)
}

/// A door opening or closing at a time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DoorEvent {
    /// The door's name in the layout.
    pub door: String,
    /// Virtual seconds after the start.
    pub at_s: f64,
    /// Closes (`true`) or opens.
    pub closes: bool,
}

/// An object found near a point: [`World::nearest_object`].
#[derive(Clone, Debug, PartialEq)]
pub struct NearObject {
    /// The object where it was then.
    pub object: SceneObject,
    /// Its distance from the point, metres.
    pub distance: f64,
}

/// An object in the world, maybe moving.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldObject {
    /// Its shape, colour and starting position.
    pub object: SceneObject,
    /// Points it moves along and back (empty: it stays).
    pub path: Vec<(f64, f64)>,
    /// Speed along the path, m/s.
    pub speed: f64,
    /// Times (seconds, increasing) a person put it down somewhere else, and where.
    pub moved: Vec<(f64, (f64, f64))>,
    /// How often it is in each room (its habits, summing to 1), when the world file gives `weights`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub habits: Vec<(String, f64)>,
}

impl WorldObject {
    /// Where it is at `t` seconds: where a person last put it down, else walking from its start through the
    /// path's points and back again.
    pub fn position_at(&self, t: f64) -> (f64, f64) {
        if let Some(&(_, at)) = self.moved.iter().rev().find(|(s, _)| *s <= t) {
            return at;
        }
        let start = (self.object.x, self.object.y);
        if self.path.is_empty() || self.speed <= 0.0 {
            return start;
        }
        let mut pts = vec![start];
        pts.extend(self.path.iter().copied());
        pts.extend(self.path.iter().rev().skip(1).copied());
        pts.push(start);
        let legs: Vec<f64> =
            pts.windows(2).map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt()).collect();
        let total: f64 = legs.iter().sum();
        if total <= 0.0 {
            return start;
        }
        let mut d = (t.max(0.0) * self.speed) % total;
        for (w, len) in pts.windows(2).zip(&legs) {
            if d <= *len && *len > 0.0 {
                let f = d / len;
                return (w[0].0 + f * (w[1].0 - w[0].0), w[0].1 + f * (w[1].1 - w[0].1));
            }
            d -= len;
        }
        start
    }
}

/// A person who answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Person {
    /// Name.
    pub name: String,
    /// Probability an answer is right.
    pub reliability: f64,
    /// Seconds from question to answer.
    pub answer_seconds: f64,
    /// When they call the robot over, and where to (seconds, map point), by time.
    pub calls: Vec<(f64, (f64, f64))>,
}

/// The simulated office for one seed.
#[derive(Clone, Debug)]
pub struct World {
    /// The map as built (all doors open).
    pub map: OccupancyGrid,
    /// Rooms and doors.
    pub layout: MapLayout,
    /// Where the robot starts.
    pub start: Pose2,
    /// The objects.
    pub objects: Vec<WorldObject>,
    /// The index of the target in `objects`.
    pub target: usize,
    /// Doors opening and closing, by time.
    pub doors: Vec<DoorEvent>,
    /// People; the first answers the robot's questions.
    pub people: Vec<Person>,
    /// Light changes, by time.
    pub lights: Vec<LightSpec>,
}

fn field(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Error {
    Error::World { path: path.into(), field: field.into(), message: message.into() }
}

impl World {
    /// Reads a world file and builds the world for `seed` (which draws the places given as room lists).
    pub fn read(path: impl AsRef<Path>, seed: u64) -> Result<World> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.into(), source })?;
        World::parse(&text, path, seed)
    }

    /// Parses a world file's text (`path` names it in errors; its map paths are relative to it) and builds
    /// the world for `seed`.
    pub fn parse(text: &str, path: &Path, seed: u64) -> Result<World> {
        World::build(&WorldFile::parse(text, path)?, path, seed)
    }

    /// The built-in office (the repository's `worlds/office.yaml` with its map, layout and all, compiled
    /// into the library), for `seed`: it needs no file, so it works from any folder and after
    /// `cargo install`.
    pub fn office(seed: u64) -> Result<World> {
        World::build_from(&WorldFile::office()?, Path::new(OFFICE_PATH), seed, &builtin_file)
    }

    /// Builds the world of a parsed file; `path` is where it came from (paths are relative to it; errors
    /// name it).
    pub fn build(file: &WorldFile, path: &Path, seed: u64) -> Result<World> {
        World::build_from(file, path, seed, &|p: &Path| std::fs::read(p))
    }

    /// [`World::build`] with the files the world names (map, image, layout) read by `read`.
    fn build_from(
        file: &WorldFile,
        path: &Path,
        seed: u64,
        read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
    ) -> Result<World> {
        let dir = path.parent().unwrap_or(Path::new("."));
        let map = hri_nav::map_file::read_map_with(&dir.join(&file.map), read)?;
        let layout = MapLayout::read_with(&dir.join(&file.layout), read)?;
        layout.check(&map)?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x0ff1ce);
        let mut used_rooms: Vec<String> = Vec::new();
        let start = {
            let (x, y) = resolve(&file.start, "start", path, &map, &layout, &mut rng, &mut used_rooms)?;
            Pose2 { x, y, yaw: file.start.yaw.unwrap_or(0.0) }
        };
        let mut objects = Vec::new();
        for (i, o) in file.objects.iter().enumerate() {
            let at = format!("objects[{i}]");
            if objects.iter().any(|w: &WorldObject| w.object.class == o.class) {
                return Err(field(
                    path,
                    format!("{at}.class"),
                    format!("`{}` appears twice; classes must be unique", o.class),
                ));
            }
            if !(o.radius > 0.0 && o.radius < 2.0 && o.height > 0.0 && o.height < 3.0) {
                return Err(field(
                    path,
                    format!("{at}.radius"),
                    "radius must be in (0, 2) m and height in (0, 3) m",
                ));
            }
            let (x, y) =
                resolve(&o.place, &format!("{at}.place"), path, &map, &layout, &mut rng, &mut used_rooms)?;
            for (k, p) in o.path.iter().enumerate() {
                if !map.world_to_cell(p[0], p[1]).is_some_and(|c| map.is_free(c)) {
                    return Err(field(
                        path,
                        format!("{at}.path[{k}]"),
                        format!("({}, {}) is not a free map cell", p[0], p[1]),
                    ));
                }
            }
            let texture =
                match &o.texture {
                    Some(t) => Some(std::sync::Arc::new(read_texture(&dir.join(t), read).map_err(|m| {
                        field(path, format!("{at}.texture"), format!("{}: {m}", t.display()))
                    })?)),
                    None => None,
                };
            let speed = o.speed.unwrap_or(0.2);
            if !(0.0..=2.0).contains(&speed) {
                return Err(field(path, format!("{at}.speed"), format!("{speed} m/s: use 0 to 2")));
            }
            objects.push(WorldObject {
                object: SceneObject {
                    class: o.class.clone(),
                    colour: o.colour,
                    x,
                    y,
                    radius: o.radius,
                    height: o.height,
                    texture,
                },
                path: o.path.iter().map(|p| (p[0], p[1])).collect(),
                speed,
                moved: Vec::new(),
                habits: habits_of(&o.place),
            });
        }
        let mut doors = Vec::new();
        for (i, d) in file.doors.iter().enumerate() {
            layout.door(&d.door).map_err(|e| field(path, format!("doors[{i}].door"), e.to_string()))?;
            for (at, closes) in [(d.close_at_s, true), (d.open_at_s, false)] {
                if let Some(at) = at {
                    if !(at >= 0.0 && at.is_finite()) {
                        return Err(field(path, format!("doors[{i}]"), format!("time {at} must be >= 0")));
                    }
                    doors.push(DoorEvent { door: d.door.clone(), at_s: at, closes });
                }
            }
        }
        doors.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        let mut calls: Vec<Vec<(f64, (f64, f64))>> = vec![Vec::new(); file.people.len()];
        for (i, p) in file.people.iter().enumerate() {
            if !(0.0..=1.0).contains(&p.reliability) {
                return Err(field(
                    path,
                    format!("people[{i}].reliability"),
                    format!("{} must be in [0, 1]", p.reliability),
                ));
            }
            if !(p.answer_seconds >= 0.0 && p.answer_seconds < 3600.0) {
                return Err(field(
                    path,
                    format!("people[{i}].answer_seconds"),
                    format!("{} must be in [0, 3600)", p.answer_seconds),
                ));
            }
            for (k, m) in p.moves.iter().enumerate() {
                let at = format!("people[{i}].moves[{k}]");
                let Some(object) = objects.iter().position(|o| o.object.class == m.object) else {
                    let known: Vec<&str> = objects.iter().map(|o| o.object.class.as_str()).collect();
                    return Err(field(
                        path,
                        format!("{at}.object"),
                        format!("no object of class `{}`; the world has: {}", m.object, known.join(", ")),
                    ));
                };
                if !(m.at_s >= 0.0 && m.at_s.is_finite()) {
                    return Err(field(path, format!("{at}.at_s"), format!("time {} must be >= 0", m.at_s)));
                }
                // Objects put in a room list take a room no object is in at the start.
                let to = resolve(&m.to, &format!("{at}.to"), path, &map, &layout, &mut rng, &mut used_rooms)?;
                objects[object].moved.push((m.at_s, to));
            }
            for (k, c) in p.calls.iter().enumerate() {
                let at = format!("people[{i}].calls[{k}]");
                if !(c.at_s >= 0.0 && c.at_s.is_finite()) {
                    return Err(field(path, format!("{at}.at_s"), format!("time {} must be >= 0", c.at_s)));
                }
                // Where a person calls the robot to is not an object's place: the rooms drawn stay free.
                let mut scratch = used_rooms.clone();
                let to = resolve(&c.to, &format!("{at}.to"), path, &map, &layout, &mut rng, &mut scratch)?;
                calls[i].push((c.at_s, to));
            }
            calls[i].sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        for o in &mut objects {
            o.moved.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        for (i, l) in file.lights.iter().enumerate() {
            layout.room(&l.room).map_err(|e| field(path, format!("lights[{i}].room"), e.to_string()))?;
            if l.gains.iter().any(|g| !(*g > 0.0 && *g < 4.0)) {
                return Err(field(path, format!("lights[{i}].gains"), "gains must be in (0, 4)"));
            }
            if l.mix.is_some_and(|m| m.iter().flatten().any(|v| !(*v >= 0.0 && *v <= 1.0))) {
                return Err(field(path, format!("lights[{i}].mix"), "shares must be in [0, 1]"));
            }
        }
        let mut lights = file.lights.clone();
        lights.sort_by(|a, b| a.from_s.total_cmp(&b.from_s));
        let mut world = World {
            map,
            layout,
            start,
            objects,
            target: 0,
            doors,
            people: file
                .people
                .iter()
                .zip(calls)
                .map(|(p, calls)| Person {
                    name: p.name.clone(),
                    reliability: p.reliability,
                    answer_seconds: p.answer_seconds,
                    calls,
                })
                .collect(),
            lights,
        };
        world.target = world.index_of(&file.target).map_err(|m| field(path, "target", m))?;
        Ok(world)
    }

    fn index_of(&self, class: &str) -> std::result::Result<usize, String> {
        self.objects.iter().position(|o| o.object.class == class).ok_or_else(|| {
            let known: Vec<&str> = self.objects.iter().map(|o| o.object.class.as_str()).collect();
            format!("no object of class `{class}` in the world; it has: {}", known.join(", "))
        })
    }

    /// Makes the object of class `class` the target.
    pub fn set_target(&mut self, class: &str) -> Result<()> {
        self.target = self.index_of(class).map_err(|message| Error::Param { field: "target", message })?;
        Ok(())
    }

    /// The target object (at its start).
    pub fn target_object(&self) -> &SceneObject {
        &self.objects[self.target].object
    }

    /// The objects where they are at `t` seconds.
    pub fn objects_at(&self, t: f64) -> Vec<SceneObject> {
        self.objects
            .iter()
            .map(|o| {
                let (x, y) = o.position_at(t);
                SceneObject { x, y, ..o.object.clone() }
            })
            .collect()
    }

    /// The object nearest `at` at `t` seconds, with its distance, if one stands within `within` metres.
    pub fn nearest_object(&self, t: f64, at: (f64, f64), within: f64) -> Option<NearObject> {
        self.objects_at(t)
            .into_iter()
            .map(|o| NearObject { distance: (o.x - at.0).hypot(o.y - at.1), object: o })
            .filter(|n| n.distance <= within)
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
    }

    /// The room a point is in.
    pub fn room_at(&self, x: f64, y: f64) -> Option<&str> {
        self.map.world_to_cell(x, y).and_then(|c| self.layout.room_of(c)).map(|r| r.name.as_str())
    }

    /// How often the target is in each room, as a person of the office knows (the world file's
    /// `weights`; empty when it gives none).
    pub fn target_habits(&self) -> &[(String, f64)] {
        &self.objects[self.target].habits
    }

    /// The room the target is in at `t`.
    pub fn target_room(&self, t: f64) -> Option<&str> {
        let (x, y) = self.objects[self.target].position_at(t);
        self.room_at(x, y)
    }

    /// The light at a point at `t`: the latest change for its room, else the reference.
    pub fn light_at(&self, x: f64, y: f64, t: f64) -> Light {
        let Some(room) = self.room_at(x, y) else { return Light::REFERENCE };
        self.lights
            .iter()
            .rfind(|l| l.room == room && l.from_s <= t)
            .map_or(Light::REFERENCE, |l| Light::mixed(l.gains, l.mix.unwrap_or(Light::REFERENCE.matrix)))
    }
}

/// The habits a place's `rooms` and `weights` give, normalised (checked by [`resolve`] first).
fn habits_of(place: &Place) -> Vec<(String, f64)> {
    let (Some(rooms), Some(w)) = (&place.rooms, &place.weights) else { return Vec::new() };
    let total: f64 = w.iter().sum();
    rooms.iter().cloned().zip(w.iter().map(|v| v / total)).collect()
}

/// A place to coordinates; `used` collects the rooms given out by room lists.
fn resolve(
    place: &Place,
    at: &str,
    path: &Path,
    map: &OccupancyGrid,
    layout: &MapLayout,
    rng: &mut Xoshiro256PlusPlus,
    used: &mut Vec<String>,
) -> Result<(f64, f64)> {
    let room = match (&place.room, &place.rooms) {
        (Some(_), Some(_)) => return Err(field(path, at, "give `room` or `rooms`, not both")),
        (Some(r), None) => Some(r.clone()),
        (None, Some(list)) => {
            if list.is_empty() {
                return Err(field(path, format!("{at}.rooms"), "an empty list; name at least one room"));
            }
            let free: Vec<&String> = list.iter().filter(|r| !used.contains(r)).collect();
            let pick = if let Some(w) = &place.weights {
                if w.len() != list.len()
                    || w.iter().any(|v| !(v.is_finite() && *v >= 0.0))
                    || w.iter().sum::<f64>() <= 0.0
                {
                    return Err(field(
                        path,
                        format!("{at}.weights"),
                        format!(
                            "{w:?}: give one non-negative weight per room of `rooms` ({}), not all 0",
                            list.len()
                        ),
                    ));
                }
                // The rooms still free, by their weights; when none is (or none weighs), all of them.
                let pool: Vec<(usize, f64)> = (0..list.len()).map(|i| (i, w[i])).collect();
                let free_pool: Vec<(usize, f64)> =
                    pool.iter().copied().filter(|&(i, v)| v > 0.0 && !used.contains(&list[i])).collect();
                let pool = if free_pool.is_empty() { pool } else { free_pool };
                let draw = WeightedIndex::new(pool.iter().map(|p| p.1))
                    .map_err(|e| field(path, format!("{at}.weights"), e.to_string()))?;
                list[pool[draw.sample(rng)].0].clone()
            } else if free.is_empty() {
                list[rng.random_range(0..list.len())].clone()
            } else {
                free[rng.random_range(0..free.len())].clone()
            };
            used.push(pick.clone());
            Some(pick)
        }
        (None, None) => None,
    };
    let point = |x: f64, y: f64| -> Result<(f64, f64)> {
        match map.world_to_cell(x, y) {
            Some(c) if map.is_free(c) => Ok(map.cell_center(c)),
            _ => Err(field(path, at, format!("({x:.2}, {y:.2}) is not a free map cell"))),
        }
    };
    if place.weights.is_some() && place.rooms.is_none() {
        return Err(field(path, format!("{at}.weights"), "weights go with a `rooms` list"));
    }
    match (room, place.x, place.y) {
        (None, Some(x), Some(y)) => point(x, y),
        (None, _, _) => Err(field(path, at, "give `room`, `rooms`, or both `x` and `y`")),
        (Some(room), x, y) => {
            let r = layout.room(&room).map_err(|e| field(path, format!("{at}.room"), e.to_string()))?.cells;
            if let (Some(x), Some(y)) = (x, y) {
                let (ox, oy) = map.cell_center(Cell::new(r.x0, r.y0));
                return point(ox + x, oy + y);
            }
            if x.is_some() || y.is_some() {
                // One coordinate: along the room's middle row or column.
                let (cx, cy) = map.cell_center(Cell::new((r.x0 + r.x1) / 2, (r.y0 + r.y1) / 2));
                let (ox, oy) = map.cell_center(Cell::new(r.x0, r.y0));
                return point(x.map_or(cx, |x| ox + x), y.map_or(cy, |y| oy + y));
            }
            let free: Vec<Cell> = (r.y0..=r.y1)
                .flat_map(|y| (r.x0..=r.x1).map(move |x| Cell::new(x, y)))
                .filter(|c| map.is_free(*c))
                .collect();
            if free.is_empty() {
                return Err(field(path, format!("{at}.room"), format!("`{room}` has no free cell")));
            }
            Ok(map.cell_center(free[rng.random_range(0..free.len())]))
        }
    }
}
