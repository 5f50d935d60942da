//! Grey images with `f32` samples, as the corner detector, the tracker and ORB read them: OpenCV's
//! conversion from sRGB, bilinear sampling, and OpenCV's default reflect-101 border.

use crate::data::Frame;
use crate::error::Result;

/// A grey image with `f32` samples (0..=255).
#[derive(Clone, Debug, PartialEq)]
pub struct Grey {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Samples, row-major.
    pub data: Vec<f32>,
}

/// Reflect-101 index (`gfedcb|abcdefgh|gfedcba`), as OpenCV's default border.
pub(crate) fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let mut i = i;
    while i < 0 || i >= n {
        i = if i < 0 { -i } else { 2 * n - 2 - i };
    }
    i as usize
}

impl Grey {
    /// The grey image of an sRGB frame with OpenCV's weights (`0.299 R + 0.587 G + 0.114 B`, rounded).
    pub fn from_frame(f: &Frame) -> Grey {
        let data = f
            .pixels
            .iter()
            .map(|p| (0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2])).round())
            .collect();
        Grey { width: f.width, height: f.height, data }
    }

    /// Reads an image file as grey (an RGB file through [`Grey::from_frame`], a grey one as it is).
    pub fn read(path: &std::path::Path) -> Result<Grey> {
        let img = image::open(path)
            .map_err(|e| crate::error::Error::Image { path: path.to_path_buf(), message: e.to_string() })?;
        if img.color().has_color() {
            Ok(Grey::from_frame(&Frame::read(path)?))
        } else {
            let g = img.to_luma8();
            let (w, h) = g.dimensions();
            Ok(Grey {
                width: w as usize,
                height: h as usize,
                data: g.into_raw().into_iter().map(f32::from).collect(),
            })
        }
    }

    #[inline]
    pub(crate) fn at(&self, x: isize, y: isize) -> f32 {
        self.data[reflect(y, self.height) * self.width + reflect(x, self.width)]
    }

    /// Bilinear sample at `(x, y)` (reflect-101 outside).
    #[inline]
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        let (x0, y0) = (x.floor(), y.floor());
        let (ax, ay) = (x - x0, y - y0);
        let (xi, yi) = (x0 as isize, y0 as isize);
        let a = self.at(xi, yi);
        let b = self.at(xi + 1, yi);
        let c = self.at(xi, yi + 1);
        let d = self.at(xi + 1, yi + 1);
        (1.0 - ay) * ((1.0 - ax) * a + ax * b) + ay * ((1.0 - ax) * c + ax * d)
    }
}
