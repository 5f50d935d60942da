//! The learned vocabularies ([`Vocabulary`]: k-means over descriptors and segment colours, coarse keypoint
//! words) that encode an image's raw features into one vector per component ([`Features`]).

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::features::RawFeatures;
use super::{COARSE_WORDS, ObjectParams};

pub(super) fn kmeans(points: &[Vec<f32>], k: usize, iterations: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let dim = points.first().map_or(0, Vec::len);
    let mut centres: Vec<Vec<f32>> =
        (0..k).map(|_| points[rng.random_range(0..points.len())].clone()).collect();
    for _ in 0..iterations {
        let assign: Vec<usize> = points.par_iter().map(|p| nearest(&centres, p)).collect();
        let mut sums = vec![vec![0.0f32; dim]; k];
        let mut counts = vec![0usize; k];
        for (p, &a) in points.iter().zip(&assign) {
            counts[a] += 1;
            for (s, v) in sums[a].iter_mut().zip(p) {
                *s += v;
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                centres[c] = sums[c].iter().map(|s| s / counts[c] as f32).collect();
            } else {
                centres[c] = points[rng.random_range(0..points.len())].clone();
            }
        }
    }
    centres
}

pub(super) fn nearest(centres: &[Vec<f32>], p: &[f32]) -> usize {
    let mut best = (0, f32::INFINITY);
    for (i, c) in centres.iter().enumerate() {
        let d: f32 = c.iter().zip(p).map(|(a, b)| (a - b) * (a - b)).sum();
        if d < best.1 {
            best = (i, d);
        }
    }
    best.0
}

/// An image's vector for each component.
#[derive(Clone, Debug)]
pub struct Features {
    /// One non-negative vector per component, in [`super::COMPONENTS`] order.
    pub components: Vec<Vec<f64>>,
}

/// The vocabularies learned from the training images.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vocabulary {
    pub(super) keypoints: Vec<Vec<f32>>,
    pub(super) segments: Vec<Vec<f32>>,
    /// Each keypoint word's coarse word (k-means of the word centres), for the connection statistics.
    #[serde(default)]
    pub(super) coarse: Vec<usize>,
}

impl Vocabulary {
    /// Learns both vocabularies by k-means on descriptors and segment colours sampled from `raw`.
    pub fn learn(raw: &[RawFeatures], params: &ObjectParams) -> Vocabulary {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        let mut sample = Vec::new();
        let mut segs = Vec::new();
        for r in raw {
            for _ in 0..params.samples_per_image.min(r.descriptors.len()) {
                sample.push(r.descriptors[rng.random_range(0..r.descriptors.len())].0.clone());
            }
            segs.extend(r.segments.iter().map(|(m, _)| m.iter().map(|v| *v as f32).collect::<Vec<f32>>()));
        }
        let keypoints = kmeans(&sample, params.words, params.kmeans_iterations, params.seed);
        let coarse_centres = kmeans(
            &keypoints,
            COARSE_WORDS.min(keypoints.len().max(1)),
            params.kmeans_iterations,
            params.seed + 2,
        );
        let coarse = keypoints.iter().map(|w| nearest(&coarse_centres, w)).collect();
        Vocabulary {
            keypoints,
            segments: kmeans(&segs, params.segment_words, params.kmeans_iterations, params.seed + 1),
            coarse,
        }
    }

    /// The component vectors of one image.
    pub fn encode(&self, r: &RawFeatures) -> Features {
        let k = self.keypoints.len();
        let mut bow = vec![0.0f64; k];
        let mut layout = vec![0.0f64; 4 * k];
        let mut words = Vec::with_capacity(r.descriptors.len());
        for (d, pos) in &r.descriptors {
            let word = nearest(&self.keypoints, d);
            words.push(word);
            bow[word] += 1.0;
            let quad = usize::from(pos[0] >= 0.5) + 2 * usize::from(pos[1] >= 0.5);
            layout[quad * k + word] += 1.0;
        }
        // Connection potentials: how often two coarse words sit side by side on the sampling grid.
        let pair = |a: usize, b: usize| {
            let (lo, hi) = (a.min(b), a.max(b));
            hi * (hi + 1) / 2 + lo
        };
        let mut connections = vec![0.0f64; COARSE_WORDS * (COARSE_WORDS + 1) / 2];
        let at: std::collections::HashMap<[u32; 2], usize> =
            r.grid.iter().zip(&words).map(|(g, w)| (*g, *w)).collect();
        let coarse = |w: usize| self.coarse.get(w).copied().unwrap_or(0).min(COARSE_WORDS - 1);
        for (g, &w) in r.grid.iter().zip(&words) {
            for n in [[g[0] + 1, g[1]], [g[0], g[1] + 1]] {
                if let Some(&v) = at.get(&n) {
                    connections[pair(coarse(w), coarse(v))] += 1.0;
                }
            }
        }
        let norm = |v: &mut Vec<f64>| {
            let s: f64 = v.iter().sum();
            if s > 0.0 {
                v.iter_mut().for_each(|x| *x /= s);
            }
        };
        norm(&mut bow);
        norm(&mut layout);
        let t = self.segments.len();
        let mut segs = vec![0.0f64; t];
        // Part-based: each segment's type at its place (3x3 grid of its centre), weighted by √size.
        let mut parts = vec![0.0f64; 9 * t];
        let types: Vec<usize> = r
            .segments
            .iter()
            .map(|(m, _)| nearest(&self.segments, &m.iter().map(|v| *v as f32).collect::<Vec<f32>>()))
            .collect();
        for (i, ((_, size), &ty)) in r.segments.iter().zip(&types).enumerate() {
            segs[ty] += size.sqrt();
            if let Some(c) = r.segment_centres.get(i) {
                let cell = ((c[0] * 3.0) as usize).min(2) + 3 * ((c[1] * 3.0) as usize).min(2);
                parts[cell * t + ty] += size.sqrt();
            }
        }
        // Neighbourhood relations: the pairwise statistics of an MRF over segment types (adjacent types,
        // weighted by their shared boundary).
        let mut neighbours = vec![0.0f64; t * (t + 1) / 2];
        for &(a, b, share) in &r.segment_adjacency {
            if let (Some(&ta), Some(&tb)) = (types.get(a), types.get(b)) {
                let (lo, hi) = (ta.min(tb), ta.max(tb));
                neighbours[hi * (hi + 1) / 2 + lo] += share;
            }
        }
        norm(&mut segs);
        norm(&mut connections);
        norm(&mut neighbours);
        norm(&mut parts);
        Features {
            components: vec![
                bow,
                layout,
                r.hsv.clone(),
                r.colour_stats.clone(),
                segs,
                connections,
                neighbours,
                parts,
            ],
        }
    }
}
