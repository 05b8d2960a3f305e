//! Writing the trace: `trace::to_csv` of the built-in 60 s `mixed-60s` (60 001 rows at
//! the default 1 ms, 32 columns), what `sbs simulate` does after the run (issue 17
//! item 4: "recording every 1 ms sample must not dominate"; docs/performance.md).
//!
//! Run: `cargo bench -p sbs-sim --bench trace`
use criterion::{criterion_group, criterion_main, Criterion};
use sbs_sim::runner::prepare;
use sbs_sim::system::Steps;
use sbs_sim::trace::to_csv;
use sbs_sim::Scenario;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mixed = prepare(&Scenario::load("mixed-60s").unwrap(), None, None).unwrap();
    let rows = mixed.run(Steps::default(), |_| {}).unwrap().rows;
    let mut g = c.benchmark_group("trace");
    g.sample_size(10);
    g.bench_function("to_csv_mixed_60s", |b| b.iter(|| black_box(to_csv(&rows).len())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
