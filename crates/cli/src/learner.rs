//! `hri run --learner METHOD [--policy FILE]`: the search learner that chooses which room to examine
//! next, read from and written back to its policy file so that a robot improves over missions.

use std::path::Path;

use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use hri_feedback::{Method, SearchLearner, SearchParams};
use hri_runtime::nodes::SharedLearner;
use hri_sim::World;

/// Which search learner chooses the rooms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LearnerKind {
    /// None: the scene policy alone (today's planner).
    None,
    /// Augmented RL: the search's reward merged with the person's yes/no judgements of its moves, credited
    /// by their gamma delay.
    Arl,
    /// The same, each judgement credited to the move current when it came.
    ArlPlain,
    /// The search's reward alone (Q-learning).
    ROnly,
    /// The person's judgements alone (TAMER).
    HOnly,
    /// TAMER+RL: the reward learner biased by the judgements, the bias annealed.
    TamerRl,
}

impl LearnerKind {
    /// The learner's method, `None` for no learner.
    pub fn method(self) -> Option<Method> {
        match self {
            LearnerKind::None => None,
            LearnerKind::Arl => Some(Method::ArlGamma),
            LearnerKind::ArlPlain => Some(Method::Arl),
            LearnerKind::ROnly => Some(Method::ROnly),
            LearnerKind::HOnly => Some(Method::HOnly),
            LearnerKind::TamerRl => Some(Method::TamerRl),
        }
    }
}

/// The learner of `kind` for `world`: read from `policy` when that file exists (its weights kept, the
/// method set to `kind`'s), else a new one.
pub fn load(kind: LearnerKind, policy: Option<&Path>, world: &World) -> Result<Option<SharedLearner>> {
    let Some(method) = kind.method() else {
        if let Some(p) = policy {
            bail!("--policy {} needs a learner: give --learner arl (or another than none)", p.display());
        }
        return Ok(None);
    };
    let rooms = hri_runtime::nodes::learner_rooms(&world.layout);
    let params = SearchParams { method, ..SearchParams::default() };
    let learner = match policy.filter(|p| p.exists()) {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading the policy {}", p.display()))?;
            SearchLearner::from_json(&text, &p.display().to_string(), &rooms)?.with_params(params)?
        }
        None => SearchLearner::new(rooms, params).context("--learner")?,
    };
    Ok(Some(SharedLearner::new(learner)))
}

/// What `learner` holds, in a line.
pub fn describe(learner: &SharedLearner) -> String {
    let l = learner.snapshot();
    format!(
        "the search learner ({}): {} missions learned, {} judgements of its moves, merge weights w_r {:.2} w_h {:.2}",
        l.params().method.name(),
        l.missions(),
        l.judgements(),
        l.merge().w_r,
        l.merge().w_h
    )
}

/// Writes the learner to `policy` (a temporary file renamed over it, so a failed write loses nothing);
/// the line that says what it holds.
pub fn save(learner: &SharedLearner, policy: Option<&Path>) -> Result<String> {
    let mut line = describe(learner);
    if let Some(p) = policy {
        let tmp = p.with_extension("json.tmp");
        let json = learner.snapshot().to_json()?;
        std::fs::write(&tmp, json + "\n").with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, p).with_context(|| format!("replacing the policy {}", p.display()))?;
        line += &format!("; saved to {}", p.display());
    }
    Ok(line)
}
