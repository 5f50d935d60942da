//! ROS `map_server` maps: a YAML file naming an image (PGM or PNG) and how to read it.
//!
//! Reading follows `map_server`: each pixel's grey level (the mean of its colour channels) gives
//! `p = (255 − v) / 255` (or `v / 255` with `negate: 1`); in `trinary` mode (the default) `p > occupied_thresh`
//! is occupied (100), `p < free_thresh` free (0), anything else unknown (−1); `scale` mode keeps the values
//! between the thresholds as 1..=99; `raw` mode stores the pixel value itself (0..=100, larger values unknown).
//! The image's top row is the map's highest row.
//!
//! Writing follows `map_saver`: a trinary PGM (free 254, occupied 0, unknown 205) and a YAML with
//! `occupied_thresh: 0.65` and `free_thresh: 0.196`, so the grid reads back unchanged.

use std::path::{Path, PathBuf};

use image::{DynamicImage, GenericImageView};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::grid::{FREE, OCCUPIED, OccupancyGrid, Pose2, UNKNOWN};

/// How pixel values become occupancy values (`mode` in the YAML).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// Occupied, free or unknown by the two thresholds.
    #[default]
    Trinary,
    /// Like trinary, but values between the thresholds are scaled to 1..=99.
    Scale,
    /// The pixel value is the occupancy value.
    Raw,
}

/// The YAML half of a map, as `map_server` reads it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapMetadata {
    /// The image file, relative to the YAML file (or absolute).
    pub image: String,
    /// Metres per cell.
    pub resolution: f64,
    /// Pose of the lower-left pixel: `[x, y, yaw]`.
    pub origin: Vec<f64>,
    /// 1 when white means occupied.
    #[serde(default)]
    pub negate: i64,
    /// Probability above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Probability below which a cell is free.
    pub free_thresh: f64,
    /// How pixel values are read.
    #[serde(default, skip_serializing_if = "is_trinary")]
    pub mode: MapMode,
}

fn is_trinary(mode: &MapMode) -> bool {
    *mode == MapMode::Trinary
}

impl MapMetadata {
    /// Checks every field; the error names the file and the field.
    pub fn check(&self, path: &Path) -> Result<()> {
        let bad =
            |field: &'static str, message: String| Error::Field { path: path.to_path_buf(), field, message };
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(bad(
                "resolution",
                format!("{} is not a positive number of metres per cell", self.resolution),
            ));
        }
        if self.origin.len() != 3 || self.origin.iter().any(|v| !v.is_finite()) {
            return Err(bad("origin", format!("{:?} must be three finite numbers [x, y, yaw]", self.origin)));
        }
        if !(0..=1).contains(&self.negate) {
            return Err(bad("negate", format!("{} must be 0 or 1", self.negate)));
        }
        for (field, v) in [("occupied_thresh", self.occupied_thresh), ("free_thresh", self.free_thresh)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(field, format!("{v} must be a probability in [0, 1]")));
            }
        }
        if self.free_thresh >= self.occupied_thresh {
            return Err(bad(
                "free_thresh",
                format!(
                    "{} must be below occupied_thresh ({}); map_saver writes 0.196 and 0.65",
                    self.free_thresh, self.occupied_thresh
                ),
            ));
        }
        if self.image.trim().is_empty() {
            return Err(bad("image", "is empty; name the PGM or PNG file beside the YAML".into()));
        }
        Ok(())
    }

    /// The origin as a pose.
    pub fn origin_pose(&self) -> Pose2 {
        Pose2 {
            x: self.origin.first().copied().unwrap_or(0.0),
            y: self.origin.get(1).copied().unwrap_or(0.0),
            yaw: self.origin.get(2).copied().unwrap_or(0.0),
        }
    }

    /// The image path, resolved against the YAML file's folder.
    pub fn image_path(&self, yaml_path: &Path) -> PathBuf {
        let image = Path::new(&self.image);
        if image.is_absolute() {
            image.to_path_buf()
        } else {
            yaml_path.parent().unwrap_or(Path::new(".")).join(image)
        }
    }
}

/// Parses the YAML half of a map (without reading the image).
pub fn parse_metadata(text: &str, path: &Path) -> Result<MapMetadata> {
    let meta: MapMetadata = serde_saphyr::from_str(text).map_err(|e| Error::Yaml {
        path: path.to_path_buf(),
        message: format!(
            "{e} (a map YAML has image, resolution, origin, negate, occupied_thresh, free_thresh, mode)"
        ),
    })?;
    meta.check(path)?;
    Ok(meta)
}

/// Reads a map: the YAML at `yaml_path` and the image it names.
pub fn read_map(yaml_path: impl AsRef<Path>) -> Result<OccupancyGrid> {
    read_map_with(yaml_path.as_ref(), &|p: &Path| std::fs::read(p))
}

/// [`read_map`] with the files read by `read` instead of the file system (files compiled into a program,
/// an archive, ...).
pub fn read_map_with(
    yaml_path: &Path,
    read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<OccupancyGrid> {
    let text = read_text(yaml_path, read)?;
    let meta = parse_metadata(&text, yaml_path)?;
    let image_path = meta.image_path(yaml_path);
    let bytes = read(&image_path).map_err(|source| Error::Io { path: image_path.clone(), source })?;
    grid_from_image(&meta, &bytes, &image_path)
}

/// A text file read by `read`; not UTF-8 is an I/O error naming the file, as `std::fs::read_to_string` gives.
pub(crate) fn read_text(path: &Path, read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>) -> Result<String> {
    let io = |source| Error::Io { path: path.into(), source };
    String::from_utf8(read(path).map_err(io)?)
        .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))
}

/// Decodes a map image (PGM or PNG bytes) with the reading rules of `meta`.
pub fn grid_from_image(meta: &MapMetadata, bytes: &[u8], image_path: &Path) -> Result<OccupancyGrid> {
    let decode_err = |message: String| Error::Image { path: image_path.to_path_buf(), message };
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| decode_err(e.to_string()))?;
    let mut reader = reader;
    // A map is at most a few thousand cells a side; refuse images that would need gigabytes.
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(32_768);
    limits.max_image_height = Some(32_768);
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    let img: DynamicImage = reader.decode().map_err(|e| decode_err(e.to_string()))?;
    let (width, height) = img.dimensions();
    let (width, height) = (width as usize, height as usize);
    let has_alpha = img.color().has_alpha();
    let rgba = img.to_rgba8();
    let mut data = vec![UNKNOWN; width * height];
    let span = meta.occupied_thresh - meta.free_thresh;
    for (px, py, pixel) in rgba.enumerate_pixels() {
        let [r, g, b, a] = pixel.0;
        let grey = if img.color().channel_count() >= 3 {
            (u32::from(r) + u32::from(g) + u32::from(b)) as f64 / 3.0
        } else {
            f64::from(r)
        };
        let value = match meta.mode {
            MapMode::Raw => {
                if grey <= 100.0 {
                    grey.round() as i8
                } else {
                    UNKNOWN
                }
            }
            MapMode::Trinary | MapMode::Scale => {
                let shade = if meta.negate == 1 { 255.0 - grey } else { grey };
                let p = (255.0 - shade) / 255.0;
                if p > meta.occupied_thresh {
                    OCCUPIED
                } else if p < meta.free_thresh {
                    FREE
                } else if meta.mode == MapMode::Trinary || (has_alpha && a < 255) {
                    UNKNOWN
                } else {
                    (1.0 + 98.0 * (p - meta.free_thresh) / span).round().clamp(1.0, 99.0) as i8
                }
            }
        };
        let row = height - 1 - py as usize;
        data[row * width + px as usize] = value;
    }
    OccupancyGrid::from_data(width, height, meta.resolution, meta.origin_pose(), data)
        .map_err(|e| decode_err(e.to_string()))
}

/// The metadata `map_saver` would write for a grid whose image is `image`.
pub fn saver_metadata(grid: &OccupancyGrid, image: &str) -> MapMetadata {
    let o = grid.origin();
    MapMetadata {
        image: image.to_string(),
        resolution: grid.resolution(),
        origin: vec![o.x, o.y, o.yaw],
        negate: 0,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode: MapMode::Trinary,
    }
}

/// The YAML text of map metadata, laid out as `map_saver` writes it (`origin` as a flow list).
pub fn metadata_yaml(meta: &MapMetadata) -> String {
    let image = serde_json::to_string(&meta.image).unwrap_or_else(|_| "map.pgm".into());
    let origin: Vec<String> = meta.origin.iter().map(|v| format!("{v:?}")).collect();
    let mut text = format!(
        "image: {image}\nresolution: {:?}\norigin: [{}]\nnegate: {}\noccupied_thresh: {:?}\nfree_thresh: {:?}\n",
        meta.resolution,
        origin.join(", "),
        meta.negate,
        meta.occupied_thresh,
        meta.free_thresh
    );
    match meta.mode {
        MapMode::Trinary => {}
        MapMode::Scale => text.push_str("mode: scale\n"),
        MapMode::Raw => text.push_str("mode: raw\n"),
    }
    text
}

/// Grey level `map_saver` writes for a value: free (0..=25) 254, occupied (65..=100) 0, others 205.
pub fn saver_shade(value: i8) -> u8 {
    match value {
        0..=25 => 254,
        65..=100 => 0,
        _ => 205,
    }
}

/// Encodes the grid as `map_saver`'s binary PGM (P5), top row first.
pub fn encode_pgm(grid: &OccupancyGrid) -> Vec<u8> {
    let (w, h) = (grid.width(), grid.height());
    let mut out =
        format!("P5\n# CREATOR: hri-nav {:.3} m/pix\n{w} {h}\n255\n", grid.resolution()).into_bytes();
    out.reserve(w * h);
    for row in (0..h).rev() {
        out.extend(grid.data()[row * w..(row + 1) * w].iter().map(|&v| saver_shade(v)));
    }
    out
}

/// Writes a map as `map_saver` does: `yaml_path` and an image beside it with the same stem and `.pgm`.
/// Values become trinary (see [`saver_shade`]).
pub fn write_map(grid: &OccupancyGrid, yaml_path: impl AsRef<Path>) -> Result<()> {
    let yaml_path = yaml_path.as_ref();
    let stem = yaml_path.file_stem().and_then(|s| s.to_str()).unwrap_or("map");
    let image_name = format!("{stem}.pgm");
    let image_path = yaml_path.with_file_name(&image_name);
    std::fs::write(&image_path, encode_pgm(grid)).map_err(|source| Error::Io { path: image_path, source })?;
    let yaml = metadata_yaml(&saver_metadata(grid, &image_name));
    std::fs::write(yaml_path, yaml).map_err(|source| Error::Io { path: yaml_path.into(), source })
}
