//! Adapting colour models to a new light by matching regions: the objects whose models are wanted are
//! found again in the new frame as regions, one region per object, and each object's model is refitted on
//! its region's pixels.
//!
//! Why: a colour map fitted to the known objects (grey patches, a wall, a table) cannot carry saturated
//! colours across a strong change of light. On the MLS tiles even the best linear map, fitted with every
//! label (an oracle), relabels the colour patches at 0.40-0.76 under the coloured LEDs, while models refitted
//! on the right pixels of the new frame reach 0.79-1.00. So [`adapt_by_matching`] uses the map only to
//! predict where each object's colour has gone, and finds the pixels themselves in the new frame:
//!
//! 1. The frame is cut into graph-based segments ([`felzenszwalb`]). A segment is a candidate when it
//!    overlaps the known objects little, is compact (fills half its bounding box or more), has about the
//!    size an object should have (the stored object's pixel count, scaled by how the known objects' sizes
//!    changed), and its mean colour is not one of the known objects' (Mahalanobis distance to each known
//!    object's Gaussian in the new light).
//! 2. Per-channel gains are fitted to the known objects; each target's predicted colour is its stored mean
//!    colour under the gains.
//! 3. Targets are assigned to distinct candidates by minimum total cost (Kuhn-Munkres): the squared
//!    chromaticity distance between prediction and candidate, with the brightness term weighted by
//!    [`MatchParams::brightness_weight`] (brightness suffers most from shading and clipping).
//! 4. The gains are refitted on the known objects and the matched regions, and 3-4 repeat until the
//!    assignment no longer changes.
//! 5. Each target's model is fitted on its region's pixels; a target with no region keeps its model
//!    carried by the gains.
//!
//! No label of a target is used: only the known objects' regions, the stored models and the new frame.

use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;
use serde::{Deserialize, Serialize};

use crate::colour::ColourSpace;
use crate::data::Frame;
use crate::error::{Result, param};
use crate::gmm::{Gaussian, Gmm, GmmParams};
use crate::illumination::{ColourMap, Illumination, mean_of};
use crate::model::{LabelModels, MIN_PIXELS, ModelKind, Selection};
use crate::segment::{SegmentParams, felzenszwalb};

/// Parameters of [`adapt_by_matching`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchParams {
    /// The segmentation that proposes regions.
    pub segment: SegmentParams,
    /// A candidate has at least this fraction of an object's expected pixel count...
    pub min_area: f64,
    /// ... and at most this multiple of it.
    pub max_area: f64,
    /// A segment with more than this fraction of its pixels on known objects is not a candidate.
    pub max_known_overlap: f64,
    /// A candidate fills at least this fraction of its bounding box: objects are compact, the thin strips
    /// between them (borders, gaps, edges) are not.
    pub min_fill: f64,
    /// A segment whose mean colour is within this squared Mahalanobis distance of a known object's colour
    /// in the new light is taken for part of that object (wall, table, ...), not a candidate.
    pub known_mahalanobis2: f64,
    /// Weight of the squared brightness difference against the chromaticity ones in the matching cost.
    pub brightness_weight: f64,
    /// Assign-and-refit rounds at most.
    pub iterations: usize,
    /// The model kind fitted to each matched region.
    pub kind: ModelKind,
}

impl Default for MatchParams {
    fn default() -> Self {
        MatchParams {
            segment: SegmentParams { scale: 20.0, sigma: 0.5, min_size: 8 },
            min_area: 0.7,
            max_area: 4.0,
            max_known_overlap: 0.2,
            min_fill: 0.5,
            known_mahalanobis2: 25.0,
            brightness_weight: 0.5,
            iterations: 5,
            kind: ModelKind::Gmm { k: 1 },
        }
    }
}

impl MatchParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(self.segment.scale > 0.0 && self.segment.scale.is_finite()) {
            return Err(param("segment.scale", format!("{} must be positive", self.segment.scale)));
        }
        if !(self.segment.sigma >= 0.0 && self.segment.sigma.is_finite()) {
            return Err(param("segment.sigma", format!("{} must be 0 or more", self.segment.sigma)));
        }
        if !(self.min_area > 0.0 && self.min_area.is_finite()) {
            return Err(param("min_area", format!("{} must be positive", self.min_area)));
        }
        if !(self.max_area >= self.min_area && self.max_area.is_finite()) {
            return Err(param(
                "max_area",
                format!("{} must be at least min_area {}", self.max_area, self.min_area),
            ));
        }
        if !(0.0..=1.0).contains(&self.min_fill) {
            return Err(param("min_fill", format!("{} must be in [0, 1]", self.min_fill)));
        }
        if !(0.0..=1.0).contains(&self.max_known_overlap) {
            return Err(param("max_known_overlap", format!("{} must be in [0, 1]", self.max_known_overlap)));
        }
        if self.known_mahalanobis2.is_nan() || self.known_mahalanobis2 < 0.0 {
            return Err(param(
                "known_mahalanobis2",
                format!("{} must be 0 or more", self.known_mahalanobis2),
            ));
        }
        if !(self.brightness_weight >= 0.0 && self.brightness_weight.is_finite()) {
            return Err(param("brightness_weight", format!("{} must be 0 or more", self.brightness_weight)));
        }
        if self.iterations == 0 {
            return Err(param("iterations", "at least one assignment round is needed"));
        }
        Ok(())
    }
}

/// A region of the new frame that may be one of the target objects.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateRegion {
    /// Its segment's number in the segmentation.
    pub segment: u32,
    /// Its usable pixels' indices in the frame (row-major).
    pub indices: Vec<usize>,
    /// Those pixels (sRGB).
    pub pixels: Vec<[u8; 3]>,
    /// Its mean chromaticity `(r, g, brightness)`.
    pub chromaticity: [f64; 3],
}

/// How the matching went (the side struct of [`RegionMatch`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchDiagnostics {
    /// Segments in the frame.
    pub segments: usize,
    /// The candidate regions.
    pub candidates: Vec<CandidateRegion>,
    /// Assign-and-refit rounds run.
    pub rounds: usize,
    /// Whether the assignment stopped changing within [`MatchParams::iterations`] rounds.
    pub converged: bool,
    /// The final per-channel gains.
    pub gains: [f64; 3],
    /// An object's expected pixel count in the new frame.
    pub expected_pixels: f64,
}

/// What [`adapt_by_matching`] found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionMatch {
    /// The targets' models in the new light.
    pub models: LabelModels,
    /// Per target: the index in `diagnostics.candidates` of its region, or `None` when it kept the model
    /// carried by the gains.
    pub assignment: Vec<(u8, Option<usize>)>,
    /// How it went.
    pub diagnostics: MatchDiagnostics,
}

/// The objects the robot still recognises in a new frame, as pixel indices into the frame.
#[derive(Clone, Debug, PartialEq)]
pub struct KnownRegions<'a> {
    /// `(label, pixel indices)`: each label must be in the stored light's samples.
    pub objects: &'a [(u8, Vec<usize>)],
    /// Which pixels may be used to fit and match (`None`: all). T2 holds out the odd columns for scoring.
    pub usable: Option<&'a [bool]>,
}

/// Carries `stored`'s models of `targets` to the light of `frame` by finding the targets again as regions of
/// the frame (module docs). `known` are the objects still recognised; `space` is the models' colour space.
pub fn adapt_by_matching(
    stored: &Illumination,
    frame: &Frame,
    known: &KnownRegions<'_>,
    targets: &[u8],
    space: ColourSpace,
    params: &MatchParams,
) -> Result<RegionMatch> {
    params.check()?;
    let n = frame.width * frame.height;
    if frame.pixels.len() != n || n == 0 {
        return Err(param(
            "frame",
            format!("{} pixels for a {}x{} frame", frame.pixels.len(), frame.width, frame.height),
        ));
    }
    if let Some(u) = known.usable
        && u.len() != n
    {
        return Err(param("known.usable", format!("{} flags for {n} pixels", u.len())));
    }
    let usable = |i: usize| known.usable.is_none_or(|u| u[i]);
    let stored_of = |l: u8| stored.samples.iter().find(|s| s.0 == l).map(|s| &s.1);

    // The known objects in the new light, beside their stored pixels.
    let mut on_known = vec![false; n];
    let mut old_known: Vec<Vec<[u8; 3]>> = Vec::new();
    let mut new_known: Vec<Vec<[u8; 3]>> = Vec::new();
    let mut area_ratios = Vec::new();
    let mut known_gaussians = Vec::new();
    for (label, pixels) in known.objects {
        let old = stored_of(*label).ok_or_else(|| {
            param("known", format!("known object {label} has no stored pixels under {}", stored.name))
        })?;
        for &i in pixels {
            if i >= n {
                return Err(param(
                    "known",
                    format!("object {label}: pixel {i} is outside the {n}-pixel frame"),
                ));
            }
            on_known[i] = true;
        }
        let seen: Vec<[u8; 3]> = pixels.iter().filter(|&&i| usable(i)).map(|&i| frame.pixels[i]).collect();
        if seen.is_empty() || old.is_empty() {
            continue;
        }
        area_ratios.push(seen.len() as f64 / old.len() as f64);
        let pts: Vec<[f64; 3]> = seen.iter().map(|p| ColourSpace::Chromaticity.convert(*p)).collect();
        if pts.len() >= MIN_PIXELS
            && let Ok(g) = Gmm::fit(&pts, &GmmParams::default())
        {
            known_gaussians.push(g.components[0].clone());
        }
        old_known.push(old.clone());
        new_known.push(seen);
    }
    if old_known.len() < 2 {
        return Err(param("known", "at least two known objects must be seen in the new frame to adapt"));
    }
    let target_pixels: Vec<(u8, &Vec<[u8; 3]>)> = targets
        .iter()
        .map(|&l| {
            stored_of(l)
                .map(|s| (l, s))
                .ok_or_else(|| param("targets", format!("label {l} has no stored pixels")))
        })
        .collect::<Result<_>>()?;
    area_ratios.sort_by(f64::total_cmp);
    let ratio = area_ratios[area_ratios.len() / 2];
    let expected_pixels = ratio * target_pixels.iter().map(|(_, p)| p.len() as f64).sum::<f64>()
        / target_pixels.len().max(1) as f64;

    // 1. Candidate regions.
    let seg = felzenszwalb(frame, &params.segment)?;
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); seg.count];
    for (i, &s) in seg.labels.iter().enumerate() {
        members[s as usize].push(i);
    }
    let candidates: Vec<CandidateRegion> = members
        .iter()
        .enumerate()
        .filter_map(|(s, idx)| {
            let overlap = idx.iter().filter(|&&i| on_known[i]).count() as f64 / idx.len().max(1) as f64;
            if idx.is_empty() || overlap > params.max_known_overlap {
                return None;
            }
            let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
            for &i in idx {
                let (x, y) = (i % frame.width, i / frame.width);
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
            if (idx.len() as f64) < params.min_fill * ((x1 - x0 + 1) * (y1 - y0 + 1)) as f64 {
                return None;
            }
            let indices: Vec<usize> = idx.iter().copied().filter(|&i| usable(i) && !on_known[i]).collect();
            let pixels: Vec<[u8; 3]> = indices.iter().map(|&i| frame.pixels[i]).collect();
            let size = pixels.len() as f64;
            if size < params.min_area * expected_pixels
                || size > params.max_area * expected_pixels
                || pixels.is_empty()
            {
                return None;
            }
            let chromaticity = mean_chromaticity(&pixels);
            if known_gaussians
                .iter()
                .any(|g: &Gaussian| g.mahalanobis2(&chromaticity) < params.known_mahalanobis2)
            {
                return None;
            }
            Some(CandidateRegion { segment: s as u32, indices, pixels, chromaticity })
        })
        .collect();

    // 2-4. Assign, refit the gains, repeat.
    let stored_means: Vec<[f64; 3]> =
        target_pixels.iter().map(|(_, p)| mean_of(p, |c| f64::from(c) / 255.0)).collect();
    let mut gains = ColourMap::fit_gains(&old_known, &new_known);
    let mut assignment: Vec<Option<usize>> = vec![None; targets.len()];
    let mut rounds = 0;
    let mut converged = false;
    while rounds < params.iterations {
        rounds += 1;
        let predicted: Vec<[f64; 3]> = stored_means
            .iter()
            .map(|m| {
                let px = [0, 1, 2].map(|c| (m[c] * gains[c] * 255.0).round().clamp(0.0, 255.0) as u8);
                ColourSpace::Chromaticity.convert(px)
            })
            .collect();
        let next = assign(&predicted, &candidates, params.brightness_weight);
        if next == assignment {
            converged = true;
            break;
        }
        assignment = next;
        let (mut old, mut new) = (old_known.clone(), new_known.clone());
        for (t, a) in assignment.iter().enumerate() {
            if let Some(c) = a {
                old.push(target_pixels[t].1.clone());
                new.push(candidates[*c].pixels.clone());
            }
        }
        gains = ColourMap::fit_gains(&old, &new);
    }

    // 5. Each target's model from its region (or carried by the gains).
    let carried = ColourMap::Gain(gains);
    let samples: Vec<(u8, Vec<[u8; 3]>)> = target_pixels
        .iter()
        .zip(&assignment)
        .map(|((l, old), a)| match a {
            Some(c) if candidates[*c].pixels.len() >= MIN_PIXELS => (*l, candidates[*c].pixels.clone()),
            _ => (*l, old.iter().map(|p| carried.apply(*p)).collect()),
        })
        .collect();
    let models = LabelModels::fit(space, &samples, &Selection::Fixed(params.kind))?;
    Ok(RegionMatch {
        models,
        assignment: targets.iter().copied().zip(assignment).collect(),
        diagnostics: MatchDiagnostics {
            segments: seg.count,
            candidates,
            rounds,
            converged,
            gains,
            expected_pixels,
        },
    })
}

fn mean_chromaticity(pixels: &[[u8; 3]]) -> [f64; 3] {
    let mut m = [0.0; 3];
    for p in pixels {
        let c = ColourSpace::Chromaticity.convert(*p);
        for k in 0..3 {
            m[k] += c[k];
        }
    }
    m.map(|v| v / pixels.len().max(1) as f64)
}

/// Assigns each prediction a distinct candidate by minimum total cost (Kuhn-Munkres); with fewer
/// candidates than predictions, the predictions left over get `None`.
fn assign(
    predicted: &[[f64; 3]],
    candidates: &[CandidateRegion],
    brightness_weight: f64,
) -> Vec<Option<usize>> {
    let (p, c) = (predicted.len(), candidates.len());
    if p == 0 || c == 0 {
        return vec![None; p];
    }
    // Kuhn-Munkres wants integer weights (f64 is not `Ord`): micro-units of squared distance are far
    // finer than any difference that matters here.
    let cost = |t: usize, k: usize| -> i64 {
        let (a, b) = (predicted[t], candidates[k].chromaticity);
        let d = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + brightness_weight * (a[2] - b[2]).powi(2);
        (d * 1e9).round() as i64
    };
    let mut out = vec![None; p];
    if p <= c {
        let Ok(m) = Matrix::from_vec(p, c, (0..p * c).map(|i| cost(i / c, i % c)).collect()) else {
            return out;
        };
        let (_, cols) = kuhn_munkres_min(&m);
        for (t, k) in cols.into_iter().enumerate() {
            out[t] = Some(k);
        }
    } else {
        let Ok(m) = Matrix::from_vec(c, p, (0..c * p).map(|i| cost(i % p, i / p)).collect()) else {
            return out;
        };
        let (_, rows) = kuhn_munkres_min(&m);
        for (k, t) in rows.into_iter().enumerate() {
            out[t] = Some(k);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region(c: [f64; 3]) -> CandidateRegion {
        CandidateRegion { segment: 0, indices: Vec::new(), pixels: Vec::new(), chromaticity: c }
    }

    #[test]
    fn assignment_is_one_to_one_at_least_total_cost() {
        // Greedy nearest would give both predictions candidate 0; the optimum gives 1 and 0.
        let pred = [[0.50, 0.30, 0.3], [0.52, 0.30, 0.3]];
        let cands = [region([0.51, 0.30, 0.3]), region([0.40, 0.30, 0.3])];
        assert_eq!(assign(&pred, &cands, 1.0), vec![Some(1), Some(0)]);
        // Fewer candidates than predictions: one is left without a region.
        let one = assign(&pred, &cands[..1], 1.0);
        assert_eq!(one.iter().filter(|a| a.is_some()).count(), 1);
        assert_eq!(assign(&pred, &[], 1.0), vec![None, None]);
    }

    #[test]
    fn params_name_the_bad_field() {
        let bad = MatchParams { max_area: 0.1, ..MatchParams::default() };
        assert!(bad.check().unwrap_err().to_string().contains("max_area"));
        let bad = MatchParams { iterations: 0, ..MatchParams::default() };
        assert!(bad.check().unwrap_err().to_string().contains("iterations"));
        MatchParams::default().check().unwrap();
    }
}
