//! Criterion benchmarks: Tetris placements per second (random and Dellacherie players), feature extraction.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use hri_feedback::{Dellacherie, Env, RandomPlayer, Tetris, TetrisPlayer, dellacherie_features};

fn tetris(c: &mut Criterion) {
    let mut g = c.benchmark_group("tetris 10x20");
    let mut game = Tetris::standard();
    let mut random = RandomPlayer::new(3);
    game.reset(1);
    g.bench_function("random placement (choose + step)", |b| {
        b.iter(|| {
            let a = random.choose(&game).unwrap();
            if game.step(a).map(|t| t.terminated || t.truncated).unwrap_or(true) {
                game.reset(1);
            }
        })
    });
    let mut game = Tetris::standard();
    game.reset(2);
    g.bench_function("Dellacherie placement (all afterstates + features + step)", |b| {
        b.iter(|| {
            let a = Dellacherie.choose(&game).unwrap();
            if game.step(a).map(|t| t.terminated || t.truncated).unwrap_or(true) {
                game.reset(2);
            }
        })
    });
    let after = game.afterstate(game.legal_actions()[0]).unwrap();
    g.bench_function("Dellacherie features of one afterstate", |b| b.iter(|| dellacherie_features(&after)));
    g.finish();
}

criterion_group!(benches, tetris);
criterion_main!(benches);
