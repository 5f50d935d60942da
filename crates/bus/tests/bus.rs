//! The bus and its executor: a deterministic event order, typed topics, errors that say what to do, and
//! real-time pacing.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::cell::RefCell;
use std::rc::Rc;

use hri_bus::msg::{Goal, LogMsg, Message, MessageKind, Qos, Time};
use hri_bus::{Context, Error, Executor, ExecutorParams, Interface, Node, Record};
use hri_nav::Twist;

/// Ticks every `period`; on each tick publishes a twist; logs every message it gets.
struct Talker {
    name: String,
    period: Time,
    count: u32,
    heard: Rc<RefCell<Vec<String>>>,
}

impl Node for Talker {
    fn name(&self) -> &str {
        &self.name
    }
    fn interface(&self) -> Interface {
        Interface::new(&["cmd_vel"], &["cmd_vel"], Some(self.period))
    }
    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> hri_bus::HandlerResult {
        if let Message::Twist(t) = msg {
            self.heard.borrow_mut().push(format!("{}@{}:{}", self.name, ctx.now().0, t.linear));
        }
        Ok(())
    }
    fn on_tick(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        self.count += 1;
        self.heard.borrow_mut().push(format!("{} tick@{}", self.name, ctx.now().0));
        Ok(ctx.publish("cmd_vel", Message::Twist(Twist { linear: f64::from(self.count), angular: 0.0 }))?)
    }
}

fn run_pair(order: [&str; 2]) -> Vec<String> {
    let heard = Rc::new(RefCell::new(Vec::new()));
    let mut ex = Executor::new(ExecutorParams::default()).unwrap();
    for name in order {
        ex.add(Box::new(Talker {
            name: name.into(),
            period: Time::from_secs(0.1),
            count: 0,
            heard: heard.clone(),
        }))
        .unwrap();
    }
    ex.run(Time::from_secs(0.35), None).unwrap();
    heard.borrow().clone()
}

#[test]
fn events_run_in_one_order_whatever_the_order_nodes_were_added_in() {
    let a = run_pair(["a", "b"]);
    let b = run_pair(["b", "a"]);
    assert_eq!(a, b);
    // At 0.1 s both tick (by name); their twists arrive 1 µs later, each to both subscribers.
    assert_eq!(&a[..2], &["a tick@100000".to_string(), "b tick@100000".to_string()]);
    assert!(a[2].starts_with("a@100001") && a[3].starts_with("b@100001"), "{a:?}");
    assert_eq!(a.iter().filter(|s| s.contains("tick")).count(), 6);
}

#[test]
fn topics_are_typed_and_interfaces_are_enforced() {
    struct Liar(&'static str, Message);
    impl Node for Liar {
        fn name(&self) -> &str {
            "liar"
        }
        fn interface(&self) -> Interface {
            Interface::new(&[], &["cmd_vel"], Some(Time::from_secs(1.0)))
        }
        fn on_message(&mut self, _: &mut Context, _: &str, _: &Message) -> hri_bus::HandlerResult {
            Ok(())
        }
        fn on_tick(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
            Ok(ctx.publish(self.0, self.1.clone())?)
        }
    }
    let log = Message::Log(LogMsg { node: "x".into(), text: "y".into() });
    let mut ex = Executor::new(ExecutorParams::default()).unwrap();
    ex.add(Box::new(Liar("cmd_vel", log))).unwrap();
    let e = ex.run(Time::from_secs(2.0), None).unwrap_err();
    assert!(matches!(&e, Error::NodeFailed { node, .. } if node == "liar"), "{e}");
    assert!(e.to_string().contains("carries Twist messages, not Log"), "{e}");
    // The handler's error is in the message, and so not the source as well: a chain printed whole says it
    // once.
    assert!(std::error::Error::source(&e).is_none(), "{e}");

    let mut ex = Executor::new(ExecutorParams::default()).unwrap();
    ex.add(Box::new(Liar("scan", Message::Twist(Twist::default())))).unwrap();
    let e = ex.run(Time::from_secs(2.0), None).unwrap_err().to_string();
    assert!(e.contains("which its interface does not declare"), "{e}");

    let mut ex = Executor::new(ExecutorParams::default()).unwrap();
    ex.add(Box::new(Liar("cmd_vel", Message::Twist(Twist::default())))).unwrap();
    let e = ex.add(Box::new(Liar("cmd_vel", Message::Twist(Twist::default())))).unwrap_err().to_string();
    assert!(e.contains("two nodes are named `liar`"), "{e}");
    let e = ex.declare_topic("cmd_vel", MessageKind::Map, Qos::DEFAULT).unwrap_err().to_string();
    assert!(e.contains("carries Twist"), "{e}");
    let e =
        ex.inject(Time::ZERO, None, "test", "no/such/topic", Message::Twist(Twist::default())).unwrap_err();
    assert!(e.to_string().contains("unknown topic `no/such/topic`"), "{e}");
    assert!(Executor::new(ExecutorParams { min_latency: Time::ZERO, ..ExecutorParams::default() }).is_err());
    assert!(Executor::new(ExecutorParams { realtime: Some(-1.0), ..ExecutorParams::default() }).is_err());
}

#[test]
fn injected_messages_observers_and_stopping() {
    /// Stops the run on the second goal it gets.
    struct Stopper(u32);
    impl Node for Stopper {
        fn name(&self) -> &str {
            "stopper"
        }
        fn interface(&self) -> Interface {
            Interface::new(&["move_base/goal"], &[], None)
        }
        fn on_message(&mut self, ctx: &mut Context, _: &str, _: &Message) -> hri_bus::HandlerResult {
            self.0 += 1;
            ctx.log(format!("goal {}", self.0));
            if self.0 == 2 {
                ctx.stop("enough");
            }
            Ok(())
        }
        fn on_stop(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
            ctx.log("bye");
            Ok(())
        }
    }
    let seen = RefCell::new(Vec::<Record>::new());
    let mut ex = Executor::new(ExecutorParams::default()).unwrap();
    ex.add(Box::new(Stopper(0))).unwrap();
    ex.observe(Box::new(|r: &Record| seen.borrow_mut().push(r.clone())));
    for k in 0..3 {
        let g = Goal { id: k, pose: hri_nav::Pose2::default(), from: "test".into() };
        ex.inject(Time::from_secs(k as f64), None, "test", "move_base/goal", Message::Goal(g)).unwrap();
    }
    let s = ex.run(Time::from_secs(10.0), None).unwrap();
    ex.finish().unwrap();
    ex.finish().unwrap();
    let (key, reason) = s.stopped.unwrap();
    assert_eq!((key.t, reason.as_str()), (Time::from_secs(1.0), "enough"));
    drop(ex);
    let logs: Vec<String> = seen
        .borrow()
        .iter()
        .filter_map(|r| if let Message::Log(l) = &r.msg { Some(l.text.clone()) } else { None })
        .collect();
    assert_eq!(logs, ["goal 1", "goal 2", "bye"], "the third goal never runs; on_stop once");
}

#[test]
fn real_time_mode_waits_for_the_wall_clock() {
    let heard = Rc::new(RefCell::new(Vec::new()));
    let params = ExecutorParams { realtime: Some(2.0), ..ExecutorParams::default() };
    let mut ex = Executor::new(params).unwrap();
    ex.add(Box::new(Talker { name: "a".into(), period: Time::from_secs(0.1), count: 0, heard })).unwrap();
    let t0 = std::time::Instant::now();
    ex.run(Time::from_secs(0.6), None).unwrap();
    // 0.6 virtual seconds at twice the wall clock's speed take at least 0.3 s.
    assert!(t0.elapsed().as_secs_f64() >= 0.29, "{:?}", t0.elapsed());
}
