//! Criterion benchmark of every closure, cold and warm, over the workload of
//! `closure::bench` (1024 `D`s, lam1 over `[1e-8, 1/2]`, all angles).
//! `cargo bench -p activenem-sim --bench closure`.

use std::hint::black_box;

use activenem_sim::closure::bench::workload;
use activenem_sim::closure::bingham::{self, BinghamParams};
use activenem_sim::closure::{Closure, ClosureKind};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

fn closures(c: &mut Criterion) {
    let work = workload(1024);
    let d11: Vec<f64> = work.iter().map(|w| w.0).collect();
    let d12: Vec<f64> = work.iter().map(|w| w.1).collect();
    let cold = vec![f64::NAN; work.len()];
    let warm: Vec<f64> = work
        .iter()
        .map(|&(_, _, l)| {
            bingham::eigen(l * (1.0 - 1e-3), f64::NAN, &BinghamParams::default())
                .map(|e| e.b)
                .unwrap_or(f64::NAN)
        })
        .collect();
    let mut g = c.benchmark_group("closure");
    g.throughput(Throughput::Elements(work.len() as u64));
    for kind in ClosureKind::ALL {
        for (label, bw) in [("cold", &cold), ("warm", &warm)] {
            g.bench_function(BenchmarkId::new(kind.name(), label), |b| {
                b.iter(|| {
                    let mut acc = 0.0;
                    for i in 0..d11.len() {
                        if let Ok(m) =
                            kind.eval(black_box(d11[i]), black_box(d12[i]), black_box(bw[i]))
                        {
                            acc += m.s.s1111 + m.dd_minus_sd.xy;
                        }
                    }
                    acc
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, closures);
criterion_main!(benches);
