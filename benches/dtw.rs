//! Latency of the plan-recognition hot paths (issue budgets in brackets):
//! batch OE-DTW 100 x 400 floats symmetric2 [<= 40 us through Python, so well below in Rust],
//! categorical OE-DTW 20 x 12 labels [<= 1.5 us through Python], streaming push over a
//! 400-sample reference [<= 1 us], one plan-recognizer update over 6 plans x 20 actions
//! [<= 2 us through Python].

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hrc_core::dtw::{dtw, DtwOptions, SampleRef, Series, SeriesRef, StepPattern, StreamingOeDtw};
use hrc_core::plan::{PlanLibrary, PlanRecognizer};

/// A deterministic pseudo-random series (no RNG dependency in benches).
fn series(n: usize, seed: u64) -> Vec<f64> {
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

fn bench_batch(c: &mut Criterion) {
    let q = series(100, 1);
    let r = series(400, 2);
    let mut g = c.benchmark_group("oedtw_batch");
    for step in [
        StepPattern::Symmetric2,
        StepPattern::Symmetric1,
        StepPattern::Asymmetric,
    ] {
        let opts = DtwOptions {
            step,
            open_end: true,
            ..Default::default()
        };
        g.bench_function(format!("float_100x400_{}", step.name()), |b| {
            b.iter(|| {
                dtw(
                    SeriesRef::Scalar(black_box(&q)),
                    SeriesRef::Scalar(&r),
                    opts,
                )
            })
        });
    }
    let ql: Vec<i64> = (0..20).map(|i| (i * 7 % 9) as i64).collect();
    let rl: Vec<i64> = (0..12).map(|i| (i % 9) as i64).collect();
    let opts = DtwOptions {
        open_end: true,
        ..Default::default()
    };
    g.bench_function("labels_20x12_symmetric2", |b| {
        b.iter(|| {
            dtw(
                SeriesRef::Labels(black_box(&ql)),
                SeriesRef::Labels(&rl),
                opts,
            )
        })
    });
    g.finish();
}

fn bench_stream(c: &mut Criterion) {
    let r = series(400, 3);
    let q = series(4096, 4);
    let mut s = StreamingOeDtw::new(Series::Scalar(r), StepPattern::Symmetric2, None)
        .expect("a valid reference");
    let mut k = 0usize;
    c.bench_function("oedtw_stream_push_ref400", |b| {
        b.iter(|| {
            k = (k + 1) % q.len();
            if k == 0 {
                s.reset();
            }
            s.push(SampleRef::Scalar(black_box(q[k])))
        })
    });
}

fn bench_recognizer(c: &mut Criterion) {
    let plans: Vec<(String, Vec<i64>)> = (0..6)
        .map(|g| {
            (
                format!("plan{g}"),
                (0..20).map(|i| ((i * (g + 1) + g) % 11) as i64).collect(),
            )
        })
        .collect();
    let lib = PlanLibrary::new(plans).expect("a valid library");
    let mut rec =
        PlanRecognizer::new(lib, 10.0, None, StepPattern::Symmetric2).expect("a valid recognizer");
    let mut k = 0i64;
    c.bench_function("plan_recognizer_update_6x20", |b| {
        b.iter(|| {
            k += 1;
            if k % 200 == 0 {
                rec.reset();
            }
            rec.update(black_box(k % 11)).map(|p| p[0])
        })
    });
}

criterion_group!(benches, bench_batch, bench_stream, bench_recognizer);
criterion_main!(benches);
