//! Frames per second of defect tracking at paper resolution (k = 3,
//! n_theta = 24, n_r = 4: 936 nodes): detection + cores + linking on frames
//! in memory, and MCAP decode separately.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::recording::Recording;
use activenem_track::bench::bench_frames;
use activenem_track::synth::write_recording;
use activenem_track::{FrameTracker, TrackParams};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn tracking(c: &mut Criterion) {
    let topo = MeshTopology::o_grid(3, 24, 4);
    let frames = bench_frames(&topo, 200);
    let params = TrackParams::default();
    let mut g = c.benchmark_group("track");
    g.throughput(Throughput::Elements(frames.len() as u64));
    g.bench_function("detect+cores+link 200 frames, 936 nodes", |b| {
        b.iter(|| {
            let mut ft = FrameTracker::new(topo.clone(), &params);
            for (i, f) in frames.iter().enumerate() {
                ft.push_frame(i as u64, f).unwrap();
            }
            black_box(ft.finish().defects.len())
        })
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    write_recording(&path, "", &topo, &frames, &[]).unwrap();
    let rec = Recording::open(&path).unwrap();
    g.bench_function("mcap decode 200 frames", |b| {
        b.iter(|| black_box(rec.frames().map(|f| f.unwrap().d11.len()).sum::<usize>()))
    });
    g.finish();
    let report = activenem_track::bench::bench_track(1.0).unwrap();
    println!("bench_track(1 s): {report:?}");
}

criterion_group!(benches, tracking);
criterion_main!(benches);
