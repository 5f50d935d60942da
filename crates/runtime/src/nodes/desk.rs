//! Where the `human` node and a person outside the run meet (a web page, a script): [`Desk`], the
//! questions open now and the answers given, shared between the node's thread and the interface's
//! ([`SharedDesk`]). The node puts each question on the desk and, every tick, takes the answers off it
//! and publishes them; a question the robot stopped waiting for leaves the desk unanswered.
//!
//! ```
//! use hri_runtime::nodes::{Desk, OpenQuestion, Refusal};
//!
//! let mut desk = Desk::default();
//! desk.ask(OpenQuestion::new(3, "Is the blue box in room 2?", "room 2", &["yes", "no"], 12.0, 30.0));
//! assert_eq!(desk.answer(4, "yes").unwrap_err(), Refusal::NoSuchQuestion { id: 4, open: vec![3] });
//! assert!(matches!(desk.answer(3, "maybe"), Err(Refusal::NotAChoice { .. })));
//! desk.answer(3, "No").unwrap();
//! assert_eq!(desk.answer(3, "yes").unwrap_err(), Refusal::AlreadyAnswered { id: 3 });
//! assert_eq!(desk.take_answers()[0].choice, Some(1));
//! ```

use std::sync::{Arc, Mutex};

use hri_bus::msg::HumanAnswer;
use serde::Serialize;

/// A question waiting for its answer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OpenQuestion {
    /// The question's id (what an answer names).
    pub id: u64,
    /// The question as the robot asks it.
    pub text: String,
    /// What it is about ("room 3", "open door 4", "which room?", "what is at 2.5 4.0").
    pub subject: String,
    /// The possible answers; none: an answer in words.
    pub choices: Vec<String>,
    /// When it was asked (virtual seconds).
    pub asked_s: f64,
    /// How long the robot waits for the answer (virtual seconds).
    pub timeout_s: f64,
}

impl OpenQuestion {
    /// A question.
    pub fn new(id: u64, text: &str, subject: &str, choices: &[&str], asked_s: f64, timeout_s: f64) -> Self {
        OpenQuestion {
            id,
            text: text.into(),
            subject: subject.into(),
            choices: choices.iter().map(|c| c.to_string()).collect(),
            asked_s,
            timeout_s,
        }
    }
}

/// Why an answer was not taken (nothing changes on the desk).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// No question of that id was ever asked, or it was asked and given up on.
    #[error("no open question {id} (open now: {})", list(open))]
    NoSuchQuestion {
        /// The id given.
        id: u64,
        /// The ids open now.
        open: Vec<u64>,
    },
    /// The question was answered already.
    #[error("question {id} was answered already")]
    AlreadyAnswered {
        /// The id given.
        id: u64,
    },
    /// The robot stopped waiting for the answer.
    #[error("question {id} is closed: the robot stopped waiting for its answer")]
    TooLate {
        /// The id given.
        id: u64,
    },
    /// The answer is none of the question's choices.
    #[error("`{answer}` is not an answer to question {id}: give one of {} (or its number from 1)", choices.join(", "))]
    NotAChoice {
        /// The id given.
        id: u64,
        /// What was given.
        answer: String,
        /// The choices.
        choices: Vec<String>,
    },
    /// An empty answer to a question that takes words.
    #[error("question {id} takes an answer in words; the answer was empty")]
    Empty {
        /// The id given.
        id: u64,
    },
}

fn list(ids: &[u64]) -> String {
    if ids.is_empty() { "none".into() } else { ids.iter().map(u64::to_string).collect::<Vec<_>>().join(", ") }
}

/// The questions open now and the answers given since the node last took them.
#[derive(Debug, Default)]
pub struct Desk {
    open: Vec<OpenQuestion>,
    answers: Vec<HumanAnswer>,
    /// Ids answered so far, and those the robot stopped waiting for, for refusing a late answer by name.
    closed: Vec<u64>,
    expired: Vec<u64>,
    /// Answers given so far.
    answered: usize,
}

/// A desk shared between the `human` node and the interface a person uses.
pub type SharedDesk = Arc<Mutex<Desk>>;

impl Desk {
    /// Puts a question on the desk.
    pub fn ask(&mut self, q: OpenQuestion) {
        self.open.retain(|o| o.id != q.id);
        self.open.push(q);
    }

    /// The questions open now, oldest first.
    pub fn open(&self) -> &[OpenQuestion] {
        &self.open
    }

    /// Answers given so far.
    pub fn answered(&self) -> usize {
        self.answered
    }

    /// Answers question `id`: one of its choices (by name, any case, or its number from 1), or words for
    /// a question without choices.
    pub fn answer(&mut self, id: u64, answer: &str) -> Result<(), Refusal> {
        let Some(k) = self.open.iter().position(|q| q.id == id) else {
            if self.closed.contains(&id) {
                return Err(Refusal::AlreadyAnswered { id });
            }
            if self.expired.contains(&id) {
                return Err(Refusal::TooLate { id });
            }
            return Err(Refusal::NoSuchQuestion { id, open: self.open.iter().map(|q| q.id).collect() });
        };
        let q = &self.open[k];
        let a = answer.trim();
        let reply = if q.choices.is_empty() {
            if a.is_empty() {
                return Err(Refusal::Empty { id });
            }
            HumanAnswer { id, choice: None, text: Some(a.to_string()) }
        } else {
            let by_name = q.choices.iter().position(|c| c.eq_ignore_ascii_case(a));
            let by_number =
                a.parse::<usize>().ok().filter(|i| (1..=q.choices.len()).contains(i)).map(|i| i - 1);
            match by_name.or(by_number) {
                Some(c) => HumanAnswer::choice(id, Some(c)),
                None => {
                    return Err(Refusal::NotAChoice {
                        id,
                        answer: a.to_string(),
                        choices: q.choices.clone(),
                    });
                }
            }
        };
        self.open.remove(k);
        self.closed.push(id);
        self.answers.push(reply);
        self.answered += 1;
        Ok(())
    }

    /// The answers given since the last call.
    pub fn take_answers(&mut self) -> Vec<HumanAnswer> {
        std::mem::take(&mut self.answers)
    }

    /// Takes off the desk the questions whose time ran out by `now_s`; returns their ids.
    pub fn expire(&mut self, now_s: f64) -> Vec<u64> {
        let gone: Vec<u64> =
            self.open.iter().filter(|q| now_s > q.asked_s + q.timeout_s).map(|q| q.id).collect();
        self.open.retain(|q| !gone.contains(&q.id));
        self.expired.extend(&gone);
        gone
    }
}
