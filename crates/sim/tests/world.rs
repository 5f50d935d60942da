//! The world file: the built-in office reads, places its objects in distinct rooms deterministically for a
//! seed, round-trips through YAML, and bad files get errors naming the file and the field.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use hri_nav::Twist;
use hri_sim::camera::Light;
use hri_sim::{Body, BodyParams, World, WorldFile};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn office_file() -> (WorldFile, PathBuf) {
    let path = root().join("worlds/office.yaml");
    let file: WorldFile = serde_saphyr::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    (file, path)
}

#[test]
fn the_office_places_each_object_in_its_own_room_the_same_way_for_a_seed() {
    for seed in 1..=6 {
        let w = World::office(seed).unwrap();
        assert_eq!(w.objects.len(), 5);
        assert_eq!(w.target_object().class, "blue box");
        // The four placed by the seed; the fifth is the visitor's bag, which starts in the corridor and walks.
        let (placed, visitor) = w.objects.split_at(4);
        assert!(visitor[0].speed > 0.0 && !visitor[0].path.is_empty());
        assert_eq!(w.room_at(visitor[0].object.x, visitor[0].object.y), Some("corridor"));
        let rooms: Vec<&str> = placed.iter().map(|o| w.room_at(o.object.x, o.object.y).unwrap()).collect();
        assert!(rooms.iter().all(|r| *r != "corridor"), "{rooms:?}");
        for (i, r) in rooms.iter().enumerate() {
            assert!(!rooms[..i].contains(r), "two objects in {r}: {rooms:?}");
        }
        assert_eq!(w.room_at(w.start.x, w.start.y), Some("corridor"));
        let again = World::office(seed).unwrap();
        assert_eq!(w.objects, again.objects);
        assert_eq!(w.doors[0].door, "door 4");
        assert!(w.doors[0].closes && w.doors[0].at_s == 90.0);
    }
    let a = World::office(1).unwrap();
    let differs = (2..=6).any(|s| World::office(s).unwrap().objects != a.objects);
    assert!(differs, "the seed must move the objects");
}

/// The built-in office is the repository's files, compiled in: the same world for every seed.
#[test]
fn the_built_in_office_is_the_one_the_files_describe() {
    assert_eq!(WorldFile::office().unwrap(), office_file().0);
    for seed in [1, 7] {
        let (built_in, read) = (World::office(seed).unwrap(), World::read(office_file().1, seed).unwrap());
        assert_eq!(built_in.map, read.map);
        assert_eq!(built_in.layout, read.layout);
        assert_eq!(built_in.objects, read.objects);
        assert_eq!(built_in.start, read.start);
        assert_eq!(built_in.doors, read.doors);
    }
    // Every object has its surface; the look-alike bin shares the box's main colour, not its texture.
    let w = World::office(1).unwrap();
    let surface = |class: &str| {
        w.objects.iter().find(|o| o.object.class == class).and_then(|o| o.object.texture.clone()).unwrap()
    };
    assert!(w.objects.iter().all(|o| o.object.texture.is_some()));
    let (boxed, bin) = (surface("blue box"), surface("blue bin"));
    let mean = |f: &hri_vision::Frame| {
        [0, 1, 2].map(|c| f.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / f.pixels.len() as f64)
    };
    let (a, b) = (mean(&boxed), mean(&bin));
    assert!(a[2] > a[0] + 80.0 && b[2] > b[0] + 80.0, "{a:?} {b:?}");
    assert!((0..3).all(|c| (a[c] - b[c]).abs() < 40.0), "{a:?} {b:?}");
    assert_ne!(boxed, bin);
}

#[test]
fn the_world_file_round_trips_and_moving_objects_and_lights_follow_the_clock() {
    let (mut file, path) = office_file();
    let text = file.to_yaml().unwrap();
    let back = WorldFile::parse(&text, &path).unwrap();
    assert_eq!(back, file);
    // A cup moving along the corridor; room 1 darkening at 60 s.
    file.objects[1].place = hri_sim::world::Place { x: Some(1.0), y: Some(4.0), ..Default::default() };
    file.objects[1].path = vec![[3.0, 4.0]];
    file.objects[1].speed = Some(0.5);
    file.lights.push(hri_sim::world::LightSpec {
        room: "room 1".into(),
        gains: [0.5, 0.5, 0.5],
        mix: None,
        from_s: 60.0,
    });
    let w = World::build(&file, &path, 1).unwrap();
    let (x0, y0) = w.objects[1].position_at(0.0);
    let (x2, _) = w.objects[1].position_at(2.0);
    let leg = ((3.0 - x0).powi(2) + (4.0 - y0).powi(2)).sqrt();
    let (xr, _) = w.objects[1].position_at(2.0 * leg / 0.5 + 0.2);
    assert!((x2 - x0 - 1.0).abs() < 1e-3, "{x0} {x2}");
    assert!((xr - x0 - 0.1).abs() < 1e-3, "back near the start after a round trip: {xr}");
    let (cx, cy) = w.map.cell_center(hri_nav::Cell::new(60, 30));
    assert_eq!(w.light_at(cx, cy, 10.0), Light::REFERENCE);
    assert_eq!(w.light_at(cx, cy, 61.0), Light::from([0.5; 3]));
}

fn carry(object: &str, at_s: f64, room: &str) -> hri_sim::world::MoveSpec {
    hri_sim::world::MoveSpec {
        object: object.into(),
        at_s,
        to: hri_sim::world::Place { room: Some(room.into()), ..Default::default() },
    }
}

#[test]
fn a_person_carries_an_object_to_another_room_and_it_stays_there() {
    let (mut file, path) = office_file();
    file.people[0].moves = vec![carry("blue box", 40.0, "room 5"), carry("blue box", 20.0, "room 2")];
    let text = file.to_yaml().unwrap();
    assert_eq!(WorldFile::parse(&text, &path).unwrap(), file, "moves round-trip");
    let w = World::build(&file, &path, 3).unwrap();
    let start = w.room_at(w.target_object().x, w.target_object().y).map(str::to_string);
    assert_eq!(w.target_room(19.9).map(str::to_string), start);
    // Written out of order: the earlier move happens first.
    assert_eq!(w.target_room(20.0), Some("room 2"));
    assert_eq!(w.target_room(39.0), Some("room 2"));
    assert_eq!(w.target_room(40.0), Some("room 5"));
    assert_eq!(w.target_room(1e6), Some("room 5"));
    // A call to a room puts the goal on a free cell there.
    file.people[0].calls = vec![hri_sim::world::CallSpec {
        at_s: 12.0,
        to: hri_sim::world::Place { room: Some("room 3".into()), ..Default::default() },
    }];
    let called = World::build(&file, &path, 3).unwrap();
    let (t, (cx, cy)) = called.people[0].calls[0];
    assert_eq!((t, called.room_at(cx, cy)), (12.0, Some("room 3")));
    let (x, y) = w.objects[w.target].position_at(45.0);
    assert!(w.map.world_to_cell(x, y).is_some_and(|c| w.map.is_free(c)));
}

#[test]
fn every_shipped_world_loads() {
    let dir = root().join("worlds");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "yaml") {
            World::read(&path, 1).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
    }
    assert!(n >= 4, "{n} worlds in {}", dir.display());
    let mixed = World::read(dir.join("office-mixed-light.yaml"), 1).unwrap();
    let r = mixed.layout.room("room 1").unwrap().cells;
    let (cx, cy) = mixed.map.cell_center(hri_nav::Cell::new((r.x0 + r.x1) / 2, (r.y0 + r.y1) / 2));
    assert_ne!(mixed.light_at(cx, cy, 0.0), Light::from([1.2, 1.0, 0.7]), "the lamp's cross-talk is kept");
}

#[test]
fn an_object_with_habits_goes_to_its_rooms_as_often_as_they_say() {
    let path = root().join("worlds/office-habits.yaml");
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    for seed in 0..600 {
        let w = World::read(&path, seed).unwrap();
        *counts.entry(w.target_room(0.0).unwrap().to_string()).or_default() += 1;
        let habits = w.target_habits();
        assert_eq!(habits.len(), 5);
        assert!((habits.iter().map(|h| h.1).sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(habits[1], ("room 2".to_string(), 0.5));
    }
    // Room 2 half the time, room 5 a quarter, the others one time in twelve (50 of 600): within 4.5
    // standard deviations of a binomial count.
    for (room, share) in [("room 1", 1.0f64 / 12.0), ("room 2", 0.5), ("room 5", 0.25)] {
        let (n, mean) = (counts[room] as f64, 600.0 * share);
        let sd = (600.0 * share * (1.0 - share)).sqrt();
        assert!((n - mean).abs() < 4.5 * sd, "{room}: {n} of 600, expected about {mean}");
    }
    // Objects without weights have no habits, and the office's own placement is unchanged by them.
    let office = World::read(root().join("worlds/office.yaml"), 1).unwrap();
    assert!(office.target_habits().is_empty());
}

#[test]
fn bad_world_files_name_the_file_and_the_field() {
    let (file, path) = office_file();
    type Edit = Box<dyn Fn(&mut WorldFile)>;
    let cases: Vec<(Edit, &str)> = vec![
        (Box::new(|f| f.target = "golden egg".into()), "field `target`: no object of class `golden egg`"),
        (Box::new(|f| f.objects[0].place.rooms = Some(vec!["attic".into()])), "objects[0].place.room"),
        (Box::new(|f| f.doors[0].door = "door 9".into()), "doors[0].door"),
        (Box::new(|f| f.objects[0].place.weights = Some(vec![1.0, 2.0])), "objects[0].place.weights"),
        (
            Box::new(|f| f.objects[0].place.weights = Some(vec![1.0, -1.0, 1.0, 1.0, 1.0])),
            "objects[0].place.weights",
        ),
        (Box::new(|f| f.objects[0].place.weights = Some(vec![0.0; 5])), "not all 0"),
        (Box::new(|f| f.people[0].reliability = 1.5), "people[0].reliability"),
        (Box::new(|f| f.lights[0].room = "cellar".into()), "lights[0].room"),
        (
            Box::new(|f| f.lights[0].mix = Some([[1.5, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),
            "lights[0].mix",
        ),
        (Box::new(|f| f.objects[1].class = "blue box".into()), "appears twice"),
        (Box::new(|f| f.objects[2].place = Default::default()), "objects[2].place"),
        (Box::new(|f| f.map = "missing.yaml".into()), "missing.yaml"),
        (
            Box::new(|f| f.people[0].moves = vec![carry("golden egg", 5.0, "room 2")]),
            "people[0].moves[0].object",
        ),
        (Box::new(|f| f.people[0].moves = vec![carry("red cup", -1.0, "room 2")]), "people[0].moves[0].at_s"),
        (Box::new(|f| f.people[0].moves = vec![carry("red cup", 5.0, "attic")]), "people[0].moves[0].to"),
        (
            Box::new(|f| {
                f.people[0].calls = vec![hri_sim::world::CallSpec {
                    at_s: f64::NAN,
                    to: hri_sim::world::Place { room: Some("room 2".into()), ..Default::default() },
                }]
            }),
            "people[0].calls[0].at_s",
        ),
    ];
    for (edit, expected) in cases {
        let mut f = file.clone();
        edit(&mut f);
        let e = World::build(&f, &path, 1).unwrap_err().to_string();
        assert!(e.contains(expected), "{e} should contain {expected}");
        if !expected.contains("missing") {
            assert!(e.contains("office.yaml"), "{e} should name the file");
        }
    }
    let dir = std::env::temp_dir().join(format!("hri-world-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "map: x.yaml\nlayout: [1, 2\n").unwrap();
    let e = World::read(&bad, 1).unwrap_err().to_string();
    assert!(e.contains("bad.yaml") && e.contains("line"), "{e}");
    std::fs::write(
        &bad,
        "map: x.yaml\nlayout: y.yaml\nstart: {room: a}\ntarget: t\nobjects: []\nweather: rain\n",
    )
    .unwrap();
    let e = World::read(&bad, 1).unwrap_err().to_string();
    assert!(e.contains("weather"), "{e}");
}

#[test]
fn the_body_drives_is_stopped_by_walls_and_its_odometry_drifts() {
    let w = World::office(1).unwrap();
    let mut a = Body::new(w.start, BodyParams::default(), 7).unwrap();
    let mut b = Body::new(w.start, BodyParams::default(), 7).unwrap();
    for _ in 0..600 {
        a.step(&w.map, Twist { linear: 0.5, angular: 0.0 }, 0.1);
        b.step(&w.map, Twist { linear: 0.5, angular: 0.0 }, 0.1);
    }
    assert_eq!(a.odom, b.odom, "same seed, same drift");
    // 30 s at 0.5 m/s east along the corridor: the wall at its east end stops the robot.
    assert!(a.distance < 15.0 && a.distance > 5.0, "{}", a.distance);
    assert!(w.map.world_to_cell(a.truth.x, a.truth.y).is_some_and(|c| w.map.is_free(c)));
    assert!((a.odom.x - a.truth.x).abs() + (a.odom.y - a.truth.y).abs() > 1e-6);
    let s = a.scan(&w.map);
    assert_eq!(s.ranges.len(), 180);
    assert!(s.ranges.iter().any(|r| *r < 1.0), "a wall ahead");
    assert!(
        Body::new(w.start, BodyParams { beams: 0, ..BodyParams::default() }, 1)
            .unwrap_err()
            .to_string()
            .contains("beams")
    );
}

mod round_trip {
    use hri_sim::WorldFile;
    use hri_sim::world::{CallSpec, DoorSpec, LightSpec, MoveSpec, ObjectSpec, PersonSpec, Place};
    use proptest::prelude::*;

    fn place() -> impl Strategy<Value = Place> {
        prop_oneof![
            "[a-z0-9 ]{1,8}".prop_map(|r| Place { room: Some(r), ..Default::default() }),
            proptest::collection::vec("[a-z0-9 ]{1,8}", 1..4)
                .prop_map(|rs| Place { rooms: Some(rs), ..Default::default() }),
            (-50.0f64..50.0, -50.0f64..50.0).prop_map(|(x, y)| Place {
                x: Some(x),
                y: Some(y),
                ..Default::default()
            }),
        ]
    }

    proptest! {
        #[test]
        fn world_files_round_trip(
            target in "[a-z ]{1,10}",
            objects in proptest::collection::vec(("[a-z ]{1,10}", any::<[u8; 3]>(), 0.01f64..1.0, place(), proptest::collection::vec(any::<[i8; 2]>(), 0..3)), 0..4),
            doors in proptest::collection::vec(("[a-z0-9 ]{1,8}", proptest::option::of(0.0f64..1e4), proptest::option::of(0.0f64..1e4)), 0..3),
            people in proptest::collection::vec(("[a-z]{1,8}", 0.0f64..1.0, 0.0f64..60.0, proptest::collection::vec(("[a-z ]{1,10}", 0.0f64..1e3, place()), 0..3)), 0..2),
            lights in proptest::collection::vec(("[a-z0-9 ]{1,8}", any::<[u8; 3]>(), 0.0f64..1e3, proptest::option::of(any::<[[u8; 3]; 3]>())), 0..3),
        ) {
            let file = WorldFile {
                map: "m.yaml".into(),
                layout: "l.yaml".into(),
                start: Place { room: Some("corridor".into()), x: Some(0.5), ..Default::default() },
                target,
                objects: objects.into_iter().map(|(class, colour, r, place, path)| ObjectSpec {
                    class, colour, radius: r, height: 2.0 * r, place,
                    path: path.into_iter().map(|p| [f64::from(p[0]) / 4.0, f64::from(p[1]) / 4.0]).collect(),
                    speed: None,
                    texture: (r > 0.5).then(|| format!("t{r:.2}.png").into()),
                }).collect(),
                doors: doors.into_iter().map(|(door, close_at_s, open_at_s)| DoorSpec { door, close_at_s, open_at_s }).collect(),
                people: people.into_iter().map(|(name, reliability, answer_seconds, moves)| PersonSpec {
                    name, reliability, answer_seconds,
                    calls: moves.iter().map(|(_, at_s, to)| CallSpec { at_s: *at_s, to: to.clone() }).collect(),
                    moves: moves.into_iter().map(|(object, at_s, to)| MoveSpec { object, at_s, to }).collect(),
                }).collect(),
                lights: lights.into_iter().map(|(room, g, from_s, mix)| LightSpec {
                    room, gains: g.map(|v| f64::from(v) / 100.0), from_s,
                    mix: mix.map(|m| m.map(|row| row.map(|v| f64::from(v) / 255.0))),
                }).collect(),
            };
            let text = file.to_yaml().unwrap();
            let back = WorldFile::parse(&text, std::path::Path::new("w.yaml")).unwrap();
            prop_assert_eq!(back, file);
        }
    }
}
