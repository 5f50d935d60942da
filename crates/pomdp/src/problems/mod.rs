//! Benchmark problems as typed generative models, each able to write itself as an explicit [`Pomdp`](crate::Pomdp):
//! [`RockSample`] (ZMDP's and DESPOT's instances), [`Tag`] and [`LaserTag`]; [`BuiltIn`] names them as the
//! CLI does (`rocksample:11,11`, `tag`, `laser-tag`).

pub mod rock_sample;
pub mod tag;

pub use rock_sample::{MAX_ROLLOUT_ROCKS, RockKnowledge, RockRollout, RockSample, RockState, Rules, Sensor};
pub use tag::{ChaseRollout, Floor, LaserTag, Tag, TagState};

use crate::error::{Error, Result};

/// A built-in problem by name: `rocksample:N,K` ((7,8), (11,11), (15,15): [`RockSample::despot`]), `tag`,
/// `laser-tag`.
#[derive(Clone, Debug, PartialEq)]
pub enum BuiltIn {
    /// RockSample under DESPOT's rules.
    RockSample(RockSample),
    /// Tag on the standard floor.
    Tag(Tag),
    /// LaserTag on our fixed room.
    LaserTag(Box<LaserTag>),
}

impl BuiltIn {
    /// The names [`BuiltIn::parse`] takes.
    pub const NAMES: &'static str = "rocksample:7,8, rocksample:11,11, rocksample:15,15, tag, laser-tag";

    /// The problem `spec` names, `None` when it names none (a file path, say); an error when it names one
    /// wrongly (`rocksample:9,9`).
    pub fn parse(spec: &str) -> Option<Result<BuiltIn>> {
        let spec = spec.trim();
        if let Some(size) = spec.strip_prefix("rocksample:") {
            let nk: Vec<Option<usize>> = size.split(',').map(|v| v.trim().parse().ok()).collect();
            return Some(match nk.as_slice() {
                [Some(n), Some(k)] => RockSample::despot(*n, *k).map(BuiltIn::RockSample).ok_or_else(|| {
                    Error::param(
                        "rocksample",
                        format!("no instance ({n},{k}): built in are (7,8), (11,11) and (15,15)"),
                    )
                }),
                _ => Err(Error::param(
                    "rocksample",
                    format!("`{size}`: write rocksample:N,K, for example rocksample:11,11"),
                )),
            });
        }
        match spec {
            "tag" => Some(Ok(BuiltIn::Tag(Tag::standard()))),
            "laser-tag" | "lasertag" => Some(Ok(BuiltIn::LaserTag(Box::new(LaserTag::standard())))),
            _ => None,
        }
    }
}
