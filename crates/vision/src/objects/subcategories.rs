//! Sub-categories ([`Subcategories`]): a category split by k-means on its images' keypoint layouts when
//! that raises the layout classifier's leave-one-out log-likelihood.

use serde::{Deserialize, Serialize};

use super::ObjectParams;
use super::classifier::Gram;
use super::vocabulary::{Features, kmeans, nearest};

/// The sub-categories of the object models: several per category where splitting a category's training
/// images (k-means on their keypoint layouts) makes its images better told apart from the others
/// (leave-one-out log-likelihood of the keypoint-layout classifier), one elsewhere.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Subcategories {
    /// Per sub-category, its category.
    pub classes: Vec<usize>,
    /// Per sub-category, the centre of its images in the clustering space (square-rooted layout vectors);
    /// new images of a category join its nearest sub-category.
    pub centres: Vec<Vec<f32>>,
    /// Per sub-category, its training images.
    pub images: Vec<usize>,
}

impl Subcategories {
    /// Sub-categories per category.
    pub fn per_class(&self, classes: usize) -> Vec<usize> {
        let mut n = vec![0; classes];
        for &c in &self.classes {
            if c < classes {
                n[c] += 1;
            }
        }
        n
    }

    /// The sub-category of an image of class `class` with features `f` (its category's nearest centre).
    pub(super) fn of(&self, class: usize, f: &Features) -> Option<usize> {
        let p = cluster_point(f);
        self.classes
            .iter()
            .enumerate()
            .filter(|(_, c)| **c == class)
            .min_by(|a, b| sq_dist(&self.centres[a.0], &p).total_cmp(&sq_dist(&self.centres[b.0], &p)))
            .map(|(s, _)| s)
    }
}

/// The component whose vectors sub-categories are found from: the keypoint layout (what is where).
pub(super) const SUBCATEGORY_COMPONENT: usize = 1;

pub(super) fn cluster_point(f: &Features) -> Vec<f32> {
    f.components[SUBCATEGORY_COMPONENT].iter().map(|v| v.max(0.0).sqrt() as f32).collect()
}

pub(super) fn sq_dist(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Per sub-category: its category and its training images.
type Members = Vec<(usize, Vec<usize>)>;

/// Chooses each category's sub-categories greedily, category by category: k = 2..=max clusters of its
/// images, kept when every cluster has `min_subcategory_images` images and the keypoint-layout
/// classifier's leave-one-out log-likelihood rises. Returns them with every image's sub-category, and the
/// keypoint-layout kernel system when it was built (its classifier reuses it).
pub(super) fn choose_subcategories(
    features: &[Features],
    y: &[usize],
    classes: usize,
    params: &ObjectParams,
) -> (Subcategories, Vec<usize>, Option<Gram>) {
    let points: Vec<Vec<f32>> = features.iter().map(cluster_point).collect();
    let mean_of = |idx: &[usize]| -> Vec<f32> {
        let dim = points.first().map_or(0, Vec::len);
        let mut m = vec![0.0f32; dim];
        for &i in idx {
            for (a, b) in m.iter_mut().zip(&points[i]) {
                *a += b;
            }
        }
        m.iter().map(|v| v / idx.len().max(1) as f32).collect()
    };
    // Start: one sub-category per category.
    let mut members: Members =
        (0..classes).map(|c| (c, (0..y.len()).filter(|&i| y[i] == c).collect())).collect();
    let labels_of = |members: &[(usize, Vec<usize>)]| -> (Vec<usize>, Vec<usize>) {
        let mut sub = vec![0; y.len()];
        for (s, (_, idx)) in members.iter().enumerate() {
            for &i in idx {
                sub[i] = s;
            }
        }
        (sub, members.iter().map(|m| m.0).collect())
    };
    let mut layout_gram = None;
    if params.max_subcategories > 1 {
        let x: Vec<Vec<f64>> = features.iter().map(|f| f.components[SUBCATEGORY_COMPONENT].clone()).collect();
        let gram = Gram::new(&x, &params.ridges);
        let score = |members: &[(usize, Vec<usize>)]| {
            let (sub, groups) = labels_of(members);
            gram.solve(&sub, &groups, classes).map_or(f64::NEG_INFINITY, |s| s.log_likelihood)
        };
        let mut current = score(&members);
        for c in 0..classes {
            let Some(at) = members.iter().position(|m| m.0 == c) else { continue };
            let idx = members[at].1.clone();
            let mut best: Option<(f64, Members)> = None;
            for k in 2..=params.max_subcategories {
                if idx.len() < k * params.min_subcategory_images {
                    break;
                }
                let pts: Vec<Vec<f32>> = idx.iter().map(|&i| points[i].clone()).collect();
                let centres = kmeans(&pts, k, params.kmeans_iterations, params.seed + 100 + c as u64);
                let mut split: Vec<Vec<usize>> = vec![Vec::new(); k];
                for (&i, p) in idx.iter().zip(&pts) {
                    split[nearest(&centres, p)].push(i);
                }
                if split.iter().any(|s| s.len() < params.min_subcategory_images) {
                    continue;
                }
                let mut trial = members.clone();
                trial[at].1 = split[0].clone();
                trial.extend(split.into_iter().skip(1).map(|s| (c, s)));
                let sc = score(&trial);
                if sc > current + params.min_subcategory_gain && best.as_ref().is_none_or(|b| sc > b.0) {
                    best = Some((sc, trial));
                }
            }
            if let Some((sc, trial)) = best {
                current = sc;
                members = trial;
            }
        }
        // Sub-categories of one category side by side.
        members.sort_by_key(|m| m.0);
        layout_gram = Some(gram);
    }
    let (sub, _) = labels_of(&members);
    let subs = Subcategories {
        classes: members.iter().map(|m| m.0).collect(),
        centres: members.iter().map(|m| mean_of(&m.1)).collect(),
        images: members.iter().map(|m| m.1.len()).collect(),
    };
    (subs, sub, layout_gram)
}
