//! `hri feedback teach tetris`: a person at the terminal teaches the Tetris player with y/n, through the
//! same [`Teacher`] interface the simulated teachers use.

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use hri_feedback::{
    Decision, Feedback, Method, Teacher, TeacherAction, TetrisArlParams, TetrisRun, train_tetris_with,
};

/// Which learner the person teaches.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum TeachMethod {
    /// ARL with gamma credit assignment (the default).
    ArlGamma,
    /// ARL, feedback to the current placement only.
    Arl,
    /// H only (TAMER).
    HOnly,
    /// TAMER+RL action biasing.
    TamerRl,
    /// Policy Shaping.
    PolicyShaping,
}

/// Arguments of `hri feedback teach tetris`.
#[derive(Args, Debug)]
pub struct TeachArgs {
    /// Games to play (quit earlier with q).
    #[arg(long, default_value_t = 10)]
    pub games: usize,
    /// The learner.
    #[arg(long, value_enum, default_value = "arl-gamma")]
    pub method: TeachMethod,
    /// Board as WIDTHxHEIGHT.
    #[arg(long, default_value = "10x10")]
    pub board: String,
    /// Seed of the pieces and of the learner.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where the session's record goes (default results/feedback-teach-tetris).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// A person at the terminal: each placement is drawn, and a line answers it (`y`, `n`, empty for nothing,
/// `q` to stop). The game waits for the answer ([`Teacher::turn_based`]), so each answer is about the placement
/// on screen; each placement is given [`SHOWN_FOR`] seconds of the game's clock and the answer arrives the
/// measured response time after it was shown.
const SHOWN_FOR: f64 = 30.0;

struct TerminalTeacher<R: BufRead, W: Write> {
    input: R,
    output: W,
}

impl<R: BufRead, W: Write> TerminalTeacher<R, W> {
    fn read(&mut self) -> Option<String> {
        let mut line = String::new();
        match self.input.read_line(&mut line) {
            Ok(0) | Err(_) => None,
            Ok(_) => Some(line.trim().to_lowercase()),
        }
    }
}

impl<R: BufRead, W: Write> Teacher for TerminalTeacher<R, W> {
    fn watch(&mut self, d: &Decision<'_>, _: &mut dyn rand::Rng) -> TeacherAction {
        let shown = Instant::now();
        let _ = write!(
            self.output,
            "\n{}good placement? [y]es / [n]o / Enter: no comment / [q]uit > ",
            (d.view)()
        );
        let _ = self.output.flush();
        loop {
            let Some(answer) = self.read() else { return TeacherAction::Quit };
            let delay = shown.elapsed().as_secs_f64().min(0.9 * SHOWN_FOR);
            let say = |value| {
                TeacherAction::Say(Feedback { value, decided_at: d.time, arrives_at: d.time + delay })
            };
            match answer.as_str() {
                "y" | "yes" => return say(1.0),
                "n" | "no" => return say(-1.0),
                "" => return TeacherAction::Silent,
                "q" | "quit" => return TeacherAction::Quit,
                other => {
                    let _ = write!(self.output, "`{other}`: type y, n, q or just Enter > ");
                    let _ = self.output.flush();
                }
            }
        }
    }

    fn turn_based(&self) -> bool {
        true
    }
}

pub fn teach_tetris(args: &TeachArgs) -> Result<()> {
    let (width, height) = args
        .board
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<usize>().ok()?, h.parse::<usize>().ok()?)))
        .with_context(|| format!("--board `{}`: write WIDTHxHEIGHT, e.g. 10x10", args.board))?;
    if args.games == 0 {
        bail!("--games must be at least 1");
    }
    let method = match args.method {
        TeachMethod::ArlGamma => Method::ArlGamma,
        TeachMethod::Arl => Method::Arl,
        TeachMethod::HOnly => Method::HOnly,
        TeachMethod::TamerRl => Method::TamerRl,
        TeachMethod::PolicyShaping => Method::PolicyShaping,
    };
    let params = TetrisArlParams {
        method,
        width,
        height,
        seconds_per_placement: SHOWN_FOR,
        ..TetrisArlParams::default()
    };
    params.check()?;
    println!(
        "Teaching a Tetris player ({}) on {width}x{height} for up to {} games. After each placement (@), say y if it \
         was a good one, n if not, or just Enter. q ends the session; what was learned is kept.",
        method.name(),
        args.games
    );
    let stdin = std::io::stdin();
    let mut teacher = TerminalTeacher { input: stdin.lock(), output: std::io::stdout() };
    let run = train_tetris_with(&params, args.games, args.seed, &mut teacher, &mut |g, run: &TetrisRun| {
        println!(
            "\ngame {}: {} lines in {} placements; merge weights w_r {:.2}, w_h {:.2}; {} answers so far",
            g + 1,
            run.lines[g],
            run.placements[g],
            run.w_r[g],
            run.w_h[g],
            run.feedback
        );
    })?;
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/feedback-teach-tetris"));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let path = dir.join("session.json");
    let record = serde_json::json!({ "params": params, "seed": args.seed, "run": run });
    std::fs::write(&path, serde_json::to_string_pretty(&record)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "\n{} games, {} answers{}. Session saved to {}",
        run.lines.len(),
        run.feedback,
        if run.quit { " (stopped by the teacher)" } else { "" },
        path.display()
    );
    Ok(())
}
