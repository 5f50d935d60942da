use std::io::{BufRead, Write};

use hri_sim::World;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use hri_nav::Pose2;

use hri_bus::msg::{DoorMsg, Goal, HumanAnswer, Message, Time};

/// Seconds a simulated person takes to walk to a door they were asked to open.
pub const WALK_SECONDS: f64 = 20.0;
use hri_bus::{Context, HandlerResult, Interface, Node};

use super::planner::HEADING_TO;
use crate::decision::WHICH_ROOM;

/// Who answers.
pub enum Person {
    /// A simulated person who knows which room the target is in (at the time of the question) and what
    /// each object is, and answers rightly with probability `reliability`, `answer_seconds` after the
    /// question.
    Simulated {
        /// The world (the target's room is read from it).
        world: Box<World>,
        /// Probability an answer is right.
        reliability: f64,
        /// Seconds from question to answer.
        answer_seconds: f64,
        /// Draws the mistakes.
        rng: Xoshiro256PlusPlus,
    },
    /// A person outside the run (a web page, a script): questions go on the desk, answers come off it at
    /// the node's ticks, as they are given; a question the robot stops waiting for leaves the desk.
    Remote {
        /// Shared with the person's interface.
        desk: super::SharedDesk,
    },
    /// A real person at a terminal: the question is written to `output`, a line is read from `input`
    /// (`y`/`yes`, `n`/`no`, or the choice's number; anything else, or end of input, is no answer).
    Terminal {
        /// Where answers are read.
        input: Box<dyn BufRead>,
        /// Where questions are written.
        output: Box<dyn Write>,
    },
}

impl Person {
    /// The world's first person, simulated, seeded; with no person in the world, one who is right 85% of
    /// the time and answers in 8 s.
    pub fn simulated(world: &World, seed: u64) -> Person {
        let (reliability, answer_seconds) =
            world.people.first().map_or((0.85, 8.0), |p| (p.reliability, p.answer_seconds));
        Person::Simulated {
            world: Box::new(world.clone()),
            reliability,
            answer_seconds,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        }
    }
}

/// How a question about a thing the robot saw names where it is: `"what is at X Y"` (map metres), which
/// the person answers in words.
pub const WHAT_IS_AT: &str = "what is at ";

/// What a simulated person calls the thing at `at` (map metres) at `t`: the world's object nearest it,
/// within a metre, by its class; with probability `1 - reliability` another of the world's classes
/// instead. Nothing there: no answer.
fn name_at(
    world: &World,
    t: f64,
    at: (f64, f64),
    reliability: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Option<String> {
    let near = world.nearest_object(t, at, NAMED_WITHIN_M)?.object;
    if rng.random::<f64>() < reliability {
        return Some(near.class);
    }
    let others: Vec<String> =
        world.objects_at(t).into_iter().map(|o| o.class).filter(|c| *c != near.class).collect();
    if others.is_empty() {
        return Some(near.class);
    }
    Some(others[rng.random_range(0..others.len())].clone())
}

/// How often a simulated person judges a move the robot says aloud ("I'm heading to room 3").
pub const JUDGES_MOVES: f64 = 0.6;

/// A simulated person's judgement of the robot's move to `room` at `t`, or none (they judge
/// [`JUDGES_MOVES`] of the moves), by what a person of the office knows and sees: the target's habits,
/// and the rooms the robot has been heading to before (`left`: those it went on from). "Yes" when the
/// room is the one the target is most often in of those the robot has not left; going back to a room it
/// left, "no". In a world without habits, "yes" when the target is in that room now. Wrong with
/// probability `1 - reliability`.
fn judge_move(
    world: &World,
    t: f64,
    room: &str,
    left: &[String],
    reliability: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Option<bool> {
    if rng.random::<f64>() >= JUDGES_MOVES {
        return None;
    }
    let habits = world.target_habits();
    let right = if habits.is_empty() {
        world.target_room(t) == Some(room)
    } else {
        let best = habits.iter().filter(|(r, _)| !left.contains(r)).map(|(_, p)| *p).fold(0.0, f64::max);
        !left.iter().any(|r| r == room) && habits.iter().any(|(r, p)| r == room && *p >= best)
    };
    Some(if rng.random::<f64>() < reliability { right } else { !right })
}

/// A thing asked about by its place is the world's object nearest it within this many metres (the simulated
/// person's answer, and the report's truth).
pub const NAMED_WITHIN_M: f64 = 1.0;

/// A call: seconds after the start, and the map point the robot is called to.
type Call = (f64, (f64, f64));

/// Goal ids of people's calls start here (planners number their goals from 1, teams from `k << 32`).
pub const CALL_IDS: u64 = 1 << 60;

/// `human`: the human interface; answers `human/query` on `human/answer` (a choice, or words for "what is
/// this?" questions: [`WHAT_IS_AT`]), carries out requests to act
/// in the world ("open door 4") on `world/door_commands`, and sends a simulated person's calls ("come
/// here", the world file's `calls`) as goals on `navigation_goals`.
pub struct HumanNode {
    person: Person,
    /// The moves the robot said aloud, in order, and the rooms it went on from (a simulated person
    /// judges by them).
    heading: Vec<String>,
    left: Vec<String>,
    /// A simulated person's name and calls.
    calls: Option<(String, Vec<Call>)>,
    calls_topic: String,
}

impl HumanNode {
    /// The interface to this person; a simulated person's calls go to `navigation_goals`.
    pub fn new(person: Person) -> HumanNode {
        let calls = match &person {
            Person::Simulated { world, .. } => {
                world.people.first().map(|p| (p.name.clone(), p.calls.clone()))
            }
            Person::Terminal { .. } | Person::Remote { .. } => None,
        };
        HumanNode {
            person,
            calls,
            calls_topic: "navigation_goals".into(),
            heading: Vec::new(),
            left: Vec::new(),
        }
    }

    /// Sends the calls to this topic instead (a team's first robot: `robot1/navigation_goals`).
    pub fn calling_on(mut self, topic: &str) -> HumanNode {
        self.calls_topic = topic.to_string();
        self
    }
}

impl Node for HumanNode {
    fn name(&self) -> &str {
        "human"
    }

    fn interface(&self) -> Interface {
        // A remote person's answers are taken off the desk every tenth of a second.
        let period = matches!(self.person, Person::Remote { .. }).then_some(Time(100_000));
        Interface::new(&["human/query"], &["human/answer", "world/door_commands", &self.calls_topic], period)
    }

    fn on_tick(&mut self, ctx: &mut Context) -> HandlerResult {
        let Person::Remote { desk } = &self.person else { return Ok(()) };
        // A poisoned lock (the interface's thread panicked) still holds the desk as it was.
        let mut desk = desk.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        desk.expire(ctx.now().secs());
        for a in desk.take_answers() {
            ctx.publish("human/answer", Message::HumanAnswer(a))?;
        }
        Ok(())
    }

    fn on_start(&mut self, ctx: &mut Context) -> HandlerResult {
        let Some((name, calls)) = &self.calls else { return Ok(()) };
        for (k, &(at_s, (x, y))) in calls.iter().enumerate() {
            let goal = Goal { id: CALL_IDS + k as u64, pose: Pose2 { x, y, yaw: 0.0 }, from: name.clone() };
            ctx.publish_after(Time::from_secs(at_s), &self.calls_topic, Message::Goal(goal))?;
        }
        Ok(())
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        let Message::HumanQuery(q) = msg else { return Ok(()) };
        // "open door k": a request to act in the world. A simulated person agrees and opens it after
        // walking there (WALK_SECONDS); a person at the terminal who says yes opens the simulated door.
        let door = q.subject.strip_prefix("open ").map(str::to_string);
        let heading = q.subject.strip_prefix(HEADING_TO).map(str::to_string);
        let thing = q.subject.strip_prefix(WHAT_IS_AT).and_then(|at| {
            let mut xy = at.split_whitespace().map(str::parse::<f64>);
            Some((xy.next()?.ok()?, xy.next()?.ok()?))
        });
        match &mut self.person {
            Person::Simulated { world, reliability, answer_seconds, rng } if heading.is_some() => {
                let room = heading.unwrap_or_default();
                // The rooms the robot went on from: every one said before but the latest, unless it is
                // this one again.
                if self.heading.last().is_some_and(|r| *r != room) {
                    let last = self.heading.last().cloned().unwrap_or_default();
                    if !self.left.contains(&last) {
                        self.left.push(last);
                    }
                }
                self.heading.push(room.clone());
                let judged = judge_move(world, ctx.now().secs(), &room, &self.left, *reliability, rng);
                let Some(yes) = judged else { return Ok(()) };
                // Late, by a gamma delay of mean `answer_seconds`.
                let delay = hri_feedback::GammaDelay { shape: 2, scale: *answer_seconds / 2.0 }.sample(rng);
                let answer = HumanAnswer::choice(q.id, Some(if yes { 0 } else { 1 }));
                Ok(ctx.publish_after(Time::from_secs(delay), "human/answer", Message::HumanAnswer(answer))?)
            }
            Person::Simulated { world, reliability, answer_seconds, rng } if thing.is_some() => {
                let (x, y) = thing.unwrap_or_default();
                let text = name_at(world, ctx.now().secs(), (x, y), *reliability, rng);
                let answer = HumanAnswer { id: q.id, choice: None, text };
                Ok(ctx.publish_after(
                    Time::from_secs(*answer_seconds),
                    "human/answer",
                    Message::HumanAnswer(answer),
                )?)
            }
            Person::Simulated { world, reliability, answer_seconds, rng } if q.subject == WHICH_ROOM => {
                // The room it is in with the person's reliability, otherwise another (any, when it is in
                // none of them).
                let n = q.choices.len();
                if n == 0 {
                    return Ok(());
                }
                let truth =
                    world.target_room(ctx.now().secs()).and_then(|r| q.choices.iter().position(|c| c == r));
                let choice = match truth {
                    Some(t) if n == 1 || rng.random::<f64>() < *reliability => t,
                    Some(t) => (t + 1 + rng.random_range(0..n - 1)) % n,
                    None => rng.random_range(0..n),
                };
                let answer = HumanAnswer::choice(q.id, Some(choice));
                Ok(ctx.publish_after(
                    Time::from_secs(*answer_seconds),
                    "human/answer",
                    Message::HumanAnswer(answer),
                )?)
            }
            Person::Simulated { answer_seconds, .. } if door.is_some() => {
                let (delay, door) = (*answer_seconds, door.unwrap_or_default());
                let answer = HumanAnswer::choice(q.id, Some(0));
                ctx.publish_after(Time::from_secs(delay), "human/answer", Message::HumanAnswer(answer))?;
                let open = Message::Door(DoorMsg { door, closed: false });
                Ok(ctx.publish_after(Time::from_secs(delay + WALK_SECONDS), "world/door_commands", open)?)
            }
            Person::Simulated { world, reliability, answer_seconds, rng } => {
                let truth = world.target_room(ctx.now().secs()) == Some(q.subject.as_str());
                let says_yes = if rng.random::<f64>() < *reliability { truth } else { !truth };
                let answer = HumanAnswer::choice(q.id, Some(if says_yes { 0 } else { 1 }));
                Ok(ctx.publish_after(
                    Time::from_secs(*answer_seconds),
                    "human/answer",
                    Message::HumanAnswer(answer),
                )?)
            }
            Person::Remote { desk } => {
                let choices: Vec<&str> = q.choices.iter().map(String::as_str).collect();
                let open = super::OpenQuestion::new(
                    q.id,
                    &q.text,
                    &q.subject,
                    &choices,
                    ctx.now().secs(),
                    q.timeout_s,
                );
                desk.lock().unwrap_or_else(std::sync::PoisonError::into_inner).ask(open);
                Ok(())
            }
            Person::Terminal { input, output } => {
                let write = |o: &mut Box<dyn Write>| -> std::io::Result<()> {
                    if q.choices.is_empty() {
                        write!(o, "\n>>> the robot asks: {} ", q.text)?;
                    } else {
                        write!(o, "\n>>> the robot asks: {} [{}] ", q.text, q.choices.join("/"))?;
                    }
                    o.flush()
                };
                let asked_at = std::time::Instant::now();
                let mut line = String::new();
                let read = write(output).and_then(|_| input.read_line(&mut line));
                // A question without choices takes its answer in words.
                let text = Some(line.trim().to_string()).filter(|t| q.choices.is_empty() && !t.is_empty());
                let choice = match read {
                    Ok(0) | Err(_) => None,
                    Ok(_) => {
                        let a = line.trim().to_lowercase();
                        let by_word = q.choices.iter().position(|c| {
                            c.to_lowercase() == a || c.to_lowercase().starts_with(&a) && !a.is_empty()
                        });
                        by_word.or_else(|| {
                            a.parse::<usize>()
                                .ok()
                                .filter(|i| (1..=q.choices.len()).contains(i))
                                .map(|i| i - 1)
                        })
                    }
                };
                // The answer arrives as long after the question as the person took.
                let took = Time::from_secs(asked_at.elapsed().as_secs_f64().min(q.timeout_s));
                Ok(ctx.publish_after(
                    took,
                    "human/answer",
                    Message::HumanAnswer(HumanAnswer { id: q.id, choice, text }),
                )?)
            }
        }
    }
}
