//! Colour spaces: sRGB, HSV, CIE Lab (D65) and normalised chromaticity with brightness.
//!
//! Every space maps an 8-bit sRGB pixel to three `f64` coordinates of comparable ranges (all within about
//! [0, 1] except Lab's a*/b*, which are divided by 100), so that one set of model parameters serves any space.

use serde::{Deserialize, Serialize};

/// A colour space for the models.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColourSpace {
    /// sRGB scaled to [0, 1].
    Rgb,
    /// Hue (turns, [0, 1)), saturation, value.
    Hsv,
    /// CIE L*a*b* under D65, L*/100, a*/100, b*/100.
    Lab,
    /// `r = R / (R + G + B)`, `g = G / (R + G + B)`, brightness `(R + G + B) / 765`: the chromaticity pair
    /// is unchanged when the light only gets brighter or dimmer.
    #[default]
    Chromaticity,
}

impl ColourSpace {
    /// All spaces.
    pub const ALL: [ColourSpace; 4] =
        [ColourSpace::Rgb, ColourSpace::Hsv, ColourSpace::Lab, ColourSpace::Chromaticity];

    /// The space's coordinates of an sRGB pixel.
    pub fn convert(self, rgb: [u8; 3]) -> [f64; 3] {
        match self {
            ColourSpace::Rgb => rgb.map(|c| f64::from(c) / 255.0),
            ColourSpace::Hsv => hsv(rgb),
            ColourSpace::Lab => lab(rgb),
            ColourSpace::Chromaticity => chromaticity(rgb),
        }
    }

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ColourSpace::Rgb => "rgb",
            ColourSpace::Hsv => "hsv",
            ColourSpace::Lab => "lab",
            ColourSpace::Chromaticity => "chromaticity",
        }
    }
}

fn chromaticity(rgb: [u8; 3]) -> [f64; 3] {
    let [r, g, b] = rgb.map(f64::from);
    let sum = r + g + b;
    if sum <= 0.0 { [1.0 / 3.0, 1.0 / 3.0, 0.0] } else { [r / sum, g / sum, sum / 765.0] }
}

fn hsv(rgb: [u8; 3]) -> [f64; 3] {
    let [r, g, b] = rgb.map(|c| f64::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = max - min;
    let h = if delta <= 0.0 {
        0.0
    } else if max == r {
        ((g - b) / delta).rem_euclid(6.0) / 6.0
    } else if max == g {
        ((b - r) / delta + 2.0) / 6.0
    } else {
        ((r - g) / delta + 4.0) / 6.0
    };
    let s = if max <= 0.0 { 0.0 } else { delta / max };
    [h, s, max]
}

/// sRGB component (0..=1) to linear light.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// Linear light (0..=1) to an sRGB component.
pub fn linear_to_srgb(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

fn lab(rgb: [u8; 3]) -> [f64; 3] {
    let [r, g, b] = rgb.map(|c| srgb_to_linear(f64::from(c) / 255.0));
    // sRGB (D65) to XYZ, normalised by the D65 white.
    let x = (0.412_456_4 * r + 0.357_576_1 * g + 0.180_437_5 * b) / 0.950_47;
    let y = 0.212_672_9 * r + 0.715_152_2 * g + 0.072_175_0 * b;
    let z = (0.019_333_9 * r + 0.119_192_0 * g + 0.950_304_1 * b) / 1.088_83;
    let f = |t: f64| {
        const E: f64 = 216.0 / 24_389.0;
        const K: f64 = 24_389.0 / 27.0;
        if t > E { t.cbrt() } else { (K * t + 16.0) / 116.0 }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [(116.0 * fy - 16.0) / 100.0, 5.0 * (fx - fy), 2.0 * (fy - fz)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let white = ColourSpace::Lab.convert([255, 255, 255]);
        assert!((white[0] - 1.0).abs() < 1e-3 && white[1].abs() < 1e-3 && white[2].abs() < 1e-3);
        // sRGB red is L* 53.24, a* 80.09, b* 67.20.
        let red = ColourSpace::Lab.convert([255, 0, 0]);
        assert!(
            (red[0] - 0.5324).abs() < 1e-3
                && (red[1] - 0.8009).abs() < 2e-3
                && (red[2] - 0.6720).abs() < 2e-3
        );
        assert_eq!(ColourSpace::Hsv.convert([0, 255, 0]), [1.0 / 3.0, 1.0, 1.0]);
        let c = ColourSpace::Chromaticity.convert([100, 50, 50]);
        assert!((c[0] - 0.5).abs() < 1e-12 && (c[1] - 0.25).abs() < 1e-12);
        assert_eq!(ColourSpace::Chromaticity.convert([0, 0, 0]), [1.0 / 3.0, 1.0 / 3.0, 0.0]);
        for v in 0..=255u8 {
            let x = f64::from(v) / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(x)) - x).abs() < 1e-9);
        }
    }
}
