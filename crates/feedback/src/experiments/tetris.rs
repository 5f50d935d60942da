//! `hri feedback experiment tetris`: lines cleared per game vs training games on the 10x10 board for the
//! policy-gradient player learning from lines alone (`r_only`), from a simulated teacher's yes/no alone
//! (`h_only`, TAMER: greedy on Ĥ), and from both through the ARL merge without (`arl`) and with
//! (`arl_gamma`) gamma credit assignment, beside TAMER+RL's action biasing (`tamer_rl`) and Policy Shaping
//! (`policy_shaping`), all on the same games and teachers, and the random and Dellacherie players (`random`,
//! `dellacherie`, measured once, drawn flat). `w_h` and `w_r` are `arl_gamma`'s merge weights. The teacher
//! watches one placement every 0.4 s, calls it right when its Dellacherie score is within 1 of the best,
//! says so on 10% of the placements, right with probability C = 0.9, after a gamma(2, 0.28 s) delay. Games
//! are cut at 2000 placements.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Curve, ExperimentOutput, METHODS, Progress, curve_rows, target_notes};
use crate::error::{Result, param};
use crate::tetris::{Dellacherie, RandomPlayer, Tetris, TetrisPlayer, play};
use crate::tetris_arl::{TetrisArlParams, TetrisRun, train_tetris_arl};

/// Configuration of the Tetris experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TetrisExperiment {
    /// Independent learners (seeds) per method.
    pub seeds: usize,
    /// Training games per learner.
    pub games: usize,
    /// Games averaged into one point of the curve.
    pub block: usize,
    /// Board, learner, teacher and merge parameters (the method is set per series).
    pub arl: TetrisArlParams,
    /// Games for each fixed player's baseline.
    pub baseline_games: usize,
    /// First seed.
    pub seed: u64,
}

impl Default for TetrisExperiment {
    fn default() -> Self {
        TetrisExperiment {
            seeds: 200,
            games: 400,
            block: 40,
            arl: TetrisArlParams::default(),
            baseline_games: 200,
            seed: 1,
        }
    }
}

impl TetrisExperiment {
    /// A small configuration for smoke tests.
    pub fn quick() -> Self {
        TetrisExperiment {
            seeds: 3,
            games: 60,
            block: 20,
            baseline_games: 20,
            arl: TetrisArlParams { max_placements: 300, ..TetrisArlParams::default() },
            ..Self::default()
        }
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.seeds == 0 {
            return Err(param("seeds", "must be at least 1"));
        }
        if self.games == 0 || self.baseline_games == 0 {
            return Err(param("games", "games and baseline_games must be at least 1"));
        }
        if self.block == 0 || self.block > self.games {
            return Err(param("block", format!("{} must be in 1..=games", self.block)));
        }
        self.arl.check()
    }

    fn baseline(&self, dellacherie: bool) -> Result<Vec<f64>> {
        (0..self.baseline_games)
            .into_par_iter()
            .map(|g| {
                let mut game = Tetris::new(self.arl.width, self.arl.height)?;
                game.max_placements = Some(self.arl.max_placements);
                let seed = self.seed.wrapping_mul(7_919).wrapping_add(g as u64);
                let mut player: Box<dyn TetrisPlayer> =
                    if dellacherie { Box::new(Dellacherie) } else { Box::new(RandomPlayer::new(seed)) };
                Ok(play(&mut game, player.as_mut(), seed)?.lines as f64)
            })
            .collect()
    }

    /// Trains every method on every seed (in parallel; the result does not depend on the thread count).
    pub fn run(&self, progress: Progress<'_>) -> Result<ExperimentOutput> {
        self.check()?;
        let done = AtomicUsize::new(0);
        let jobs: Vec<(usize, usize)> =
            (0..METHODS.len()).flat_map(|m| (0..self.seeds).map(move |k| (m, k))).collect();
        let runs: Vec<TetrisRun> = jobs
            .par_iter()
            .map(|&(m, k)| {
                let params = TetrisArlParams { method: METHODS[m], ..self.arl.clone() };
                let run = train_tetris_arl(&params, self.games, self.seed + k as u64)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, jobs.len());
                Ok(run)
            })
            .collect::<Result<_>>()?;
        let random = self.baseline(false)?;
        let dellacherie = self.baseline(true)?;
        let curves: Vec<Curve<'_>> =
            runs.iter().map(|r| Curve { length: &r.lines, w_h: &r.w_h, w_r: &r.w_r }).collect();
        let rows = curve_rows(
            &curves,
            self.seeds,
            self.games,
            self.block,
            &[("random", &random), ("dellacherie", &dellacherie)],
        );
        let mut notes = target_notes(&rows, self.block, "dellacherie");
        let truncated: Vec<String> = METHODS
            .iter()
            .enumerate()
            .map(|(m, method)| {
                let t: usize = runs[m * self.seeds..(m + 1) * self.seeds].iter().map(|r| r.truncated).sum();
                format!("{} {t}", method.name())
            })
            .collect();
        notes.push(format!(
            "games cut at {} placements (of {} per method): {}",
            self.arl.max_placements,
            self.seeds * self.games,
            truncated.join(", ")
        ));
        Ok(ExperimentOutput {
            name: "tetris".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quick_run_has_every_series_and_is_deterministic() {
        let cfg = TetrisExperiment {
            seeds: 2,
            games: 20,
            block: 10,
            baseline_games: 4,
            ..TetrisExperiment::quick()
        };
        let a = cfg.run(&|_, _| {}).unwrap();
        for name in [
            "r_only",
            "h_only",
            "arl",
            "arl_gamma",
            "tamer_rl",
            "policy_shaping",
            "w_h",
            "w_r",
            "random",
            "dellacherie",
            "arl_gamma_minus_arl",
            "arl_gamma_minus_tamer_rl",
        ] {
            assert_eq!(a.series(name).len(), 2, "{name}");
        }
        // The paired difference's mean is the difference of the means (same seeds on both sides).
        for (d, g, o) in a
            .series("arl_gamma_minus_arl")
            .iter()
            .zip(a.series("arl_gamma"))
            .zip(a.series("arl"))
            .map(|((d, g), o)| (d, g, o))
        {
            assert!((d.mean - (g.mean - o.mean)).abs() < 1e-9, "{d:?} {g:?} {o:?}");
        }
        let b = cfg.run(&|_, _| {}).unwrap();
        assert_eq!(a.rows, b.rows);
        // Dellacherie clears lines on 10x10; random placement almost never does.
        assert!(a.series("dellacherie")[0].mean > a.series("random")[0].mean);
    }
}
