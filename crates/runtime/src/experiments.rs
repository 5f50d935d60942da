//! `hri feedback experiment search` ([`SearchExperiment`]): the robot's search learner over a sequence
//! of missions, one learning curve per method.
//!
//! Every mission runs through the robot's real nodes (planner, human, simulator, navigation and
//! localisation) with the scene analyses drawn from the planner's HL detector model
//! ([`MissionParams::vision`] off: about 0.3 s of computing a mission, fast enough for learning curves,
//! so no separate HL-level simulation is needed). A sequence is `missions` missions one after the other
//! in the same world file, each placing the objects by its own seed (an object with habits goes to its
//! rooms as often as the file says), with one learner kept across them, as `hri run --learner L
//! --seeds 1-N` does. The series:
//!
//! - `planner`: no learner, the scene policy alone (today's greedy hierarchy);
//! - `r_only`, `h_only`, `arl`, `arl_gamma`, `tamer_rl`: the [`hri_feedback::SearchLearner`] with that
//!   method choosing the rooms (`arl_gamma` is `hri run --learner arl`).
//!
//! Every series runs the same missions (sequence `k`'s mission `i` has the same seed in each), so the
//! differences are paired; the intervals are over the independent sequences. With
//! [`SearchExperiment::wrong_person`], the person says the opposite of what they would (their
//! reliability `r` becomes `1 - r`, for their judgements of the moves and their answers alike) in the
//! middle third of each sequence.
//!
//! ```no_run
//! use hri_runtime::experiments::SearchExperiment;
//! use hri_sim::World;
//!
//! let config = SearchExperiment::quick();
//! let out = config.run(&|seed| Ok(World::read("worlds/office-habits.yaml", seed)?), &|_, _| {})?;
//! for note in &out.notes {
//!     println!("{note}");
//! }
//! # Ok::<(), hri_runtime::Error>(())
//! ```

use std::sync::atomic::{AtomicUsize, Ordering};

use hri_feedback::experiments::{ExperimentOutput, Progress, Row};
use hri_feedback::{Method, SearchLearner, SearchParams};
use hri_sim::World;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::asking::AskBy;
use crate::mission::{MissionParams, run_mission_with};
use crate::nodes::{Person, SharedLearner, learner_rooms};
use crate::{Result, param};

/// The series, in order: a name and the learner's method (`None`: no learner).
pub const SERIES: [(&str, Option<Method>); 6] = [
    ("planner", None),
    ("r_only", Some(Method::ROnly)),
    ("h_only", Some(Method::HOnly)),
    ("arl", Some(Method::Arl)),
    ("arl_gamma", Some(Method::ArlGamma)),
    ("tamer_rl", Some(Method::TamerRl)),
];

/// The index of series `name` in [`SERIES`] (0 for a name that is none of them).
fn series_index(name: &str) -> usize {
    SERIES.iter().position(|(n, _)| *n == name).unwrap_or(0)
}

/// The series `arl_gamma` is compared with, paired by sequence (`arl_gamma_minus_<name>` rows).
const PAIRED: [&str; 3] = ["planner", "r_only", "h_only"];

/// Configuration of the search-learning experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchExperiment {
    /// The world file the missions run in (recorded in config.json; the caller builds the worlds).
    pub world: String,
    /// Independent sequences (learners) per series.
    pub sequences: usize,
    /// Missions per sequence.
    pub missions: usize,
    /// Missions averaged into one point of the curve.
    pub block: usize,
    /// The planner's own room questions per mission (0: the learner's room choice and the person's
    /// judgements of the moves are the only difference between the series).
    pub max_questions: usize,
    /// The planner also asks "which room is it in?" (`PlannerParams::which_room`).
    #[serde(default)]
    pub which_room: bool,
    /// How the planner values its questions (`PlannerParams::ask`).
    #[serde(default)]
    pub ask_by: AskBy,
    /// A mission gives up after this many virtual seconds (and counts them as its time).
    pub max_seconds: f64,
    /// The person says the opposite in the middle third of each sequence.
    pub wrong_person: bool,
    /// The learner's parameters (the method is set per series).
    pub learner: SearchParams,
    /// Seed of sequence 0's first mission; sequence `k`'s mission `i` runs with `seed + k * missions + i`.
    pub seed: u64,
}

impl Default for SearchExperiment {
    fn default() -> Self {
        SearchExperiment {
            world: "worlds/office-habits.yaml".into(),
            sequences: 10,
            missions: 30,
            block: 5,
            max_questions: 0,
            which_room: false,
            ask_by: AskBy::Information,
            max_seconds: 900.0,
            wrong_person: false,
            learner: SearchParams::default(),
            seed: 1,
        }
    }
}

/// What one mission of a sequence gave.
#[derive(Clone, Copy, Debug, Default)]
struct MissionResult {
    /// Virtual seconds to the declaration (or to giving up).
    seconds: f64,
    /// The declared cell holds the target.
    correct: bool,
    /// The learner's merge weights after the mission (0 without a learner).
    w_h: f64,
    w_r: f64,
    /// The person's judgements of the robot's moves in the mission.
    judgements: usize,
    /// Wall-clock seconds the mission took.
    computing: f64,
}

impl SearchExperiment {
    /// A small configuration that finishes in about a minute.
    pub fn quick() -> Self {
        SearchExperiment { sequences: 3, missions: 12, block: 4, ..Self::default() }
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.sequences == 0 {
            return Err(param("sequences", "at least 1 sequence (--seeds)"));
        }
        if self.missions < 3 {
            return Err(param(
                "missions",
                format!("{}: at least 3 missions (--episodes), a third each", self.missions),
            ));
        }
        if self.block == 0 || self.block > self.missions {
            return Err(param(
                "block",
                format!("{} must be in 1..=missions ({})", self.block, self.missions),
            ));
        }
        if !(self.max_seconds > 0.0 && self.max_seconds.is_finite()) {
            return Err(param(
                "max_seconds",
                format!("{} must be a positive number of seconds", self.max_seconds),
            ));
        }
        self.learner.check()?;
        Ok(())
    }

    /// The seed of sequence `k`'s mission `i`.
    pub fn mission_seed(&self, k: usize, i: usize) -> u64 {
        self.seed + (k * self.missions + i) as u64
    }

    /// Whether the person is wrong in mission `i` (the middle third, with [`Self::wrong_person`]).
    pub fn person_wrong(&self, i: usize) -> bool {
        self.wrong_person && (self.missions / 3..2 * self.missions / 3).contains(&i)
    }

    /// Runs every series' sequences (in parallel; `progress` after each sequence), `world(seed)` building
    /// each mission's world.
    pub fn run(
        &self,
        world: &(dyn Fn(u64) -> Result<World> + Sync),
        progress: Progress,
    ) -> Result<ExperimentOutput> {
        self.check()?;
        let jobs: Vec<(usize, usize)> =
            (0..SERIES.len()).flat_map(|s| (0..self.sequences).map(move |k| (s, k))).collect();
        let done = AtomicUsize::new(0);
        let results: Vec<Vec<MissionResult>> = jobs
            .par_iter()
            .map(|&(s, k)| {
                let r = self.sequence(SERIES[s].1, k, world);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, jobs.len());
                r
            })
            .collect::<Result<_>>()?;
        // `results` is series-major: series s's sequence k at s * sequences + k.
        let of = |s: usize| &results[s * self.sequences..(s + 1) * self.sequences];
        let rows = self.rows(&of);
        let mut notes = self.notes(&rows);
        let all: Vec<&MissionResult> = results.iter().flatten().collect();
        let computing = all.iter().map(|r| r.computing).sum::<f64>() / all.len().max(1) as f64;
        let judged = of(series_index("arl_gamma")).iter().flatten().map(|r| r.judgements).sum::<usize>()
            as f64
            / (self.sequences * self.missions) as f64;
        notes.push(format!(
            "every mission through the real nodes, the scene analyses drawn by the HL detector model: {computing:.2} s of computing a mission on average; the person judged {judged:.1} of arl_gamma's moves a mission"
        ));
        Ok(ExperimentOutput {
            name: if self.wrong_person { "search-wrong-person" } else { "search" }.into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        })
    }

    /// One sequence of series `method` (`None`: the planner alone).
    fn sequence(
        &self,
        method: Option<Method>,
        k: usize,
        world: &(dyn Fn(u64) -> Result<World> + Sync),
    ) -> Result<Vec<MissionResult>> {
        let mut learner: Option<SharedLearner> = None;
        let mut out = Vec::with_capacity(self.missions);
        for i in 0..self.missions {
            let seed = self.mission_seed(k, i);
            let w = world(seed)?;
            if learner.is_none()
                && let Some(method) = method
            {
                let params = SearchParams { method, ..self.learner.clone() };
                learner = Some(SharedLearner::new(SearchLearner::new(learner_rooms(&w.layout), params)?));
            }
            let mut params = MissionParams { vision: false, ..MissionParams::default() };
            params.planner.max_seconds = self.max_seconds;
            params.planner.target = w.target_object().class.clone();
            params.planner.max_questions = self.max_questions;
            params.planner.which_room = self.which_room;
            params.planner.ask.by = self.ask_by;
            params.learner = learner.clone();
            params.check()?;
            // The person's draws as `hri run --seeds` makes them.
            let mut person = Person::simulated(&w, seed ^ 0x9e0);
            if self.person_wrong(i)
                && let Person::Simulated { reliability, .. } = &mut person
            {
                *reliability = 1.0 - *reliability;
            }
            let t0 = std::time::Instant::now();
            let outcome = run_mission_with(&w, &params, seed, person, Vec::new(), &mut |_| {})?;
            let r = &outcome.report;
            let (w_h, w_r) = learner.as_ref().map_or((0.0, 0.0), |l| {
                let s = l.snapshot();
                (s.merge().w_h, s.merge().w_r)
            });
            out.push(MissionResult {
                seconds: r.seconds,
                correct: r.correct == Some(true),
                w_h,
                w_r,
                judgements: r.moves_said.iter().filter(|(_, j)| j.is_some()).count(),
                computing: t0.elapsed().as_secs_f64(),
            });
        }
        Ok(out)
    }

    /// The curves (a row per series and block, `w_h` and `w_r` of `arl_gamma`, the paired differences)
    /// and the summaries the targets read: each series' mean over all the missions (`<name>_all`) and
    /// over the last third (`<name>_last_third`),
    /// over the wrong third (`<name>_wrong_third`, with a wrong person) and its share of correct
    /// declarations (`<name>_correct`), a value per sequence.
    fn rows<'a>(&self, of: &impl Fn(usize) -> &'a [Vec<MissionResult>]) -> Vec<Row> {
        let mean = |v: &[MissionResult], f: &dyn Fn(&MissionResult) -> f64| {
            v.iter().map(f).sum::<f64>() / v.len().max(1) as f64
        };
        let per_sequence = |s: usize, range: std::ops::Range<usize>, f: &dyn Fn(&MissionResult) -> f64| {
            of(s).iter().map(|seq| mean(&seq[range.clone()], f)).collect::<Vec<f64>>()
        };
        let secs = |r: &MissionResult| r.seconds;
        let gamma = series_index("arl_gamma");
        let mut rows = Vec::new();
        for b in 0..self.missions / self.block {
            let range = b * self.block..(b + 1) * self.block;
            let x = range.end as f64;
            for (s, (name, _)) in SERIES.iter().enumerate() {
                rows.push(Row::of(*name, x, &per_sequence(s, range.clone(), &secs)));
            }
            for other in PAIRED {
                let o = series_index(other);
                let (g, h) =
                    (per_sequence(gamma, range.clone(), &secs), per_sequence(o, range.clone(), &secs));
                let diff: Vec<f64> = g.iter().zip(&h).map(|(a, b)| a - b).collect();
                rows.push(Row::of(format!("arl_gamma_minus_{other}"), x, &diff));
            }
            // The weights after the block's last mission.
            let last = range.end - 1..range.end;
            rows.push(Row::of("w_h", x, &per_sequence(gamma, last.clone(), &|r| r.w_h)));
            rows.push(Row::of("w_r", x, &per_sequence(gamma, last, &|r| r.w_r)));
        }
        let m = self.missions;
        let x = m as f64;
        for (s, (name, _)) in SERIES.iter().enumerate() {
            rows.push(Row::of(format!("{name}_all"), x, &per_sequence(s, 0..m, &secs)));
            rows.push(Row::of(format!("{name}_last_third"), x, &per_sequence(s, m - m / 3..m, &secs)));
            if self.wrong_person {
                rows.push(Row::of(
                    format!("{name}_wrong_third"),
                    x,
                    &per_sequence(s, m / 3..2 * m / 3, &secs),
                ));
            }
            let correct = |r: &MissionResult| f64::from(u8::from(r.correct));
            rows.push(Row::of(format!("{name}_correct"), x, &per_sequence(s, 0..m, &correct)));
        }
        if self.wrong_person {
            // `w_h` at the wrong third's start and end (after the missions before it and in it).
            let at = |i: usize| per_sequence(gamma, i..i + 1, &|r| r.w_h);
            rows.push(Row::of("w_h_before_wrong", x, &at(m / 3 - 1)));
            rows.push(Row::of("w_h_end_of_wrong", x, &at(2 * m / 3 - 1)));
            rows.push(Row::of("w_h_end", x, &at(m - 1)));
        }
        rows
    }

    /// The summary and the issue's targets, met or not, with the figures.
    fn notes(&self, rows: &[Row]) -> Vec<String> {
        let find = |name: &str| rows.iter().find(|r| r.series == name);
        let fmt = |r: &Row| format!("{:.1} [{:.1}, {:.1}]", r.mean, r.ci_low, r.ci_high);
        let met = |ok: bool| if ok { "met" } else { "NOT met" };
        let mut notes = Vec::new();
        let last: Vec<String> = SERIES
            .iter()
            .filter_map(|(n, _)| find(&format!("{n}_last_third")).map(|r| format!("{n} {}", fmt(r))))
            .collect();
        let m = self.missions;
        notes.push(format!(
            "last third (missions {}..{m}), mean virtual seconds to declare over {} sequence{}, 95% intervals: {}",
            m - m / 3 + 1,
            self.sequences,
            if self.sequences == 1 { "" } else { "s" },
            last.join(", ")
        ));
        let all: Vec<String> = SERIES
            .iter()
            .filter_map(|(n, _)| {
                let (a, c) = (find(&format!("{n}_all"))?, find(&format!("{n}_correct"))?);
                Some(format!("{n} {} ({:.1}% correct)", fmt(a), 100.0 * c.mean))
            })
            .collect();
        notes.push(format!("all {m} missions: {}", all.join(", ")));
        let lt = |n: &str| find(&format!("{n}_last_third"));
        let correct = |n: &str| find(&format!("{n}_correct"));
        for arl in ["arl_gamma", "arl"] {
            let (Some(a), Some(r), Some(h), Some(p)) = (lt(arl), lt("r_only"), lt("h_only"), lt("planner"))
            else {
                continue;
            };
            let below = |x: &Row, y: &Row| x.ci_high < y.ci_low;
            let (Some(ca), Some(cp)) = (correct(arl), correct("planner")) else { continue };
            notes.push(format!(
                "targets for {arl} (last third): below R only with non-overlapping intervals: {}; below H only with non-overlapping intervals: {}; mean below the planner's: {}; correct declarations no fewer than the planner's ({:.3} against {:.3}): {}",
                met(below(a, r)),
                met(below(a, h)),
                met(a.mean < p.mean),
                ca.mean,
                cp.mean,
                met(ca.mean >= cp.mean)
            ));
        }
        let paired: Vec<String> = PAIRED
            .iter()
            .filter_map(|o| {
                let name = format!("arl_gamma_minus_{o}");
                rows.iter().rev().find(|r| r.series == name).map(|d| format!("{name} {}", fmt(d)))
            })
            .collect();
        notes.push(format!("paired by sequence, the last block: {}", paired.join(", ")));
        if self.wrong_person {
            let (Some(a), Some(r)) = (find("arl_gamma_wrong_third"), find("r_only_wrong_third")) else {
                return notes;
            };
            let (Some(before), Some(wrong_end), Some(end)) =
                (find("w_h_before_wrong"), find("w_h_end_of_wrong"), find("w_h_end"))
            else {
                return notes;
            };
            let (Some(al), Some(rl)) = (lt("arl_gamma"), lt("r_only")) else { return notes };
            notes.push(format!(
                "wrong person (missions {}..{}): arl_gamma {} against r_only {} in the wrong third; w_h {:.2} before it, {:.2} at its end, {:.2} at the last mission; last third arl_gamma {} against r_only {}",
                m / 3 + 1,
                2 * m / 3,
                fmt(a),
                fmt(r),
                before.mean,
                wrong_end.mean,
                end.mean,
                fmt(al),
                fmt(rl)
            ));
            notes.push(format!(
                "targets with a wrong person: w_h falls while the person is wrong: {}; arl_gamma within 10% of R only there: {}; recovers (w_h rises after, and the last third below R only's mean): {}",
                met(wrong_end.mean < before.mean),
                met(a.mean <= 1.1 * r.mean),
                met(end.mean > wrong_end.mean && al.mean < rl.mean)
            ));
        }
        notes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_configuration_names_its_field() {
        let bad = [
            (SearchExperiment { sequences: 0, ..SearchExperiment::quick() }, "sequences"),
            (SearchExperiment { missions: 2, ..SearchExperiment::quick() }, "missions"),
            (SearchExperiment { block: 13, ..SearchExperiment::quick() }, "block"),
            (SearchExperiment { max_seconds: f64::NAN, ..SearchExperiment::quick() }, "max_seconds"),
        ];
        for (config, field) in bad {
            let e = config.check().expect_err(field).to_string();
            assert!(e.contains(field), "{field}: {e}");
        }
        SearchExperiment::default().check().expect("the default");
    }

    #[test]
    fn the_person_is_wrong_in_the_middle_third_only() {
        let c = SearchExperiment { missions: 9, wrong_person: true, ..SearchExperiment::quick() };
        let wrong: Vec<usize> = (0..9).filter(|&i| c.person_wrong(i)).collect();
        assert_eq!(wrong, vec![3, 4, 5]);
        let right = SearchExperiment { wrong_person: false, ..c };
        assert!((0..9).all(|i| !right.person_wrong(i)));
    }
}
