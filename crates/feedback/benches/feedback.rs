//! Criterion benchmarks: Tetris placements (random and Dellacherie players), feature extraction, and a
//! hand-coded Keepaway episode (divide its cycles by the time for cycles per second).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use hri_feedback::{
    Dellacherie, Env, Keepaway, RandomPlayer, Tetris, TetrisPlayer, dellacherie_features, hand_coded,
    play_keepaway,
};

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

fn keepaway(c: &mut Criterion) {
    let mut g = c.benchmark_group("keepaway 3v2");
    g.bench_function("hand-coded episode", |b| {
        let mut env = Keepaway::new();
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            play_keepaway(&mut env, seed, hand_coded).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, tetris, keepaway);
criterion_main!(benches);
