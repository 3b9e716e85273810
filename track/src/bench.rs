//! Measured tracking rate on synthetic frames at paper resolution, for
//! `activenem bench track` and the criterion bench.

use crate::TrackParams;
use crate::error::TrackError;
use crate::pipeline::FrameTracker;
use crate::synth::{SyntheticField, circle_frame};
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::Recording;
use std::time::Instant;

/// Frames per second of the tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    /// Nodes per frame.
    pub nodes: usize,
    /// Frames in the synthetic sequence.
    pub frames: usize,
    /// Mean defects per frame.
    pub defects_per_frame: f64,
    /// Detection + cores + linking, frames per second (frames in memory).
    pub track_fps: f64,
    /// MCAP decode alone (protobuf frames from the file bytes), frames per second.
    pub decode_fps: f64,
    /// Decode and track together, frames per second.
    pub end_to_end_fps: f64,
}

/// A sequence of `n` frames on `topology` with four defects circling the
/// object (two `+1/2`, two `-1/2`) and the object at rest off centre.
pub fn bench_frames(topology: &MeshTopology, n: usize) -> Vec<proto::Frame> {
    (0..n)
        .map(|f| {
            let s = 0.02 * f as f64;
            let mut field = SyntheticField {
                object_centre: (0.3, -0.1),
                gradient: (0.2, 0.1),
                ..Default::default()
            };
            for (i, q) in [0.5, -0.5, 0.5, -0.5].into_iter().enumerate() {
                let phi = s + i as f64 * std::f64::consts::FRAC_PI_2 + 0.3;
                let rho = 1.35 + 0.05 * (i as f64);
                field
                    .defects
                    .push((0.3 + rho * phi.cos(), -0.1 + rho * phi.sin(), q));
            }
            circle_frame(topology, &field, f as f64 * 0.1, f as u64)
        })
        .collect()
}

fn track_all(
    topology: &MeshTopology,
    frames: &[proto::Frame],
    params: &TrackParams,
) -> Result<usize, TrackError> {
    let mut ft = FrameTracker::new(topology.clone(), params);
    let mut n_def = 0;
    for (i, f) in frames.iter().enumerate() {
        ft.push_frame(i as u64, f)
            .map_err(|source| TrackError::Frame {
                path: "<bench>".into(),
                index: i,
                source,
            })?;
        n_def += ft.last_defects().len();
    }
    Ok(n_def)
}

/// Measures the rate at paper resolution (`k = 3`, `n_theta = 24`, `n_r = 4`:
/// 936 nodes), each measurement repeated for at least `min_seconds`.
pub fn bench_track(min_seconds: f64) -> Result<BenchReport, TrackError> {
    let topology = MeshTopology::o_grid(3, 24, 4);
    let frames = bench_frames(&topology, 200);
    let params = TrackParams::default();
    let n_def = track_all(&topology, &frames, &params)?;
    let time = |mut f: Box<dyn FnMut() -> Result<(), TrackError> + '_>| {
        let start = Instant::now();
        let mut passes = 0usize;
        loop {
            f()?;
            passes += 1;
            let e = start.elapsed().as_secs_f64();
            if e >= min_seconds {
                return Ok::<f64, TrackError>((passes * frames.len()) as f64 / e);
            }
        }
    };
    let track_fps = time(Box::new(|| -> Result<(), TrackError> {
        track_all(&topology, &frames, &params).map(|_| ())
    }))?;
    // a real MCAP file
    let path = std::env::temp_dir().join(format!(
        "activenem-track-bench-{}-{}.mcap",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos())
    ));
    let result = (|| {
        crate::synth::write_recording(&path, "", &topology, &frames, &[])?;
        let rec = Recording::open(&path)?;
        let decode_fps = time(Box::new(|| -> Result<(), TrackError> {
            for f in rec.frames() {
                f?;
            }
            Ok(())
        }))?;
        let end_to_end_fps = time(Box::new(|| -> Result<(), TrackError> {
            let mut ft = FrameTracker::new(topology.clone(), &params);
            for (i, f) in rec.frames().enumerate() {
                ft.push_frame(i as u64, &f?)
                    .map_err(|source| TrackError::Frame {
                        path: path.clone(),
                        index: i,
                        source,
                    })?;
            }
            Ok(())
        }))?;
        Ok::<_, TrackError>((decode_fps, end_to_end_fps))
    })();
    let _ = std::fs::remove_file(&path);
    let (decode_fps, end_to_end_fps) = result?;
    Ok(BenchReport {
        nodes: topology.n_nodes(),
        frames: frames.len(),
        defects_per_frame: n_def as f64 / frames.len() as f64,
        track_fps,
        decode_fps,
        end_to_end_fps,
    })
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "track bench: {} nodes per frame, {} frames, {:.2} defects per frame",
            self.nodes, self.frames, self.defects_per_frame
        )?;
        writeln!(
            f,
            "  detection + cores + linking: {:>9.0} frames/s",
            self.track_fps
        )?;
        writeln!(
            f,
            "  MCAP decode:                 {:>9.0} frames/s",
            self.decode_fps
        )?;
        write!(
            f,
            "  decode + track:              {:>9.0} frames/s",
            self.end_to_end_fps
        )
    }
}
