//! The replay itself: a [`Run`] logged to a Rerun recording stream (a `.rrd`
//! file or a spawned viewer), and [`inspect_rrd`], which reads a `.rrd` back
//! with Rerun's own decoder.
//!
//! Entities (all spatial ones in the plane `z = 0`, drawn in 3D views):
//!
//! | entity | what | when |
//! |---|---|---|
//! | `world` | view coordinates: X right, Y up, Z towards the viewer | static |
//! | `world/container` | wall outline (line strip) | static |
//! | `world/fluid/lam1` | fluid mesh coloured by lam1, black 0 to green 0.5 | triangles static, positions and colours per frame |
//! | `world/fluid/director_angle` | the same mesh coloured by director angle (cyclic over pi) | as above |
//! | `world/fluid/director` | director segments on decimated nodes | per frame |
//! | `world/object/outline` | object surface | per frame |
//! | `world/object/velocity` | velocity arrow (scaled, labelled with U) | per frame |
//! | `world/object/trajectory` | object centre so far | per frame |
//! | `world/defects` | `+` / `-` points, labelled with track ids | per frame (tables) |
//! | `world/defects/tracks` | each live track's recent path | per frame (tables) |
//! | `world/events` | event markers, labelled with their kind | at event frames (tables) |
//! | `events` | text log of the events | at event frames (tables) |
//! | `plots/r_o`, `plots/U` | distance from the container centre, speed | per object state |
//! | `plots/lam1_max` | largest lam1 | per frame |
//! | `plots/m_o`, `plots/defects/plus`, `plots/defects/minus` | object charge, defect counts | per frame (tables) |
//!
//! Timelines: `time` (simulated time, shown as seconds) and `frame` (frame
//! index in the recording).

use crate::input::{Run, ViewError};
use crate::scene::{self, Vec3};
use re_sdk::RecordingStream;
use re_sdk::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial3DView, TextLogView, TimePanel, TimeSeriesView,
    Vertical,
};
use re_sdk::log::TimeColumn;
use re_sdk_types::archetypes::{
    Arrows3D, LineStrips3D, Mesh3D, Points3D, Scalars, SeriesLines, TextLog, ViewCoordinates,
};
use re_sdk_types::components::{Color, Radius};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The timeline of simulated time.
pub const TIME: &str = "time";
/// The timeline of frame indices.
pub const FRAME: &str = "frame";

/// Where the replay goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Sink {
    /// Write a `.rrd` file.
    Save(PathBuf),
    /// Spawn the `rerun` viewer (from PATH) and stream to it.
    Spawn,
}

/// Knobs of the replay; the defaults suit the shipped scenarios.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewOptions {
    /// Director segments on every `director_stride`-th node, angularly and
    /// radially.
    pub director_stride: usize,
    /// Frames of history drawn for each live defect track.
    pub track_trail: usize,
    /// Most points of the object's trajectory drawn at one time (older
    /// points are thinned evenly).
    pub trajectory_points: usize,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            director_stride: 2,
            track_trail: 200,
            trajectory_points: 500,
        }
    }
}

/// What a replay wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplaySummary {
    /// Frames logged.
    pub n_frames: usize,
    /// Object states logged (time series r_o and U).
    pub n_object_states: usize,
    /// Defect rows logged (0 without tables).
    pub n_defects: usize,
    /// Events logged (0 without tables).
    pub n_events: usize,
    /// Entity paths logged, sorted.
    pub entities: Vec<String>,
    /// The `.rrd` written and its size in bytes, when saving.
    pub saved: Option<(PathBuf, u64)>,
    /// Wall time of the replay, seconds.
    pub seconds: f64,
}

impl std::fmt::Display for ReplaySummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} frames, {} object states, {} defects, {} events, {} entities in {:.1} s",
            self.n_frames,
            self.n_object_states,
            self.n_defects,
            self.n_events,
            self.entities.len(),
            self.seconds
        )?;
        if let Some((p, bytes)) = &self.saved {
            write!(
                f,
                "\nwrote {} ({:.1} MB); open it with `rerun {}`",
                p.display(),
                *bytes as f64 / 1e6,
                p.display()
            )?;
        }
        Ok(())
    }
}

fn rr<E: std::fmt::Display>(e: E) -> ViewError {
    ViewError::Rerun(e.to_string())
}

/// The viewer layout: the fluid coloured by lam1 and by director angle side
/// by side with the time series (and the event log with tables).
pub fn blueprint(with_tables: bool) -> Blueprint {
    let spatial = |name: &str, hide: &str| -> ContainerLike {
        Spatial3DView::new(name)
            .with_origin("/world")
            .with_contents(["+ /world/**".to_string(), format!("- {hide}")])
            .into()
    };
    let series = |name: &str, origin: &str| -> ContainerLike {
        TimeSeriesView::new(name).with_origin(origin).into()
    };
    let mut plots = vec![
        series("r_o", "/plots/r_o"),
        series("U", "/plots/U"),
        series("max lam1", "/plots/lam1_max"),
    ];
    if with_tables {
        plots.push(series("m_o", "/plots/m_o"));
        plots.push(series("defects", "/plots/defects"));
        plots.push(TextLogView::new("events").with_origin("/events").into());
    }
    // The viewer opens at the end of the run (the outcome, with the
    // defects of the last frame), on the simulated-time timeline.
    let time = TimePanel::new()
        .with_timeline(TIME)
        .with_play_state(re_sdk::blueprint::components::PlayState::Following);
    Blueprint::new(Horizontal::new([
        Vertical::new([
            spatial("lam1", "/world/fluid/director_angle"),
            spatial("director angle", "/world/fluid/lam1"),
        ])
        .into(),
        Vertical::new(plots).into(),
    ]))
    .with_time_panel(time)
}

/// How long one round of [`flush_to_file`] waits.
const FLUSH_ROUND: std::time::Duration = std::time::Duration::from_secs(5);

/// Flushes `rec` into the file `path` its sink writes. Rerun's file writer
/// thread ends on a failed write (a full disk), and a flush without a
/// deadline then waits for it forever: so the flush waits in rounds of
/// [`FLUSH_ROUND`], and goes on only while the file still grows.
fn flush_to_file(rec: &re_sdk::RecordingStream, path: &std::path::Path) -> Result<(), String> {
    let mut last = None;
    loop {
        match rec.flush_with_timeout(FLUSH_ROUND) {
            Ok(()) => return Ok(()),
            Err(re_sdk::sink::SinkFlushError::Timeout) => {
                let len = std::fs::metadata(path).map(|m| m.len()).ok();
                if len == last {
                    return Err(format!(
                        "the file stopped growing at {} bytes for {} s",
                        len.unwrap_or(0),
                        FLUSH_ROUND.as_secs()
                    ));
                }
                last = len;
            }
            Err(e) => return Err(e.to_string()),
        }
    }
}

/// Replays `run` into `sink`: see the module docs for what is logged.
pub fn replay(run: &Run, sink: &Sink, opts: &ViewOptions) -> Result<ReplaySummary, ViewError> {
    let start = Instant::now();
    let name = if run.recording.config.scenario_name.is_empty() {
        "activenem run".to_string()
    } else {
        run.recording.config.scenario_name.clone()
    };
    let builder = re_sdk::RecordingStreamBuilder::new("activenem")
        .recording_name(name)
        .with_blueprint(blueprint(run.tables.is_some()));
    // A saved replay goes to a temporary name and replaces `path` only once
    // it is complete (docs/reliability.md).
    let tmp = match sink {
        Sink::Save(path) => Some(activenem_schemas::staged::temporary_path(path)),
        Sink::Spawn => None,
    };
    let rec = match (sink, &tmp) {
        (Sink::Save(path), Some(tmp)) => builder.save(tmp).map_err(|e| {
            // the file may have been created before the failing write
            let _ = std::fs::remove_file(tmp);
            ViewError::Output {
                path: path.clone(),
                message: format!("cannot write the Rerun recording: {e}"),
            }
        })?,
        _ => builder.spawn().map_err(|e| {
            ViewError::Rerun(format!(
                "could not spawn the viewer ({e}); is `rerun` on PATH? \
                 (`pip install rerun-sdk==0.36.3` or `cargo install rerun-cli --version 0.36.3`), \
                 or write a file with --save run.rrd"
            ))
        })?,
    };
    // Only our timelines: no wall-clock `log_time` or `log_tick`.
    rec.set_log_time_enabled(false);
    rec.set_log_tick_enabled(false);
    let logged = log_run(&rec, run, opts).and_then(|s| {
        let flushed = match &tmp {
            Some(t) => flush_to_file(&rec, t),
            None => rec.flush_blocking().map_err(|e| e.to_string()),
        };
        flushed.map_err(|e| match sink {
            Sink::Save(path) => ViewError::Output {
                path: path.clone(),
                message: format!(
                    "the Rerun recording could not be completed ({e}: a write failed, \
                     a full disk?); the old file, if any, is untouched"
                ),
            },
            Sink::Spawn => ViewError::Rerun(e),
        })?;
        Ok(s)
    });
    if logged.is_err() && tmp.is_some() {
        // Dropping the stream flushes once more without a deadline, which
        // never returns when the file writer has ended (above); the process
        // is about to exit with the error, so its threads are left to end
        // with it.
        std::mem::forget(rec);
    } else {
        drop(rec);
    }
    let mut summary = match logged {
        Ok(s) => s,
        Err(e) => {
            if let Some(t) = &tmp {
                let _ = std::fs::remove_file(t);
            }
            return Err(e);
        }
    };
    if let (Sink::Save(path), Some(tmp)) = (sink, &tmp) {
        // Rerun's file sink reports a failed write (a full disk) only in
        // its log: the file is read back with Rerun's decoder, and replaces
        // `path` only if it holds every frame logged.
        let frames = inspect_rrd(tmp).map(|c| c.time_points.get(FRAME).map_or(0, BTreeSet::len));
        if frames.as_ref().ok() != Some(&summary.n_frames) {
            let _ = std::fs::remove_file(tmp);
            return Err(ViewError::Output {
                path: path.clone(),
                message: format!(
                    "the Rerun recording written does not read back complete ({}; a full \
                     disk?); the old file, if any, is untouched",
                    match frames {
                        Ok(n) => format!("{n} of {} frames", summary.n_frames),
                        Err(e) => e.to_string(),
                    }
                ),
            });
        }
        let out = |e: std::io::Error| ViewError::Output {
            path: path.clone(),
            message: e.to_string(),
        };
        std::fs::rename(tmp, path).map_err(out)?;
        let bytes = std::fs::metadata(path).map_err(out)?.len();
        summary.saved = Some((path.clone(), bytes));
    }
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// Points of `defects`/`events` rows grouped by frame.
/// Rows without a frame (in-situ observations between frames, events after
/// the last frame) are left out: the replay steps through frames.
fn by_frame<T>(rows: &[T], frame: impl Fn(&T) -> Option<u64>) -> HashMap<u64, Vec<&T>> {
    let mut m: HashMap<u64, Vec<&T>> = HashMap::new();
    for r in rows {
        if let Some(f) = frame(r) {
            m.entry(f).or_default().push(r);
        }
    }
    m
}

const PLUS: [u8; 4] = [230, 60, 50, 255];
const MINUS: [u8; 4] = [60, 120, 240, 255];
const OBJECT: [u8; 4] = [255, 255, 255, 255];
const WALL: [u8; 4] = [200, 200, 200, 255];
const DIRECTOR: [u8; 4] = [255, 255, 255, 200];
const EVENT: [u8; 4] = [255, 200, 0, 255];

fn lift(p: Vec3, z: f32) -> Vec3 {
    [p[0], p[1], z]
}

/// A stream and the entities logged to it.
struct Logger<'a> {
    rec: &'a RecordingStream,
    entities: BTreeSet<String>,
}

impl Logger<'_> {
    fn log(
        &mut self,
        entity: &str,
        arch: &dyn re_sdk::AsComponents,
        is_static: bool,
    ) -> Result<(), ViewError> {
        self.entities.insert(entity.to_string());
        if is_static {
            self.rec.log_static(entity, arch).map_err(rr)
        } else {
            self.rec.log(entity, arch).map_err(rr)
        }
    }

    /// A scalar time series, sent as columns.
    fn series(
        &mut self,
        entity: &str,
        times: &[f64],
        frames: &[i64],
        values: &[f64],
    ) -> Result<(), ViewError> {
        self.entities.insert(entity.to_string());
        let columns = Scalars::new(values.iter().copied())
            .columns_of_unit_batches()
            .map_err(rr)?;
        self.rec
            .send_columns(
                entity,
                [
                    TimeColumn::new_duration_secs(TIME, times.iter().copied()),
                    TimeColumn::new_sequence(FRAME, frames.iter().copied()),
                ],
                columns,
            )
            .map_err(rr)
    }
}

/// Logs `run` to an open stream (any sink); [`replay`] opens the stream.
pub fn log_run(
    rec: &RecordingStream,
    run: &Run,
    opts: &ViewOptions,
) -> Result<ReplaySummary, ViewError> {
    let path = &run.recording.path;
    let mesh = &run.mesh;
    let object_radius = run
        .recording
        .topology
        .as_ref()
        .map_or(1.0, |t| t.object_radius)
        .max(1e-6);
    let mut out = Logger {
        rec,
        entities: BTreeSet::new(),
    };

    // X right, Y up, Z towards the viewer: the plane z = 0 faces the camera.
    out.log("world", &ViewCoordinates::RIGHT_HAND_Y_UP(), true)?;
    // Static: the triangles of both fluid meshes.
    let tris = scene::triangles(mesh);
    for entity in ["world/fluid/lam1", "world/fluid/director_angle"] {
        out.log(
            entity,
            &Mesh3D::update_fields().with_triangle_indices(tris.iter().copied()),
            true,
        )?;
    }
    let series_style = |name: &str, colour: [u8; 4]| {
        SeriesLines::new()
            .with_names([name])
            .with_colors([Color::from(colour)])
    };
    out.log("plots/r_o", &series_style("r_o", OBJECT), true)?;
    out.log("plots/U", &series_style("|U|", OBJECT), true)?;
    out.log(
        "plots/lam1_max",
        &series_style("max lam1", [0, 255, 0, 255]),
        true,
    )?;

    // Objects, in time order, for the velocity arrow.
    let mut objects: Vec<&activenem_schemas::proto::ObjectState> =
        run.recording.objects.iter().collect();
    objects.sort_by(|a, b| a.t.total_cmp(&b.t));
    let u_max = objects
        .iter()
        .map(|o| scene::object_series(o).1)
        .filter(|u| u.is_finite())
        .fold(0.0, f64::max);
    // The largest speed of the run is drawn as an arrow of one object radius.
    let arrow_scale = if u_max > 0.0 {
        object_radius / u_max
    } else {
        0.0
    };

    let tables = run.tables.as_ref();
    let defects = tables.map(|t| by_frame(&t.defects, |d| d.frame));
    let events = tables.map(|t| by_frame(&t.events, |e| e.frame));
    let mut trails: BTreeMap<i64, Vec<Vec3>> = BTreeMap::new();
    let mut events_shown = false;

    let mut director_nodes = Vec::new();
    let mut segment = 0.0;
    let mut frame_times = Vec::with_capacity(run.recording.n_frames);
    let mut centres: Vec<Vec3> = Vec::new();
    let mut lam1_max = Vec::with_capacity(run.recording.n_frames);
    let mut next_object = 0usize;
    let mut n_defects = 0usize;
    let mut n_events = 0usize;

    for (index, frame) in run.recording.frames().enumerate() {
        let frame = frame?;
        scene::check_frame(mesh, &frame).map_err(|message| ViewError::Frame {
            path: path.clone(),
            index,
            message,
        })?;
        if index == 0 {
            director_nodes = scene::decimated_nodes(mesh, opts.director_stride);
            segment = scene::default_segment(mesh, &frame, opts.director_stride);
        }
        let s = scene::frame_scene(mesh, &frame, &director_nodes, segment);
        rec.set_time_sequence(FRAME, index as i64);
        rec.set_duration_secs(TIME, frame.t);
        frame_times.push(frame.t);
        lam1_max.push(s.lam1_max);

        if index == 0 {
            out.log(
                "world/container",
                &LineStrips3D::new([s.wall_outline.iter().map(|&p| lift(p, 2e-3))])
                    .with_colors([Color::from(WALL)])
                    .with_radii([Radius::new_ui_points(1.5)]),
                true,
            )?;
        }
        for (entity, colours) in [
            ("world/fluid/lam1", &s.lam1_colours),
            ("world/fluid/director_angle", &s.angle_colours),
        ] {
            out.log(
                entity,
                &Mesh3D::update_fields()
                    .with_vertex_positions(s.positions.iter().copied())
                    .with_vertex_colors(colours.iter().map(|&c| Color::from(c))),
                false,
            )?;
        }
        out.log(
            "world/fluid/director",
            &LineStrips3D::new(
                s.director
                    .iter()
                    .map(|seg| [lift(seg[0], 1e-3), lift(seg[1], 1e-3)]),
            )
            .with_colors([Color::from(DIRECTOR)])
            .with_radii([Radius::new_ui_points(0.75)]),
            false,
        )?;
        out.log(
            "world/object/outline",
            &LineStrips3D::new([s.object_outline.iter().map(|&p| lift(p, 2e-3))])
                .with_colors([Color::from(OBJECT)])
                .with_radii([Radius::new_ui_points(1.5)]),
            false,
        )?;
        let centre = [s.centre[0] as f32, s.centre[1] as f32, 3e-3];
        centres.push(centre);
        out.log(
            "world/object/trajectory",
            &LineStrips3D::new([scene::thinned(&centres, opts.trajectory_points)])
                .with_colors([Color::from([255, 160, 0, 255])])
                .with_radii([Radius::new_ui_points(1.0)]),
            false,
        )?;
        // The object state at or just before this frame.
        while next_object + 1 < objects.len() && objects[next_object + 1].t <= frame.t {
            next_object += 1;
        }
        if let Some(o) = objects.get(next_object) {
            let u = scene::object_series(o).1;
            out.log(
                "world/object/velocity",
                &Arrows3D::from_vectors([[
                    (arrow_scale * o.u_x) as f32,
                    (arrow_scale * o.u_y) as f32,
                    0.0,
                ]])
                .with_origins([[o.x_o as f32, o.y_o as f32, 3e-3]])
                .with_colors([Color::from([255, 160, 0, 255])])
                .with_labels([format!("U = {u:.3e}")]),
                false,
            )?;
        }

        if let Some(defects) = &defects {
            let here = defects.get(&(index as u64)).map_or(&[][..], Vec::as_slice);
            n_defects += here.len();
            let points: Vec<Vec3> = here
                .iter()
                .map(|d| [d.x as f32, d.y as f32, 4e-3])
                .collect();
            out.log(
                "world/defects",
                &Points3D::new(points.iter().copied())
                    .with_colors(
                        here.iter()
                            .map(|d| Color::from(if d.charge > 0.0 { PLUS } else { MINUS })),
                    )
                    .with_labels(here.iter().map(|d| {
                        format!("{}{}", if d.charge > 0.0 { "+" } else { "-" }, d.track_id)
                    }))
                    .with_radii([Radius::new_ui_points(5.0)]),
                false,
            )?;
            let live: BTreeSet<i64> = here.iter().map(|d| d.track_id).collect();
            for (d, p) in here.iter().zip(&points) {
                let trail = trails.entry(d.track_id).or_default();
                trail.push(*p);
                if trail.len() > opts.track_trail.max(2) {
                    trail.remove(0);
                }
            }
            trails.retain(|id, _| live.contains(id));
            let charge_of: HashMap<i64, f64> =
                here.iter().map(|d| (d.track_id, d.charge)).collect();
            out.log(
                "world/defects/tracks",
                &LineStrips3D::new(trails.values().cloned())
                    .with_colors(trails.keys().map(|id| {
                        Color::from(if charge_of.get(id).copied().unwrap_or(0.0) > 0.0 {
                            PLUS
                        } else {
                            MINUS
                        })
                    }))
                    .with_radii([Radius::new_ui_points(1.0)]),
                false,
            )?;
        }
        if let Some(events) = &events {
            let here = events.get(&(index as u64)).map_or(&[][..], Vec::as_slice);
            if !here.is_empty() || events_shown {
                out.log(
                    "world/events",
                    &Points3D::new(here.iter().map(|e| [e.x as f32, e.y as f32, 5e-3]))
                        .with_colors([Color::from(EVENT)])
                        .with_labels(here.iter().map(|e| e.kind.clone()))
                        .with_radii([Radius::new_ui_points(8.0)]),
                    false,
                )?;
            }
            events_shown = !here.is_empty();
            for e in here {
                n_events += 1;
                let tracks = match (e.track_a, e.track_b) {
                    (Some(a), Some(b)) => format!(", tracks {a} and {b}"),
                    (Some(a), None) | (None, Some(a)) => format!(", track {a}"),
                    (None, None) => String::new(),
                };
                let level = if e.balanced { "INFO" } else { "WARN" };
                out.log(
                    "events",
                    &TextLog::new(format!(
                        "t = {:.2}: {} at the {} ({:.3}, {:.3}){tracks}; dm_o = {}, dm_wall = {}",
                        e.t, e.kind, e.place, e.x, e.y, e.dm_o, e.dm_wall
                    ))
                    .with_level(level),
                    false,
                )?;
            }
        }
    }
    let n_frames = frame_times.len();
    if n_frames == 0 {
        return Err(ViewError::NoFrames { path: path.clone() });
    }

    // Time series, sent as columns.
    let frame_indices: Vec<i64> = (0..n_frames as i64).collect();
    out.series("plots/lam1_max", &frame_times, &frame_indices, &lam1_max)?;
    if objects.is_empty() {
        // No object states: r_o from the frames' object centres.
        let r: Vec<f64> = centres
            .iter()
            .map(|c| f64::from(c[0]).hypot(f64::from(c[1])))
            .collect();
        out.series("plots/r_o", &frame_times, &frame_indices, &r)?;
    } else {
        let t: Vec<f64> = objects.iter().map(|o| o.t).collect();
        let f: Vec<i64> = t
            .iter()
            .map(|&t| scene::frame_index_at(&frame_times, t) as i64)
            .collect();
        let (r, u): (Vec<f64>, Vec<f64>) = objects.iter().map(|o| scene::object_series(o)).unzip();
        out.series("plots/r_o", &t, &f, &r)?;
        out.series("plots/U", &t, &f, &u)?;
    }
    if let Some(tables) = tables
        && !tables.object.is_empty()
    {
        let t: Vec<f64> = tables.object.iter().map(|o| o.t).collect();
        let f: Vec<i64> = tables.object.iter().map(|o| o.frame as i64).collect();
        let col = |g: &dyn Fn(&activenem_schemas::tables::ObjectRow) -> f64| -> Vec<f64> {
            tables.object.iter().map(g).collect()
        };
        out.series("plots/m_o", &t, &f, &col(&|o| o.m_o))?;
        out.series("plots/defects/plus", &t, &f, &col(&|o| f64::from(o.n_plus)))?;
        out.series(
            "plots/defects/minus",
            &t,
            &f,
            &col(&|o| f64::from(o.n_minus)),
        )?;
        out.log("plots/m_o", &series_style("m_o", OBJECT), true)?;
        out.log("plots/defects/plus", &series_style("+1/2", PLUS), true)?;
        out.log("plots/defects/minus", &series_style("-1/2", MINUS), true)?;
    }
    Ok(ReplaySummary {
        n_frames,
        n_object_states: objects.len(),
        n_defects,
        n_events,
        entities: out.entities.into_iter().collect(),
        saved: None,
        seconds: 0.0,
    })
}

/// What a `.rrd` file holds, as Rerun's decoder reads it back.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrdContents {
    /// Entity paths of the recording (not the blueprint), without the
    /// leading `/` and without Rerun's own `__properties`.
    pub entities: BTreeSet<String>,
    /// Entities with static data.
    pub static_entities: BTreeSet<String>,
    /// The distinct time points of each timeline (raw values: nanoseconds
    /// for `time`, indices for `frame`).
    pub time_points: BTreeMap<String, BTreeSet<i64>>,
    /// Chunks of the recording.
    pub n_chunks: usize,
    /// Whether a blueprint (viewer layout) is in the file.
    pub has_blueprint: bool,
}

/// Reads a `.rrd` with Rerun's decoder (`re_log_encoding`) and lists its
/// entities and time points.
pub fn inspect_rrd(path: &Path) -> Result<RrdContents, ViewError> {
    let err = |message: String| ViewError::Output {
        path: path.to_path_buf(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let decoder = re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file));
    let mut out = RrdContents::default();
    for msg in decoder {
        let msg = msg.map_err(|e| err(format!("not a readable .rrd: {e}")))?;
        match msg {
            re_sdk::log::LogMsg::ArrowMsg(store, arrow) => {
                if store.is_blueprint() {
                    out.has_blueprint = true;
                    continue;
                }
                let chunk = re_sdk::log::Chunk::from_arrow_msg(&arrow)
                    .map_err(|e| err(format!("undecodable chunk: {e}")))?;
                let entity = chunk.entity_path().to_string();
                let entity = entity.trim_start_matches('/').to_string();
                if entity.starts_with("__") {
                    continue;
                }
                out.n_chunks += 1;
                if chunk.is_static() {
                    out.static_entities.insert(entity.clone());
                }
                for (name, column) in chunk.timelines() {
                    out.time_points
                        .entry(name.to_string())
                        .or_default()
                        .extend(column.times_raw().iter().copied());
                }
                out.entities.insert(entity);
            }
            re_sdk::log::LogMsg::SetStoreInfo(info) => {
                if info.info.store_id.is_blueprint() {
                    out.has_blueprint = true;
                }
            }
            re_sdk::log::LogMsg::BlueprintActivationCommand(_) => out.has_blueprint = true,
        }
    }
    Ok(out)
}
