//! Map files (ROS map_server YAML + PGM/PNG), layouts, doors and paths, on the real SLAM maps of the data root and the
//! maps shipped in `maps/`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use hri_nav::{
    Cell, DistanceField, Error, MapLayout, OccupancyGrid, Pose2, astar, map_file, read_map, write_map,
};
use proptest::prelude::*;

/// A file of the data root (testdata/, or $HRI_DATA).
fn data(rel: &str) -> PathBuf {
    hri_data::test_file(rel)
}

fn shipped(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps").join(rel)
}

fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hri-nav-test-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn counts(grid: &OccupancyGrid) -> (usize, usize, usize) {
    let free = grid.data().iter().filter(|&&v| v == 0).count();
    let occ = grid.data().iter().filter(|&&v| v == 100).count();
    let unk = grid.data().iter().filter(|&&v| v == -1).count();
    (free, occ, unk)
}

#[test]
fn real_slam_maps_read_and_round_trip() {
    for (name, size, origin) in [("small-house", 500, -12.5), ("turtlebot3-world", 384, -10.0)] {
        let grid = read_map(data(&format!("maps/{name}/map.yaml"))).unwrap();
        assert_eq!((grid.width(), grid.height()), (size, size), "{name}");
        assert_eq!(grid.origin(), Pose2 { x: origin, y: origin, yaw: 0.0 });
        assert!((grid.resolution() - 0.05).abs() < 1e-12);
        let (free, occ, unk) = counts(&grid);
        assert_eq!(free + occ + unk, size * size, "{name}: trinary map holds only -1, 0, 100");
        assert!(free > 1000 && occ > 100 && unk > 1000, "{name}: {free} free, {occ} occupied, {unk} unknown");
        let dir = tempdir(name);
        write_map(&grid, dir.join("copy.yaml")).unwrap();
        let again = read_map(dir.join("copy.yaml")).unwrap();
        assert_eq!(grid, again, "{name}: write then read changes the map");
    }
}

#[test]
fn world_and_cell_coordinates_agree_on_a_real_map() {
    let grid = read_map(data("maps/turtlebot3-world/map.yaml")).unwrap();
    // The world origin (0, 0) is the map's centre: cell (200, 200) of a 384-cell map with origin -10 m.
    assert_eq!(grid.world_to_cell(0.0, 0.0), Some(Cell::new(200, 200)));
    let c = Cell::new(17, 301);
    let (x, y) = grid.cell_center(c);
    assert_eq!(grid.world_to_cell(x, y), Some(c));
    assert_eq!(grid.world_to_cell(-10.01, 0.0), None);
}

#[test]
fn shipped_offices_have_reachable_rooms_and_doors_that_close() {
    for name in ["office", "office-large"] {
        let mut grid = read_map(shipped(&format!("{name}/{name}.yaml"))).unwrap();
        let layout = MapLayout::read(shipped(&format!("{name}/{name}.layout.yaml"))).unwrap();
        layout.check(&grid).unwrap();
        if name == "office-large" {
            assert!(grid.width() >= 100 && grid.height() >= 100);
        }
        let corridor = layout.room("corridor").unwrap().cells;
        let start = Cell::new((corridor.x0 + corridor.x1) / 2, (corridor.y0 + corridor.y1) / 2);
        let field = DistanceField::new(&grid, start);
        let rooms: Vec<_> = layout.rooms.iter().filter(|r| r.name != "corridor").collect();
        assert_eq!(rooms.len(), layout.doors.len());
        for room in &rooms {
            let free: Vec<Cell> = room.cells.cells().filter(|&c| grid.is_free(c)).collect();
            assert!(free.iter().all(|&c| field.reachable(c)), "{name}: part of {} is unreachable", room.name);
        }
        // Closing each door cuts off exactly its room; opening it again restores the paths.
        for (room, door) in rooms.iter().zip(&layout.doors) {
            let inside = room.cells.cells().find(|&c| grid.is_free(c)).unwrap();
            let before = astar(&grid, start, inside).unwrap();
            layout.close_door(&mut grid, &door.name).unwrap();
            assert!(astar(&grid, start, inside).is_none(), "{name}: {} still reachable", room.name);
            assert!(!DistanceField::new(&grid, start).reachable(inside));
            layout.open_door(&mut grid, &door.name).unwrap();
            assert_eq!(astar(&grid, start, inside).unwrap().length, before.length);
        }
    }
}

#[test]
fn astar_agrees_with_the_distance_field_on_a_real_map() {
    let grid = read_map(data("maps/small-house/map.yaml")).unwrap();
    let free: Vec<Cell> = grid.free_cells().collect();
    let start = free[free.len() / 2];
    let field = DistanceField::new(&grid, start);
    let mut checked = 0;
    for &goal in free.iter().step_by(free.len() / 40) {
        match (astar(&grid, start, goal), field.distance(goal)) {
            (Some(path), Some(d)) => {
                assert!((path.length - d).abs() < 1e-9, "A* {} vs Dijkstra {d}", path.length);
                assert!(path.length + 1e-9 >= start.euclidean(goal));
                assert_eq!(path.cells.first(), Some(&start));
                assert_eq!(path.cells.last(), Some(&goal));
                assert!(path.cells.iter().all(|&c| grid.is_free(c)));
                checked += 1;
            }
            (None, None) => {}
            (a, b) => panic!("A* {a:?} and the distance field {b:?} disagree on reachability of {goal:?}"),
        }
    }
    assert!(checked > 10);
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const PGM_2X2: &[u8] = b"P5\n2 2\n255\n\x00\xfe\xcd\xfe";

#[test]
fn bad_maps_give_errors_that_name_file_and_field() {
    let dir = tempdir("bad");
    std::fs::write(dir.join("m.pgm"), PGM_2X2).unwrap();
    let base = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n";
    let cases: [(&str, String, &str); 6] = [
        (
            "missing-image.yaml",
            base.replace("m.pgm", "nowhere.pgm") + "occupied_thresh: 0.65\nfree_thresh: 0.2\n",
            "nowhere.pgm",
        ),
        ("thresholds.yaml", format!("{base}occupied_thresh: 0.2\nfree_thresh: 0.65\n"), "free_thresh"),
        ("range.yaml", format!("{base}occupied_thresh: 1.5\nfree_thresh: 0.2\n"), "occupied_thresh"),
        (
            "resolution.yaml",
            base.replace("0.05", "-1") + "occupied_thresh: 0.65\nfree_thresh: 0.2\n",
            "resolution",
        ),
        ("syntax.yaml", format!("{base}occupied_thresh: [0.65\nfree_thresh: 0.2\n"), "syntax.yaml"),
        ("missing.yaml", "image: m.pgm\nresolution: 0.05\n".to_string(), "origin"),
    ];
    for (file, text, needle) in cases {
        let path = write(&dir, file, &text);
        let err = read_map(&path).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains(needle), "{file}: `{msg}` does not mention {needle}");
        assert!(
            msg.contains(file) || matches!(err, Error::Io { .. }),
            "{file}: `{msg}` does not name the file"
        );
    }
    let path = write(
        &dir,
        "garbage.yaml",
        "image: g.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
    );
    std::fs::write(dir.join("g.pgm"), b"P5\n2 2\n255\n\x00").unwrap();
    assert!(matches!(read_map(&path), Err(Error::Image { .. })));
}

#[test]
fn modes_negate_and_png_follow_map_server() {
    let dir = tempdir("modes");
    std::fs::write(dir.join("m.pgm"), PGM_2X2).unwrap();
    let yaml = |extra: &str| {
        format!(
            "image: m.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n{extra}"
        )
    };
    // Top row of the image (0, 254) is the map's row 1.
    let grid = read_map(write(&dir, "t.yaml", &yaml("negate: 0\n"))).unwrap();
    assert_eq!(grid.data(), &[-1, 0, 100, 0]);
    let grid = read_map(write(&dir, "n.yaml", &yaml("negate: 1\n"))).unwrap();
    assert_eq!(grid.data(), &[100, 100, 0, 100], "negated, 205 reads as p = 0.80: occupied");
    let grid = read_map(write(&dir, "s.yaml", &yaml("mode: scale\n"))).unwrap();
    assert_eq!(grid.get(Cell::new(0, 0)), 1, "205 lies just above free_thresh: the lowest scaled value");
    std::fs::write(dir.join("r.pgm"), b"P5\n2 1\n255\n\x32\xff").unwrap();
    let grid = read_map(write(&dir, "r.yaml", &yaml("mode: raw\n").replace("m.pgm", "r.pgm"))).unwrap();
    assert_eq!(grid.data(), &[50, -1]);
    // The same map as an RGB PNG reads the same as the PGM.
    let png = image::RgbImage::from_fn(2, 2, |x, y| {
        let v = [[0u8, 254], [205, 254]][y as usize][x as usize];
        image::Rgb([v, v, v])
    });
    png.save(dir.join("m.png")).unwrap();
    let from_png = read_map(write(&dir, "p.yaml", &yaml("").replace("m.pgm", "m.png"))).unwrap();
    let from_pgm = read_map(dir.join("t.yaml")).unwrap();
    assert_eq!(from_png.data(), from_pgm.data());
}

#[test]
fn layouts_round_trip_and_reject_bad_rooms() {
    let layout = MapLayout::read(shipped("office/office.layout.yaml")).unwrap();
    let text = layout.to_yaml();
    assert_eq!(MapLayout::parse(&text, Path::new("x")).unwrap(), layout);
    let grid = OccupancyGrid::free(10, 10, 0.1).unwrap();
    let bad =
        MapLayout::parse("rooms:\n  - name: big\n    cells: [0, 0, 10, 3]\n", Path::new("b.yaml")).unwrap();
    assert!(bad.check(&grid).unwrap_err().to_string().contains("room `big`"));
    let err = MapLayout::parse("rooms:\n  - name: x\n    cell: [0, 0, 1, 1]\n", Path::new("typo.yaml"))
        .unwrap_err();
    assert!(err.to_string().contains("typo.yaml"));
    assert!(layout.door("door 99").unwrap_err().to_string().contains("door 1"));
}

fn arb_grid() -> impl Strategy<Value = OccupancyGrid> {
    (1usize..20, 1usize..20).prop_flat_map(|(w, h)| {
        proptest::collection::vec(prop_oneof![Just(0i8), Just(100i8), Just(-1i8)], w * h).prop_map(
            move |data| {
                OccupancyGrid::from_data(w, h, 0.05, Pose2 { x: -1.5, y: 2.25, yaw: 0.0 }, data).unwrap()
            },
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn trinary_grids_round_trip_through_files(grid in arb_grid()) {
        let dir = tempdir("prop");
        let yaml = dir.join(format!("g{}x{}.yaml", grid.width(), grid.height()));
        write_map(&grid, &yaml).unwrap();
        prop_assert_eq!(read_map(&yaml).unwrap(), grid);
    }

    #[test]
    fn astar_matches_dijkstra_on_random_grids(grid in arb_grid(), a in 0usize..400, b in 0usize..400) {
        let (a, b) = (grid.cell(a % grid.len()), grid.cell(b % grid.len()));
        let field = DistanceField::new(&grid, a);
        let path = astar(&grid, a, b);
        prop_assert_eq!(path.as_ref().map(|p| p.length), field.distance(b).filter(|_| grid.is_free(b)));
    }

    #[test]
    fn arbitrary_bytes_never_panic_the_readers(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = map_file::parse_metadata(&text, Path::new("fuzz.yaml"));
        let _ = MapLayout::parse(&text, Path::new("fuzz.yaml"));
        let meta = map_file::saver_metadata(&OccupancyGrid::free(1, 1, 1.0).unwrap(), "x.pgm");
        let _ = map_file::grid_from_image(&meta, &bytes, Path::new("x.pgm"));
    }
}
