//! Criterion benches of RLS-PAA (eqs. 4.6–4.7) and the MSEE step (4.8)–(4.11) at the paper's
//! size: n_f = 41 features (40 hidden + bias), n_out = 9 outputs (M = 3), 369 parameters.
//! Budget: one RLS-PAA update ≤ 2 µs.

use criterion::{criterion_group, criterion_main, Criterion};
use hrc_core::rls::{KroneckerMsee, Msee, RlsPaa};
use std::hint::black_box;

const N_F: usize = 41;
const N_OUT: usize = 9;

/// Deterministic ReLU-like features: about half zero, last entry the bias 1.
fn features(seed: u64) -> Vec<Vec<f64>> {
    let mut s = seed;
    (0..64)
        .map(|_| {
            let mut phi: Vec<f64> = (0..N_F)
                .map(|_| {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let u = ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0;
                    u.max(0.0)
                })
                .collect();
            phi[N_F - 1] = 1.0;
            phi
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let phis = features(1);
    let target: Vec<f64> = (0..N_OUT).map(|i| i as f64 * 0.01).collect();
    let mut rls = RlsPaa::new(N_F, N_OUT, 0.998, 1.0, 1000.0, None, None).unwrap();
    let mut k = 0;
    c.bench_function("rls_paa_update_41x9", |b| {
        b.iter(|| {
            k = (k + 1) % phis.len();
            black_box(rls.update(black_box(&phis[k]), black_box(&target)).unwrap()[0])
        })
    });
    c.bench_function("rls_paa_predict_41x9", |b| {
        b.iter(|| black_box(rls.predict(black_box(&phis[3])).unwrap()))
    });
    let mut msee = Msee::new(N_F, N_OUT, 10).unwrap();
    let noise: Vec<f64> = (0..N_OUT * N_OUT)
        .map(|i| if i % (N_OUT + 1) == 0 { 1e-4 } else { 0.0 })
        .collect();
    c.bench_function("msee_propagate_and_predict_369", |b| {
        b.iter(|| {
            k = (k + 1) % phis.len();
            rls.update(&phis[k], &target).unwrap();
            let next = &phis[(k + 3) % phis.len()];
            black_box(
                msee.propagate_and_predict(&rls, &phis[k], &noise, Some(next))
                    .unwrap(),
            )
        })
    });
    let mut kron = KroneckerMsee::new(N_F, N_OUT, 10).unwrap();
    c.bench_function("kronecker_msee_propagate_and_predict_369", |b| {
        b.iter(|| {
            k = (k + 1) % phis.len();
            rls.update(&phis[k], &target).unwrap();
            let next = &phis[(k + 3) % phis.len()];
            black_box(
                kron.propagate_and_predict(&rls, &phis[k], &noise, Some(next))
                    .unwrap(),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
