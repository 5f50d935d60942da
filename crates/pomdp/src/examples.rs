//! Small models built in code, for documentation, tests and quick starts.

use crate::model::{Pomdp, PomdpBuilder};
use crate::space::Space;

/// The tiger problem (Kaelbling, Littman & Cassandra 1998): a tiger is behind the left or the right door;
/// listening costs 1 and is right 85% of the time; opening the tiger's door costs 100, the other door pays
/// 10; opening a door resets the problem. Discount 0.95.
pub fn tiger() -> Pomdp {
    let (Ok(states), Ok(actions), Ok(observations)) = (
        Space::named(["tiger-left", "tiger-right"]),
        Space::named(["listen", "open-left", "open-right"]),
        Space::named(["tiger-left", "tiger-right"]),
    ) else {
        unreachable!("the names are valid identifiers")
    };
    let mut b = PomdpBuilder::new(states, actions, observations);
    b.discount(0.95);
    for s in 0..2 {
        b.transition(0, s, s, 1.0);
        b.observation(0, s, s, 0.85).observation(0, s, 1 - s, 0.15);
        b.reward(0, s, -1.0);
        for open in 1..3 {
            b.transition(open, s, 0, 0.5).transition(open, s, 1, 0.5);
            b.observation(open, s, 0, 0.5).observation(open, s, 1, 0.5);
        }
    }
    // open-left: bad when the tiger is left.
    b.reward(1, 0, -100.0).reward(1, 1, 10.0);
    b.reward(2, 0, 10.0).reward(2, 1, -100.0);
    match b.build() {
        Ok(m) => m,
        Err(e) => unreachable!("the tiger model is valid: {e}"),
    }
}
