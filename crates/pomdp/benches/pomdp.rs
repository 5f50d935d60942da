//! Criterion benchmarks of the hot paths: parsing, belief updates, backups, POMCP simulations.
use criterion::{Criterion, criterion_group, criterion_main};

fn benches(c: &mut Criterion) {
    let model = hri_pomdp::examples::tiger();
    let text = model.to_pomdp_string();
    c.bench_function("parse tiger", |b| b.iter(|| text.parse::<hri_pomdp::Pomdp>()));
}

criterion_group!(all, benches);
criterion_main!(all);
