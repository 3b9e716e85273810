//! From a recording to the four tables: `object`, `defects`, `tracks`,
//! `events`.

use crate::TrackParams;
use crate::detect::{FrameError, charge};
use crate::error::TrackError;
use crate::link::{Observation, Tracker};
use crate::observe::DefectObserver;
use activenem_schemas::field::FieldView;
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
    /// One row per defect per observation (frames and in-situ ones).
    pub defects: Vec<DefectRow>,
    /// One row per track.
    pub tracks: Vec<TrackRow>,
    /// One row per event.
    pub events: Vec<EventRow>,
    /// Frames where `sum of cell charges = m_wall - m_o` failed.
    pub identity_failures: Vec<u64>,
    /// Frames with sub-cells of a charge other than `+-1/2`.
    pub other_charge_frames: Vec<u64>,
    /// Steps of in-situ observations between frames where the identity
    /// failed or a charge other than `+-1/2` was found.
    pub observation_failures: Vec<u64>,
    /// Cores placed at the sub-cell centre because Newton did not converge.
    pub unrefined_cores: usize,
    /// In-situ observations linked between frames.
    pub n_in_situ: usize,
}

/// Detection, cores and linking, one observation at a time (frames, and
/// the in-situ observations of `/defects` between them, in step order),
/// with every buffer reused from one to the next.
#[derive(Debug, Clone)]
pub struct FrameTracker {
    observer: DefectObserver,
    tracker: Tracker,
    obs: Vec<Observation>,
    out: TrackOutput,
    first_defect_row: usize,
    /// The last observation's time (-inf before the first): observations
    /// must come in increasing time.
    last_t: f64,
    /// Observations linked so far (the tracker's index).
    linked: u64,
    /// The frame of each event so far (None: no frame since it).
    event_frames: Vec<Option<u64>>,
    /// The first and last frame each track is seen in.
    track_frames: Vec<(Option<u64>, Option<u64>)>,
}

impl FrameTracker {
    /// A tracker for frames on `topology`.
    pub fn new(topology: MeshTopology, params: &TrackParams) -> Self {
        Self {
            observer: DefectObserver::new(topology, params.core_tolerance),
            tracker: Tracker::new(params.clone()),
            obs: Vec::new(),
            out: TrackOutput::default(),
            first_defect_row: 0,
            last_t: f64::NEG_INFINITY,
            linked: 0,
            event_frames: Vec::new(),
            track_frames: Vec::new(),
        }
    }

    /// Adds a recorded frame as frame number `index`.
    pub fn push_frame(&mut self, index: u64, f: &proto::Frame) -> Result<(), FrameError> {
        self.push(index, &FieldView::of_frame(f))?;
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

    /// Adds the field `f` as frame number `index`.
    pub fn push(&mut self, index: u64, f: &FieldView<'_>) -> Result<(), FrameError> {
        let (t, x_o) = (f.t, f.x_o);
        self.check_time(t)?;
        // a copy (a few defects): `link` takes all of `self`
        let o = self.observer.observe(f)?.clone();
        if !o.identity_holds {
            self.out.identity_failures.push(index);
        }
        if o.n_other > 0 {
            self.out.other_charge_frames.push(index);
        }
        self.link(Some(index), &o);
        self.out.objects.push(ObjectRow {
            frame: index,
            t,
            x: x_o.0,
            y: x_o.1,
            r: x_o.0.hypot(x_o.1),
            u_x: f64::NAN,
            u_y: f64::NAN,
            omega: f64::NAN,
            m_o: charge(o.half_o, o.isotropic),
            m_wall: charge(o.half_wall, o.isotropic),
            lam1_max: o.lam1_max,
            lam1_min: o.lam1_min,
            u_max: f64::NAN,
            n_plus: o.n_plus,
            n_minus: o.n_minus,
            n_other: o.n_other,
            f_x: None,
            f_y: None,
        });
        Ok(())
    }

    /// Adds an in-situ observation (a `/defects` message) between frames.
    pub fn push_observation(&mut self, o: &proto::DefectObservation) -> Result<(), FrameError> {
        self.check_time(o.t)?;
        if !o.identity_holds || o.n_other > 0 {
            self.out.observation_failures.push(o.step);
        }
        self.out.n_in_situ += 1;
        self.link(None, o);
        Ok(())
    }

    fn check_time(&mut self, t: f64) -> Result<(), FrameError> {
        if t.is_nan() || t <= self.last_t {
            return Err(FrameError::TimeNotIncreasing {
                t,
                previous: self.last_t,
            });
        }
        self.last_t = t;
        Ok(())
    }

    /// Links one observation, at frame `frame` or between frames; one
    /// without a director ends the live tracks (see [`Tracker::lose_director`]).
    fn link(&mut self, frame: Option<u64>, o: &proto::DefectObservation) {
        self.obs.clear();
        for d in &o.defects {
            if !d.converged {
                self.out.unrefined_cores += 1;
            }
            self.obs.push(Observation {
                half_charge: d.half_charge,
                x: d.x,
                y: d.y,
                d_object: d.d_object,
                d_wall: d.d_wall,
            });
        }
        let ids: &[usize] = if o.isotropic {
            // no director (and no defects): the live tracks end at the last
            // observation
            self.tracker.lose_director();
            &[]
        } else {
            self.tracker
                .push(self.linked, o.t, &self.obs, o.half_o, o.half_wall)
        };
        self.linked += 1;
        self.first_defect_row = self.out.defects.len();
        let step = Some(o.step);
        for (d, &id) in o.defects.iter().zip(ids) {
            self.out.defects.push(DefectRow {
                frame,
                t: o.t,
                track_id: id as i64,
                charge: 0.5 * f64::from(d.half_charge),
                x: d.x,
                y: d.y,
                lam1: d.lam1,
                orientation: (d.half_charge == 1).then_some(d.orientation),
                core_converged: d.converged,
                step,
            });
            if self.track_frames.len() <= id {
                self.track_frames.resize(id + 1, (None, None));
            }
            if let Some(f) = frame {
                let tf = &mut self.track_frames[id];
                tf.0 = tf.0.or(Some(f));
                tf.1 = Some(f);
            }
        }
        let n_events = self.tracker.events().len();
        self.event_frames.resize(n_events, None);
        if let Some(f) = frame {
            for e in self.event_frames.iter_mut().rev() {
                if e.is_some() {
                    break;
                }
                *e = Some(f);
            }
        }
    }

    /// The defect rows of the last observation pushed.
    pub fn last_defects(&self) -> &[DefectRow] {
        &self.out.defects[self.first_defect_row..]
    }

    /// The rows so far, with tracks and events.
    pub fn finish(mut self) -> TrackOutput {
        let kind = |k: Option<crate::events::EventKind>| k.map(|k| k.name().to_string());
        let frames = &self.track_frames;
        self.out.tracks = self
            .tracker
            .tracks()
            .iter()
            .map(|tr| {
                let (first, last) = frames.get(tr.id).copied().unwrap_or((None, None));
                TrackRow {
                    id: tr.id as i64,
                    charge: 0.5 * tr.half_charge as f64,
                    birth_t: tr.birth_t,
                    birth_frame: first,
                    birth_kind: kind(tr.birth_kind).unwrap_or_else(|| "initial".into()),
                    death_t: tr.death_t,
                    death_frame: tr.death_frame.and(last),
                    death_kind: if tr.director_lost {
                        Some("isotropic".into())
                    } else if tr.death_frame.is_some() {
                        Some(kind(tr.death_kind).unwrap_or_else(|| "unbalanced".into()))
                    } else {
                        None
                    },
                }
            })
            .collect();
        self.out.events = self
            .tracker
            .events()
            .iter()
            .zip(&self.event_frames)
            .map(|(fe, &frame)| {
                let e = &fe.event;
                EventRow {
                    t: fe.t,
                    frame,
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
                    t_before: Some(fe.t_before),
                }
            })
            .collect();
        self.out
    }
}

/// Fills `u_x`, `u_y`, `omega` and the force of the object rows: from the
/// `/object` message nearest in time to each frame, or, if there are none
/// (the force then stays null), from finite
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
            row.f_x = Some(o.force_pressure_x + o.force_viscous_x + o.force_active_x);
            row.f_y = Some(o.force_pressure_y + o.force_viscous_y + o.force_active_y);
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
    /// In-situ observations (`/defects`) linked between frames.
    pub n_in_situ: usize,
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
    let observations = in_situ_observations(rec, params)?;
    let mut next = 0;
    let mut last_step = None;
    let in_situ_error = |index: usize, source| TrackError::Observation {
        path: rec.path.clone(),
        index,
        source,
    };
    for (index, frame) in rec.frames().enumerate() {
        if stop.load(Ordering::Relaxed) {
            return Err(TrackError::Interrupted {
                path: rec.path.clone(),
                index,
            });
        }
        let frame = frame?;
        // the in-situ observations before this frame, then the frame (the
        // observation at its step is the frame's own analysis: skipped)
        while let Some(o) = observations.get(next).filter(|o| o.step <= frame.step) {
            if o.step < frame.step {
                ft.push_observation(o).map_err(|e| in_situ_error(next, e))?;
            }
            next += 1;
        }
        ft.push_frame(index as u64, &frame)
            .map_err(|source| TrackError::Frame {
                path: rec.path.clone(),
                index,
                source,
            })?;
        last_step = Some(frame.step);
    }
    for (i, o) in observations.iter().enumerate().skip(next) {
        if last_step.is_none_or(|s| o.step > s) {
            ft.push_observation(o).map_err(|e| in_situ_error(i, e))?;
        }
    }
    let mut out = ft.finish();
    fill_object_motion(&mut out.objects, &rec.objects);
    Ok(out)
}

/// The recording's in-situ observations that `params` asks to link: none
/// when `params.in_situ` is off, and an error when they were made with
/// another core tolerance than `params.core_tolerance` (their cores would
/// not be the frames'; `--frames-only` tracks the frames alone).
fn in_situ_observations<'r>(
    rec: &'r Recording,
    params: &TrackParams,
) -> Result<&'r [proto::DefectObservation], TrackError> {
    if !params.in_situ {
        return Ok(&[]);
    }
    let obs = rec.observations.as_slice();
    if let Some(o) = obs
        .iter()
        .find(|o| o.core_tolerance.to_bits() != params.core_tolerance.to_bits())
    {
        return Err(TrackError::Params(format!(
            "core_tolerance = {:e}, but the recording's in-situ defect observations (/defects) \
             were made with {:e} (step {}): track the frames alone (--frames-only) or use {:e}",
            params.core_tolerance, o.core_tolerance, o.step, o.core_tolerance
        )));
    }
    Ok(obs)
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
    meta.extra
        .push(("in_situ_observations".into(), out.n_in_situ.to_string()));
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
    if !out.observation_failures.is_empty() {
        warnings.push(format!(
            "the charge identity fails, or a charge other than +-1/2 is found, at {} in-situ \
             observations (first: step {})",
            out.observation_failures.len(),
            out.observation_failures[0]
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
        n_in_situ: out.n_in_situ,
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
            "tracked {} frames{}: {} defect observations in {} tracks, {} events ({} unbalanced)",
            self.n_frames,
            if self.n_in_situ > 0 {
                format!(" and {} in-situ observations between them", self.n_in_situ)
            } else {
                String::new()
            },
            self.n_defects,
            self.n_tracks,
            self.n_events,
            self.n_unbalanced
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
