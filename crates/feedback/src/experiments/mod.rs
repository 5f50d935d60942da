//! Experiments that reproduce the augmented-RL results: Keepaway ([`keepaway`]) and Tetris ([`tetris`])
//! learning curves of every [`Method`] beside the environments' fixed policies. Each returns an
//! [`ExperimentOutput`].

pub mod keepaway;
pub mod tetris;

pub use hri_report::{ExperimentOutput, Progress, Row};

use crate::arl::Method;

/// The methods every experiment compares, in series order.
pub const METHODS: [Method; 6] =
    [Method::ROnly, Method::HOnly, Method::Arl, Method::ArlGamma, Method::TamerRl, Method::PolicyShaping];

/// The paired differences reported per block: `arl_gamma` minus each of these methods, seed by seed.
pub const PAIRED: [(&str, Method); 2] =
    [("arl_gamma_minus_arl", Method::Arl), ("arl_gamma_minus_tamer_rl", Method::TamerRl)];

/// Per-episode records of one learner.
pub(crate) struct Curve<'a> {
    /// Episode lengths.
    pub length: &'a [f64],
    /// `w_h` after each episode.
    pub w_h: &'a [f64],
    /// `w_r` after each episode.
    pub w_r: &'a [f64],
}

/// The mean of block `b` (of `block` episodes) of `v`.
pub(crate) fn block_mean(v: &[f64], b: usize, block: usize) -> f64 {
    v[b * block..(b + 1) * block].iter().sum::<f64>() / block as f64
}

/// Learning-curve rows: for each block of `block` episodes, one row per method (`curves` is method-major,
/// `seeds` learners each), `w_h` and `w_r` of `arl_gamma`, and the fixed baselines drawn flat.
pub(crate) fn curve_rows(
    curves: &[Curve<'_>],
    seeds: usize,
    episodes: usize,
    block: usize,
    baselines: &[(&str, &[f64])],
) -> Vec<Row> {
    let mut rows = Vec::new();
    let block_mean = |v: &[f64], b: usize| block_mean(v, b, block);
    let gamma = METHODS.iter().position(|m| *m == Method::ArlGamma).unwrap_or(0);
    for b in 0..episodes / block {
        let x = ((b + 1) * block) as f64;
        for (m, method) in METHODS.iter().enumerate() {
            let per_seed: Vec<f64> =
                curves[m * seeds..(m + 1) * seeds].iter().map(|c| block_mean(c.length, b)).collect();
            rows.push(Row::of(method.name(), x, &per_seed));
        }
        // Paired by seed (every method trains on the same seeds: pieces or kick-offs, teacher noise): the
        // difference says whether a gap is more than the spread between learners.
        for (name, other) in &PAIRED {
            let o = METHODS.iter().position(|m| m == other).unwrap_or(0);
            let diff: Vec<f64> = (0..seeds)
                .map(|k| {
                    block_mean(curves[gamma * seeds + k].length, b)
                        - block_mean(curves[o * seeds + k].length, b)
                })
                .collect();
            rows.push(Row::of(*name, x, &diff));
        }
        let g = &curves[gamma * seeds..(gamma + 1) * seeds];
        rows.push(Row::of("w_h", x, &g.iter().map(|c| block_mean(c.w_h, b)).collect::<Vec<_>>()));
        rows.push(Row::of("w_r", x, &g.iter().map(|c| block_mean(c.w_r, b)).collect::<Vec<_>>()));
        for (name, sample) in baselines {
            rows.push(Row::of(*name, x, sample));
        }
    }
    rows
}

/// The end-of-training summary and the targets (non-overlapping 95% intervals), checked on `rows`
/// at the last block; `reference` names the strongest fixed baseline.
pub(crate) fn target_notes(rows: &[Row], block: usize, reference: &str) -> Vec<String> {
    let x_end = rows.iter().map(|r| r.x).fold(0.0, f64::max);
    let end = |name: &str| rows.iter().find(|r| r.series == name && r.x == x_end).cloned();
    let mut notes = Vec::new();
    let ends: Option<Vec<Row>> = METHODS.iter().map(|m| end(m.name())).chain([end(reference)]).collect();
    let Some(e) = ends else { return notes };
    let fmt = |r: &Row| format!("{} {:.2} [{:.2}, {:.2}]", r.series, r.mean, r.ci_low, r.ci_high);
    notes.push(format!("last {block} episodes: {}", e.iter().map(fmt).collect::<Vec<_>>().join(", ")));
    let (r, h, a, g, tr, ps) = (&e[0], &e[1], &e[2], &e[3], &e[4], &e[5]);
    let above = |x: &Row, y: &Row| x.ci_low > y.ci_high;
    let best = if g.mean >= a.mean { g } else { a };
    let met = |ok: bool| if ok { "met" } else { "NOT met" };
    // "Match or beat" TAMER+RL: ARL + gamma is not below it, paired by seed (the difference's interval
    // reaches 0 or above); the stricter "mean at least TAMER+RL's" is reported beside it.
    let matches_tamer = end("arl_gamma_minus_tamer_rl").is_some_and(|d| d.ci_high >= 0.0);
    notes.push(format!(
        "targets (non-overlapping 95% intervals at the end): ARL above R only: {}; above H only: {}; gamma credit above none: {}; ARL matches or beats TAMER+RL (paired, not below 0): {} (mean at least TAMER+RL's: {}); at least Policy Shaping: {}",
        met(above(best, r)),
        met(above(best, h)),
        met(above(g, a)),
        met(matches_tamer),
        met(best.mean >= tr.mean),
        met(best.mean >= ps.mean)
    ));
    let paired: Vec<String> = PAIRED
        .iter()
        .filter_map(|(name, _)| end(name))
        .map(|d| {
            let verdict = if d.ci_low > 0.0 {
                "above 0"
            } else if d.ci_high < 0.0 {
                "below 0"
            } else {
                "interval holds 0"
            };
            format!("{} {:.2} [{:.2}, {:.2}] ({verdict})", d.series, d.mean, d.ci_low, d.ci_high)
        })
        .collect();
    if !paired.is_empty() {
        notes.push(format!("paired by seed, last {block} episodes: {}", paired.join(", ")));
    }
    notes
}
