//! Trains the Keepaway Sarsa(λ) learner and prints its learning curve in blocks of episodes.
use hri_feedback::{SarsaLambda, SarsaParams, TileCoder, train_keepaway};

fn main() -> hri_feedback::Result<()> {
    let episodes: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let lambda: f64 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let mut learner =
        SarsaLambda::new(TileCoder::keepaway(), 3, SarsaParams { lambda, ..SarsaParams::default() })?;
    let curve = train_keepaway(&mut learner, episodes, 1)?;
    for (k, block) in curve.chunks(episodes / 10).enumerate() {
        println!(
            "episodes {:>6}..: mean {:.2} s",
            k * (episodes / 10),
            block.iter().sum::<f64>() / block.len() as f64
        );
    }
    Ok(())
}
