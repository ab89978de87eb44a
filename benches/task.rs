//! Criterion bench of the separation MILP (6.1) solver. Budgets (through Python, see
//! benches/task_peers.py): k = 10 ≤ 5 µs, k = 20 ≤ 50 µs.

use criterion::{criterion_group, criterion_main, Criterion};
use hrc_core::task::solve_separation;
use std::hint::black_box;

fn instance(k: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        0.5 + 4.5 * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
    let t1 = (0..k).map(|_| next()).collect();
    let t2 = (0..k).map(|_| next()).collect();
    (t1, t2)
}

fn bench(c: &mut Criterion) {
    for k in [5usize, 10, 15, 20] {
        let (t1, t2) = instance(k, 42 + k as u64);
        c.bench_function(&format!("solve_separation k={k}"), |b| {
            b.iter(|| solve_separation(black_box(&t1), black_box(&t2), black_box(1.0), &[], &[]))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
