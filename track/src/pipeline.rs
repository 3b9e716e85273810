//! From a recording to the four tables: `object`, `defects`, `tracks`,
//! `events`.

use crate::TrackParams;
use crate::detect::{FrameAnalyzer, FrameError};
use crate::error::TrackError;
use crate::geometry::distance_to_loop;
use crate::link::{Observation, Tracker};
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::Recording;
use activenem_schemas::staged::Staged;
use activenem_schemas::tables::{
    DefectRow, EventRow, ObjectRow, TableMeta, TrackRow, table_path, write_table_staged,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The rows of the four tables and what went wrong on the way.
#[derive(Debug, Clone, Default)]
pub struct TrackOutput {
    /// One row per frame (`u_x`, `u_y`, `omega` are NaN until
    /// [`fill_object_motion`] sets them).
    pub objects: Vec<ObjectRow>,
    /// One row per defect per frame.
    pub defects: Vec<DefectRow>,
    /// One row per track.
    pub tracks: Vec<TrackRow>,
    /// One row per event.
    pub events: Vec<EventRow>,
    /// Frames where `sum of cell charges = m_wall - m_o` failed.
    pub identity_failures: Vec<u64>,
    /// Frames with sub-cells of a charge other than `+-1/2`.
    pub other_charge_frames: Vec<u64>,
    /// Cores placed at the sub-cell centre because Newton did not converge.
    pub unrefined_cores: usize,
}

/// Detection, cores and linking, one frame at a time, with every buffer
/// reused from frame to frame.
#[derive(Debug, Clone)]
pub struct FrameTracker {
    analyzer: FrameAnalyzer,
    tracker: Tracker,
    obs: Vec<Observation>,
    out: TrackOutput,
    first_defect_row: usize,
    /// The last frame's time (-inf before the first): frames must come in
    /// increasing time.
    last_t: f64,
}

impl FrameTracker {
    /// A tracker for frames on `topology`.
    pub fn new(topology: MeshTopology, params: &TrackParams) -> Self {
        let mut analyzer = FrameAnalyzer::new(topology);
        analyzer.set_core_tolerance(params.core_tolerance);
        Self {
            analyzer,
            tracker: Tracker::new(params.clone()),
            obs: Vec::new(),
            out: TrackOutput::default(),
            first_defect_row: 0,
            last_t: f64::NEG_INFINITY,
        }
    }

    /// Adds a recorded frame as frame number `index`.
    pub fn push_frame(&mut self, index: u64, f: &proto::Frame) -> Result<(), FrameError> {
        self.push(index, f.t, (f.x_o, f.y_o), &f.x, &f.y, &f.d11, &f.d12)?;
        // the largest fluid speed, when the velocity was recorded
        let u_max = if f.u_x.is_empty() || f.u_x.len() != f.u_y.len() {
            f64::NAN
        } else {
            f.u_x
                .iter()
                .zip(&f.u_y)
                .map(|(a, b)| a.hypot(*b))
                .fold(0.0, f64::max)
        };
        if let Some(row) = self.out.objects.last_mut() {
            row.u_max = u_max;
        }
        Ok(())
    }

    /// Adds frame `index` at time `t` with object centre `x_o`, node
    /// coordinates `x`, `y` and `D11`, `D12` at the nodes.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        index: u64,
        t: f64,
        x_o: (f64, f64),
        x: &[f64],
        y: &[f64],
        d11: &[f64],
        d12: &[f64],
    ) -> Result<(), FrameError> {
        if t.is_nan() || t <= self.last_t {
            return Err(FrameError::TimeNotIncreasing {
                t,
                previous: self.last_t,
            });
        }
        self.analyzer.analyze(x, y, d11, d12)?;
        self.last_t = t;
        let found = self.analyzer.result();
        let topo = self.analyzer.topology();
        let ch = found.charges;
        if !ch.identity_holds() {
            self.out.identity_failures.push(index);
        }
        if ch.n_other > 0 {
            self.out.other_charge_frames.push(index);
        }
        self.obs.clear();
        for d in &found.defects {
            if !d.core.refined {
                self.out.unrefined_cores += 1;
            }
            self.obs.push(Observation {
                half_charge: d.half_charge,
                x: d.core.x,
                y: d.core.y,
                d_object: distance_to_loop(d.core.x, d.core.y, &topo.object_loop, x, y),
                d_wall: distance_to_loop(d.core.x, d.core.y, &topo.wall_loop, x, y),
            });
        }
        let ids = self
            .tracker
            .push(index, t, &self.obs, ch.half_o, ch.half_wall);
        self.first_defect_row = self.out.defects.len();
        for (d, &id) in found.defects.iter().zip(ids) {
            self.out.defects.push(DefectRow {
                frame: index,
                t,
                track_id: id as i64,
                charge: d.charge(),
                x: d.core.x,
                y: d.core.y,
                lam1: d.core.lam1,
                orientation: d.orientation(),
                core_converged: d.core.refined,
            });
        }
        self.out.objects.push(ObjectRow {
            frame: index,
            t,
            x: x_o.0,
            y: x_o.1,
            r: x_o.0.hypot(x_o.1),
            u_x: f64::NAN,
            u_y: f64::NAN,
            omega: f64::NAN,
            m_o: ch.m_o(),
            m_wall: ch.m_wall(),
            lam1_max: found.lam1_max,
            lam1_min: found.lam1_min,
            u_max: f64::NAN,
            n_plus: ch.n_plus,
            n_minus: ch.n_minus,
            n_other: ch.n_other,
        });
        Ok(())
    }

    /// The defect rows of the last frame pushed.
    pub fn last_defects(&self) -> &[DefectRow] {
        &self.out.defects[self.first_defect_row..]
    }

    /// The rows so far, with tracks and events.
    pub fn finish(mut self) -> TrackOutput {
        let kind = |k: Option<crate::events::EventKind>| k.map(|k| k.name().to_string());
        self.out.tracks = self
            .tracker
            .tracks()
            .iter()
            .map(|tr| TrackRow {
                id: tr.id as i64,
                charge: 0.5 * tr.half_charge as f64,
                birth_t: tr.birth_t,
                birth_frame: tr.birth_frame,
                birth_kind: kind(tr.birth_kind).unwrap_or_else(|| "initial".into()),
                death_t: tr.death_t,
                death_frame: tr.death_frame,
                death_kind: if tr.death_frame.is_some() {
                    Some(kind(tr.death_kind).unwrap_or_else(|| "unbalanced".into()))
                } else {
                    None
                },
            })
            .collect();
        self.out.events = self
            .tracker
            .events()
            .iter()
            .map(|fe| {
                let e = &fe.event;
                EventRow {
                    t: fe.t,
                    frame: fe.frame,
                    kind: e.kind.name().into(),
                    place: e.place.name().into(),
                    track_a: e.track_a.map(|i| i as i64),
                    track_b: e.track_b.map(|i| i as i64),
                    x: e.x,
                    y: e.y,
                    dm_o: 0.5 * e.dh_o as f64,
                    dm_wall: 0.5 * e.dh_wall as f64,
                    balanced: e.balanced,
                    travel: Some(e.travel).filter(|v| v.is_finite()),
                    why: e.why.map(|w| w.describe()),
                }
            })
            .collect();
        self.out
    }
}

/// Fills `u_x`, `u_y`, `omega` of the object rows: from the `/object`
/// message nearest in time to each frame, or, if there are none, from finite
/// differences of the frames' object centres (central inside, one-sided at
/// the ends; `omega` then stays NaN: it is not recoverable from centres).
pub fn fill_object_motion(rows: &mut [ObjectRow], objects: &[proto::ObjectState]) {
    if !objects.is_empty() {
        let mut sorted: Vec<&proto::ObjectState> = objects.iter().collect();
        sorted.sort_by(|a, b| a.t.total_cmp(&b.t));
        for row in rows.iter_mut() {
            let i = sorted.partition_point(|o| o.t < row.t);
            let best = [i.checked_sub(1), (i < sorted.len()).then_some(i)]
                .into_iter()
                .flatten()
                .min_by(|&a, &b| {
                    (sorted[a].t - row.t)
                        .abs()
                        .total_cmp(&(sorted[b].t - row.t).abs())
                })
                .expect("at least one object state");
            let o = sorted[best];
            row.u_x = o.u_x;
            row.u_y = o.u_y;
            row.omega = o.omega;
        }
        return;
    }
    let n = rows.len();
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let dt = rows[b].t - rows[a].t;
        let (ux, uy) = if a != b && dt != 0.0 {
            ((rows[b].x - rows[a].x) / dt, (rows[b].y - rows[a].y) / dt)
        } else {
            (f64::NAN, f64::NAN)
        };
        rows[i].u_x = ux;
        rows[i].u_y = uy;
        rows[i].omega = f64::NAN;
    }
}

/// What [`track_recording`] did.
#[derive(Debug, Clone, Default)]
pub struct TrackSummary {
    /// Frames read.
    pub n_frames: usize,
    /// Defect rows written.
    pub n_defects: usize,
    /// Tracks written.
    pub n_tracks: usize,
    /// Events written.
    pub n_events: usize,
    /// Events that do not balance charge.
    pub n_unbalanced: usize,
    /// Frames where the charge identity failed (should be empty).
    pub identity_failures: Vec<u64>,
    /// Frames with charges other than `+-1/2` (should be empty).
    pub other_charge_frames: Vec<u64>,
    /// Cores placed at sub-cell centres.
    pub unrefined_cores: usize,
    /// Warnings from reading the recording (truncation) and from tracking.
    pub warnings: Vec<String>,
    /// The tables written: object, defects, tracks, events.
    pub tables: Vec<PathBuf>,
}

/// Tracks every frame of an open recording.
pub fn track_frames(rec: &Recording, params: &TrackParams) -> Result<TrackOutput, TrackError> {
    track_frames_until(rec, params, &AtomicBool::new(false))
}

/// [`track_frames`] that stops with [`TrackError::Interrupted`] at the
/// first frame after `stop` is set (a Ctrl-C handler's flag).
pub fn track_frames_until(
    rec: &Recording,
    params: &TrackParams,
    stop: &AtomicBool,
) -> Result<TrackOutput, TrackError> {
    params.check().map_err(TrackError::Params)?;
    let topology = rec.mesh().ok_or_else(|| TrackError::NoTopology {
        path: rec.path.clone(),
    })?;
    let mut ft = FrameTracker::new(topology, params);
    for (index, frame) in rec.frames().enumerate() {
        if stop.load(Ordering::Relaxed) {
            return Err(TrackError::Interrupted {
                path: rec.path.clone(),
                index,
            });
        }
        let frame = frame?;
        ft.push_frame(index as u64, &frame)
            .map_err(|source| TrackError::Frame {
                path: rec.path.clone(),
                index,
                source,
            })?;
    }
    let mut out = ft.finish();
    fill_object_motion(&mut out.objects, &rec.objects);
    Ok(out)
}

/// Reads the recording at `path`, tracks its defects and writes the tables
/// `object`, `defects`, `tracks` and `events` to `out_dir` (created if
/// needed), each carrying the run config, the recording's SHA-256 and the
/// schema version. The four tables replace those already in `out_dir`
/// together, once all four are written: a failure (a full disk, say) leaves
/// the old ones as they were.
pub fn track_recording(
    path: &Path,
    out_dir: &Path,
    params: &TrackParams,
) -> Result<TrackSummary, TrackError> {
    track_recording_until(path, out_dir, params, &AtomicBool::new(false))
}

/// [`track_recording`] that stops with [`TrackError::Interrupted`], writing
/// nothing, once `stop` is set.
pub fn track_recording_until(
    path: &Path,
    out_dir: &Path,
    params: &TrackParams,
    stop: &AtomicBool,
) -> Result<TrackSummary, TrackError> {
    params.check().map_err(TrackError::Params)?;
    let rec = Recording::open(path)?;
    let out = track_frames_until(&rec, params, stop)?;
    std::fs::create_dir_all(out_dir).map_err(|source| TrackError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut meta = TableMeta::new(rec.config.scenario_toml.clone(), rec.sha256.clone());
    meta.extra.push(("writer".into(), "activenem-track".into()));
    meta.extra
        .push(("source_path".into(), path.display().to_string()));
    let tables = vec![
        table_path::<ObjectRow>(out_dir),
        table_path::<DefectRow>(out_dir),
        table_path::<TrackRow>(out_dir),
        table_path::<EventRow>(out_dir),
    ];
    let mut staged = Staged::new();
    write_table_staged(&mut staged, &tables[0], &out.objects, &meta)?;
    write_table_staged(&mut staged, &tables[1], &out.defects, &meta)?;
    write_table_staged(&mut staged, &tables[2], &out.tracks, &meta)?;
    write_table_staged(&mut staged, &tables[3], &out.events, &meta)?;
    if stop.load(Ordering::Relaxed) {
        return Err(TrackError::Interrupted {
            path: rec.path.clone(),
            index: out.objects.len(),
        });
    }
    staged
        .commit()
        .map_err(|(path, source)| TrackError::Io { path, source })?;
    let mut warnings = rec.warnings.clone();
    if !out.identity_failures.is_empty() {
        warnings.push(format!(
            "the charge identity sum(cells) = m_wall - m_o fails on {} frames (first: {})",
            out.identity_failures.len(),
            out.identity_failures[0]
        ));
    }
    if !out.other_charge_frames.is_empty() {
        warnings.push(format!(
            "charges other than +-1/2 on {} frames (first: {})",
            out.other_charge_frames.len(),
            out.other_charge_frames[0]
        ));
    }
    let n_unbalanced = out.events.iter().filter(|e| !e.balanced).count();
    if n_unbalanced > 0 {
        warnings.push(format!("{n_unbalanced} events do not balance charge"));
    }
    Ok(TrackSummary {
        n_frames: out.objects.len(),
        n_defects: out.defects.len(),
        n_tracks: out.tracks.len(),
        n_events: out.events.len(),
        n_unbalanced,
        identity_failures: out.identity_failures,
        other_charge_frames: out.other_charge_frames,
        unrefined_cores: out.unrefined_cores,
        warnings,
        tables,
    })
}

impl std::fmt::Display for TrackSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "tracked {} frames: {} defect observations in {} tracks, {} events ({} unbalanced)",
            self.n_frames, self.n_defects, self.n_tracks, self.n_events, self.n_unbalanced
        )?;
        if !self.identity_failures.is_empty() {
            write!(
                f,
                "; charge identity FAILED on {} frames",
                self.identity_failures.len()
            )?;
        }
        if self.unrefined_cores > 0 {
            write!(f, "; {} cores at sub-cell centres", self.unrefined_cores)?;
        }
        for w in &self.warnings {
            write!(f, "\nwarning: {w}")?;
        }
        Ok(())
    }
}
