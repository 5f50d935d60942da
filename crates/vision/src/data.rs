//! Reading frames and the datasets of the corpus's `vision-data` (or `testdata/vision-data`): any RGB image ([`Frame::read`]) and the
//! MLS colour-chart tiles with their label maps ([`MlsDataset::read`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Reads a text file; a binary one is an error saying what was `expected`.
pub(crate) fn read_text(path: &Path, expected: &str) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })?;
    String::from_utf8(bytes).map_err(|e| Error::Data {
        path: path.to_path_buf(),
        line: 0,
        message: format!(
            "not text (invalid UTF-8 at byte {}); expected {expected}",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// An 8-bit sRGB image, row-major.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Frame {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels, row-major.
    pub pixels: Vec<[u8; 3]>,
}

impl Frame {
    /// Reads a PNG, JPEG or PNM image as sRGB.
    pub fn read(path: &Path) -> Result<Frame> {
        let img = image::open(path)
            .map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?
            .to_rgb8();
        let (w, h) = img.dimensions();
        Ok(Frame { width: w as usize, height: h as usize, pixels: img.pixels().map(|p| p.0).collect() })
    }

    /// Decodes an image file's bytes (PNG, JPEG, PNM) as sRGB; `path` names it in errors.
    pub fn decode(bytes: &[u8], path: &Path) -> Result<Frame> {
        let img = image::load_from_memory(bytes)
            .map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?
            .to_rgb8();
        let (w, h) = img.dimensions();
        Ok(Frame { width: w as usize, height: h as usize, pixels: img.pixels().map(|p| p.0).collect() })
    }

    /// The pixel at column `x`, row `y`.
    pub fn at(&self, x: usize, y: usize) -> [u8; 3] {
        self.pixels[y * self.width + x]
    }

    /// Writes the frame (the format follows the extension: PNG, JPEG, PNM).
    pub fn write(&self, path: &Path) -> Result<()> {
        let raw: Vec<u8> = self.pixels.iter().flatten().copied().collect();
        let img = image::RgbImage::from_raw(self.width as u32, self.height as u32, raw).ok_or_else(|| {
            Error::Image { path: path.to_path_buf(), message: "pixel count does not match the size".into() }
        })?;
        img.save(path).map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })
    }

    /// Sets one pixel (ignored outside the frame).
    pub fn put(&mut self, x: f32, y: f32, colour: [u8; 3]) {
        if x >= 0.0 && y >= 0.0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = y as usize * self.width + x as usize;
            self.pixels[i] = colour;
        }
    }

    /// Draws the outline of `[x_min, y_min, x_max, y_max]`.
    pub fn draw_box(&mut self, region: [f32; 4], colour: [u8; 3]) {
        let [x0, y0, x1, y1] = region;
        for x in x0.max(0.0) as usize..=x1.max(0.0) as usize {
            self.put(x as f32, y0, colour);
            self.put(x as f32, y1, colour);
        }
        for y in y0.max(0.0) as usize..=y1.max(0.0) as usize {
            self.put(x0, y as f32, colour);
            self.put(x1, y as f32, colour);
        }
    }

    /// The pixels in the window `[x0, x0 + w) x [y0, y0 + h)` (clipped to the frame).
    pub fn window(&self, x0: usize, y0: usize, w: usize, h: usize) -> Vec<[u8; 3]> {
        let (x1, y1) = ((x0 + w).min(self.width), (y0 + h).min(self.height));
        (y0.min(y1)..y1)
            .flat_map(|y| (x0.min(x1)..x1).map(move |x| (x, y)))
            .map(|(x, y)| self.at(x, y))
            .collect()
    }
}

/// A grey-level label map (0 = unlabelled).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LabelMap {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Labels, row-major.
    pub labels: Vec<u8>,
}

impl LabelMap {
    /// Reads an 8-bit grey PNG whose values are labels.
    pub fn read(path: &Path) -> Result<LabelMap> {
        let img = image::open(path)
            .map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?
            .to_luma8();
        let (w, h) = img.dimensions();
        Ok(LabelMap { width: w as usize, height: h as usize, labels: img.into_raw() })
    }

    /// Writes the map as an 8-bit grey PNG (grey value = label).
    pub fn write(&self, path: &Path) -> Result<()> {
        let img = image::GrayImage::from_raw(self.width as u32, self.height as u32, self.labels.clone())
            .ok_or_else(|| Error::Image {
                path: path.to_path_buf(),
                message: "label count does not match the size".into(),
            })?;
        img.save(path).map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })
    }
}

/// Which pixel columns a sample takes (VISION.md T2: fit on even columns, score on odd ones).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Columns {
    /// Columns 0, 2, 4, ...
    Even,
    /// Columns 1, 3, 5, ...
    Odd,
    /// Every column.
    All,
}

impl Columns {
    /// Whether column `x` is one of these.
    pub fn takes(self, x: usize) -> bool {
        match self {
            Columns::Even => x.is_multiple_of(2),
            Columns::Odd => x % 2 == 1,
            Columns::All => true,
        }
    }
}

/// One illumination's tile with its label map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tile {
    /// Illumination name, e.g. `2HAL_DESK_LED-R025`.
    pub name: String,
    /// LED family (`none`, `R`, `RG`, `BG`, ...).
    pub family: String,
    /// LED power, percent.
    pub power: u32,
    /// The image.
    pub frame: Frame,
    /// Its label map (same size).
    pub labels: LabelMap,
}

impl Tile {
    /// The pixels of each of `labels` in the chosen columns, as `(label, pixels)`.
    pub fn samples(&self, labels: &[u8], columns: Columns) -> Vec<(u8, Vec<[u8; 3]>)> {
        let mut out: Vec<(u8, Vec<[u8; 3]>)> = labels.iter().map(|&l| (l, Vec::new())).collect();
        for y in 0..self.frame.height {
            for x in (0..self.frame.width).filter(|&x| columns.takes(x)) {
                let l = self.labels.labels[y * self.labels.width + x];
                if let Some(slot) = out.iter_mut().find(|s| s.0 == l) {
                    slot.1.push(self.frame.at(x, y));
                }
            }
        }
        out
    }

    /// The pixels whose label is not in `exclude`, in the chosen columns (unlabelled ones included).
    pub fn pixels_except(&self, exclude: &[u8], columns: Columns) -> Vec<[u8; 3]> {
        let mut out = Vec::new();
        for y in 0..self.frame.height {
            for x in (0..self.frame.width).filter(|&x| columns.takes(x)) {
                if !exclude.contains(&self.labels.labels[y * self.labels.width + x]) {
                    out.push(self.frame.at(x, y));
                }
            }
        }
        out
    }
}

/// The MLS colour-chart tiles (`illuminations.csv` with `file,illumination,led_family,led_power_percent,
/// desk_lamp,label_map,...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlsDataset {
    /// The folder.
    pub dir: PathBuf,
    /// The tiles, in file order.
    pub tiles: Vec<Tile>,
}

impl MlsDataset {
    /// Reads the dataset in `dir`; errors name the file and line.
    pub fn read(dir: &Path) -> Result<MlsDataset> {
        let csv = dir.join("illuminations.csv");
        let text = std::fs::read_to_string(&csv).map_err(|e| Error::Io { path: csv.clone(), source: e })?;
        let mut lines = text.lines().enumerate();
        let Some((_, header)) = lines.next() else {
            return Err(Error::Data {
                path: csv,
                line: 0,
                message: "empty file; expected a header line".into(),
            });
        };
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        let col = |name: &str| {
            cols.iter().position(|c| *c == name).ok_or_else(|| Error::Data {
                path: csv.clone(),
                line: 1,
                message: format!(
                    "no `{name}` column; expected file,illumination,led_family,led_power_percent,label_map"
                ),
            })
        };
        let (c_file, c_name, c_family, c_power, c_map) = (
            col("file")?,
            col("illumination")?,
            col("led_family")?,
            col("led_power_percent")?,
            col("label_map")?,
        );
        let mut tiles = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            let get = |c: usize| {
                f.get(c).copied().ok_or_else(|| Error::Data {
                    path: csv.clone(),
                    line: i + 1,
                    message: format!("{} fields, expected {}", f.len(), cols.len()),
                })
            };
            let power = get(c_power)?.parse::<u32>().map_err(|_| Error::Data {
                path: csv.clone(),
                line: i + 1,
                message: format!("led_power_percent `{}` is not a whole number", f[c_power]),
            })?;
            let frame = Frame::read(&dir.join(get(c_file)?))?;
            let labels = LabelMap::read(&dir.join(get(c_map)?))?;
            if (labels.width, labels.height) != (frame.width, frame.height) {
                return Err(Error::Data {
                    path: csv.clone(),
                    line: i + 1,
                    message: format!(
                        "label map {}x{} does not match image {}x{}",
                        labels.width, labels.height, frame.width, frame.height
                    ),
                });
            }
            tiles.push(Tile {
                name: get(c_name)?.to_string(),
                family: get(c_family)?.to_string(),
                power,
                frame,
                labels,
            });
        }
        Ok(MlsDataset { dir: dir.to_path_buf(), tiles })
    }

    /// The tile of an illumination, by its full name or its suffix (`R025` finds `2HAL_DESK_LED-R025`).
    pub fn tile(&self, name: &str) -> Option<&Tile> {
        self.tiles.iter().find(|t| t.name == name).or_else(|| {
            self.tiles
                .iter()
                .find(|t| t.name.ends_with(&format!("-{name}")) || t.name.ends_with(&format!("_{name}")))
        })
    }
}
