//! A short synthetic run: a moving object, a +1/2 and a -1/2 defect closing
//! in and annihilating, and its track tables.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_track::synth::{SyntheticField, circle_frame, write_recording};
use std::path::Path;

/// Frames in the synthetic run.
pub const N_FRAMES: usize = 12;
/// The frame where the defect pair is gone.
pub const ANNIHILATION: usize = 8;
/// Object states per frame.
pub const OBJECTS_PER_FRAME: usize = 2;

/// Writes `run.mcap` (and, with `tables`, the track tables) into `dir`;
/// returns the recording's path.
pub fn synthetic_run(dir: &Path, tables: bool) -> std::path::PathBuf {
    synthetic_run_of(dir, tables, "")
}

/// As [`synthetic_run`], with `scenario` as the recorded scenario TOML.
pub fn synthetic_run_of(dir: &Path, tables: bool, scenario: &str) -> std::path::PathBuf {
    let topo = MeshTopology::o_grid(3, 12, 3);
    let centre = |t: f64| (0.05 + 0.02 * t, 0.01 * t);
    let frames: Vec<proto::Frame> = (0..N_FRAMES)
        .map(|i| {
            let t = 0.5 * i as f64;
            // the pair closes in above the object and annihilates at frame 8
            let defects = if i < ANNIHILATION {
                let half = 0.5 - 0.05 * i as f64;
                vec![(-half, 1.5, 0.5), (half, 1.5, -0.5)]
            } else {
                Vec::new()
            };
            let f = SyntheticField {
                defects,
                object_centre: centre(t),
                ..Default::default()
            };
            circle_frame(&topo, &f, t, i as u64 * 25)
        })
        .collect();
    let objects: Vec<proto::ObjectState> = (0..N_FRAMES * OBJECTS_PER_FRAME)
        .map(|j| {
            let t = 0.5 * j as f64 / OBJECTS_PER_FRAME as f64;
            let (x, y) = centre(t);
            proto::ObjectState {
                t,
                step: j as u64,
                x_o: x,
                y_o: y,
                u_x: 0.02,
                u_y: 0.01,
                ..Default::default()
            }
        })
        .collect();
    let path = dir.join("run.mcap");
    write_recording(&path, scenario, &topo, &frames, &objects).unwrap();
    if tables {
        activenem_track::track_recording(&path, dir, &activenem_track::TrackParams::default())
            .unwrap();
    }
    path
}
