//! `hri vision bench`: each step against its Python reference on the same pixels (recorded by
//! `scripts/vision-reference`), output parity first and then speed, one thread each ([`reference_bench`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::colour::ColourSpace;
use crate::data::Frame;
use crate::error::{Error, Result};
use crate::experiments::tracking::{best_of, orb_parity, pair_parity, read_reference};
use crate::gmm::{Gmm, GmmParams};
use crate::model::LookupTable;
use crate::motion::LkParams;
use crate::orb::OrbParams;
use crate::segment::{SegmentParams, adjusted_rand_index, felzenszwalb};

/// One line of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchRow {
    /// The step (`felzenszwalb`, `lk`, `corners`, `gmm`).
    pub step: String,
    /// The input and parameters.
    pub case: String,
    /// The reference implementation.
    pub reference: String,
    /// What parity is measured by.
    pub metric: String,
    /// Its value.
    pub value: f64,
    /// Our seconds (best of several, one thread).
    pub ours_s: f64,
    /// The reference's seconds.
    pub reference_s: f64,
}

impl BenchRow {
    /// Ours / reference time (below 1: we are faster).
    pub fn ratio(&self) -> f64 {
        self.ours_s / self.reference_s
    }
}

fn read_labels16(path: &Path) -> Result<Vec<u32>> {
    let img =
        image::open(path).map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(img.to_luma16().into_raw().into_iter().map(u32::from).collect())
}

/// Runs every comparison the reference folder has data for.
pub fn reference_bench(dir: &Path) -> Result<Vec<BenchRow>> {
    let reference = read_reference(dir)?;
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| crate::error::param("threads", e.to_string()))?;
    single.install(|| {
        let mut rows = Vec::new();
        for (name, seg) in &reference.felzenszwalb {
            let frame = Frame::read(&dir.join(&seg.image))?;
            let params = SegmentParams { scale: seg.scale, sigma: seg.sigma, min_size: seg.min_size };
            let (ours, t) = best_of(3, || felzenszwalb(&frame, &params));
            let ours = ours?;
            let theirs = read_labels16(&dir.join(&seg.labels))?;
            rows.push(BenchRow {
                step: "felzenszwalb".into(),
                case: format!("{name} ({} vs {} segments)", ours.count, seg.segments),
                reference: "skimage.segmentation.felzenszwalb".into(),
                metric: "adjusted Rand index (target >= 0.9)".into(),
                value: adjusted_rand_index(&ours.labels, &theirs)?,
                ours_s: t,
                reference_s: seg.seconds,
            });
        }
        for (name, pair) in &reference.pairs {
            let p = pair_parity(dir, name, pair, &LkParams::default())?;
            rows.push(BenchRow {
                step: "lk".into(),
                case: format!("{name}, {} points", p.points),
                reference: format!("cv2.calcOpticalFlowPyrLK {}", reference.opencv_version),
                metric: "median end-point difference px (target < 0.1)".into(),
                value: p.median_epe_px,
                ours_s: p.seconds_lk,
                reference_s: p.opencv_seconds_lk,
            });
            rows.push(BenchRow {
                step: "corners".into(),
                case: name.clone(),
                reference: "cv2.goodFeaturesToTrack".into(),
                metric: "OpenCV corners with ours within 1 px".into(),
                value: p.corner_agreement,
                ours_s: p.corner_time_ratio * pair.seconds_good_features,
                reference_s: pair.seconds_good_features,
            });
        }
        for (name, r) in &reference.orb {
            let (p, _) = orb_parity(dir, name, r, &OrbParams::default())?;
            rows.push(BenchRow {
                step: "orb".into(),
                case: format!("{name}, {} keypoints", p.keypoints),
                reference: format!("cv2.ORB_create(500) {}", reference.opencv_version),
                metric: "OpenCV keypoints with ours within 1 px, same level".into(),
                value: p.opencv_found,
                ours_s: p.seconds,
                reference_s: p.opencv_seconds,
            });
        }
        if let Some(g) = &reference.gmm {
            let frame = Frame::read(&dir.join(&g.image))?;
            let pts: Vec<[f64; 3]> =
                frame.pixels.iter().take(g.pixels).map(|p| ColourSpace::Rgb.convert(*p)).collect();
            let train: Vec<[f64; 3]> = pts.iter().step_by(2).copied().collect();
            let test: Vec<[f64; 3]> = pts.iter().skip(1).step_by(2).copied().collect();
            let (fit, t) = best_of(3, || Gmm::fit(&train, &GmmParams { k: g.k, ..GmmParams::default() }));
            let ll = fit?.mean_log_likelihood(&test);
            rows.push(BenchRow {
                step: "gmm".into(),
                case: format!(
                    "k={} full, {} pixels of {} (held-out mean log-likelihood {:.4} vs {:.4})",
                    g.k,
                    train.len(),
                    g.image,
                    ll,
                    g.test_mean_log_likelihood
                ),
                reference: "sklearn.mixture.GaussianMixture".into(),
                metric: "held-out log-likelihood, ours − sklearn's (>= 0: as good)".into(),
                value: ll - g.test_mean_log_likelihood,
                ours_s: t,
                reference_s: g.seconds,
            });
        }
        if let Some(l) = &reference.lut {
            let frame = Frame::read(&dir.join(&l.image))?;
            let table_path = dir.join(&l.table);
            let table =
                std::fs::read(&table_path).map_err(|e| Error::Io { path: table_path.clone(), source: e })?;
            if !(1..=8).contains(&l.bits) || table.len() != 1 << (3 * l.bits) {
                return Err(Error::Data {
                    path: table_path,
                    line: 0,
                    message: format!(
                        "{} bytes for {} bits per channel; run scripts/vision-reference again",
                        table.len(),
                        l.bits
                    ),
                });
            }
            let lut = LookupTable { bits: l.bits, table };
            let rgb: Vec<u8> = frame.pixels.iter().flatten().copied().collect();
            let mut out = Vec::with_capacity(frame.pixels.len());
            let ((), t) = best_of(7, || lut.label_into(&rgb, &mut out));
            let theirs = image::open(dir.join(&l.labels))
                .map_err(|e| Error::Image { path: dir.join(&l.labels), message: e.to_string() })?
                .to_luma8()
                .into_raw();
            let same =
                out.iter().zip(&theirs).filter(|(a, b)| a == b).count() as f64 / theirs.len().max(1) as f64;
            rows.push(BenchRow {
                step: "lut".into(),
                case: format!("{}x{} frame, {} bits per channel", frame.width, frame.height, l.bits),
                reference: "numpy table indexing".into(),
                metric: "pixels labelled as numpy labels them".into(),
                value: if out.len() == theirs.len() { same } else { 0.0 },
                ours_s: t,
                reference_s: l.seconds,
            });
        }
        Ok(rows)
    })
}
