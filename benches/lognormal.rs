//! Criterion benches of the sigma-lognormal core (budgets: offline fit of 3 components to 46
//! samples <= 100 us; one online step, Algorithm 3 lines 8-15, <= 200 us).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hrc_core::lognormal::{
    fit_axis, AdaptOptions, Adapter, AxisModel, FitOptions, DEFAULT_MAX_ITER,
};

fn truth() -> AxisModel {
    AxisModel::from_params(&[
        0.30, -0.05, -1.0, 0.28, 0.04, -0.03, -0.45, 0.18, 0.01, -0.04, -0.2, 0.14,
    ])
    .expect("valid parameters")
}

/// 46 samples over 1.4 s with deterministic pseudo-noise of 1 cm/s.
fn samples() -> (Vec<f64>, Vec<f64>) {
    let m = truth();
    let t: Vec<f64> = (0..46).map(|i| i as f64 * 1.4 / 45.0).collect();
    let mut state = 12345u64;
    let v = t
        .iter()
        .map(|&s| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            m.velocity(s) + 0.02 * u
        })
        .collect();
    (t, v)
}

fn bench_fit(c: &mut Criterion) {
    let (t, v) = samples();
    let mut g = c.benchmark_group("lognormal_fit");
    // The default budget (the 100 us goal) and a converging one; 1 and 3 peak starts.
    for (starts, max_iter) in [(3usize, DEFAULT_MAX_ITER), (1, DEFAULT_MAX_ITER), (3, 300)] {
        let opts = FitOptions {
            n_starts: starts,
            max_iter,
            ..FitOptions::default()
        };
        g.bench_function(
            format!("fit_3_components_46_samples_{starts}_starts_max_iter_{max_iter}"),
            |b| b.iter(|| fit_axis(black_box(&t), black_box(&v), &opts).expect("fit")),
        );
    }
    g.finish();
}

fn bench_step(c: &mut Criterion) {
    let m = truth();
    let mut ad =
        Adapter::new([m.clone(), m.clone(), m.clone()], AdaptOptions::default()).expect("adapter");
    let goal = [0.4, 0.3, -0.05];
    let mut k = 0usize;
    c.bench_function("lognormal_online_step_lines_8_15", |b| {
        b.iter(|| {
            k = (k + 1) % 40;
            let t = 0.05 + 0.03 * k as f64;
            if k == 0 {
                ad.reset();
            }
            let v = ad.velocity(t);
            let v = [v[0] * 1.05, v[1] * 0.95, v[2]];
            let x = ad.displacement(0.0, t);
            let d = [goal[0] - x[0], goal[1] - x[1], goal[2] - x[2]];
            ad.update_sample(t, v);
            black_box(ad.update_goal(t, v, d))
        })
    });
}

criterion_group!(benches, bench_fit, bench_step);
criterion_main!(benches);
