//! `activenem plot`: field snapshots and montages of a recording (the
//! fluid's order, the director, streamlines, defects, object and wall, the
//! tractions on the object and its velocity).

use super::safety::FolderLock;
use activenem_analyze::plot::field::{
    FieldSnapshot, Montage, Surface, save_montage, save_movie, save_snapshot,
};
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::Recording;
use activenem_schemas::scenario::Scenario;
use activenem_schemas::tables::{DefectRow, EventRow, ObjectRow, read_table, table_path};
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `activenem plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// The recording to draw.
    pub recording: PathBuf,
    /// Folder with the track tables, to mark the defects and give m_o
    /// [default: the recording's folder, if it holds them].
    #[arg(long, value_name = "DIR")]
    pub tables: Option<PathBuf>,
    /// A snapshot at the frame nearest this time (model time units);
    /// repeatable [default: the last frame].
    #[arg(long = "t", value_name = "T", allow_negative_numbers = true)]
    pub times: Vec<f64>,
    /// One figure of N snapshots evenly spaced from T0 to T1 (model time
    /// units, N from 1 to 12), three to a row, e.g. `--montage 240:300:6`.
    #[arg(long, value_name = "T0:T1:N")]
    pub montage: Option<String>,
    /// An animated GIF of N frames evenly spaced from T0 to T1 (model time
    /// units, N from 1 to 2000; each the recorded frame nearest its time),
    /// e.g. `--movie 200:300:101`.
    #[arg(long, value_name = "T0:T1:N")]
    pub movie: Option<String>,
    /// One figure of the first event of each kind in the tables' `events`
    /// (pair formation and annihilation, emission from and absorption by
    /// the object and the wall, a crossing of the gap, unbalanced): the
    /// frame before it and the frame it is seen in, zoomed around it (0.9
    /// model lengths across, wider by the motion the event needs), an
    /// orange ring at its place.
    #[arg(long)]
    pub events: bool,
    /// Frames per second of the movie (1 to 50).
    #[arg(long, value_name = "F", default_value_t = 10.0)]
    pub fps: f64,
    /// Output folder [default: <the recording's folder>/plots/fields].
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
}

/// Parses `T0:T1:N` with N at most `max`, naming `flag` in every error.
fn parse_range(flag: &str, spec: &str, max: usize) -> anyhow::Result<(f64, f64, usize)> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [a, b, n] = parts[..] else {
        bail!("{flag} {spec}: expected T0:T1:N, e.g. 240:300:6");
    };
    let num = |v: &str| -> anyhow::Result<f64> {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .with_context(|| format!("{flag} {spec}: {v:?} is not a finite time"))
    };
    let (t0, t1) = (num(a)?, num(b)?);
    let n: usize = n
        .trim()
        .parse()
        .ok()
        .filter(|n| (1..=max).contains(n))
        .with_context(|| {
            format!("{flag} {spec}: N = {n:?} must be a whole number from 1 to {max}")
        })?;
    if t1 < t0 {
        bail!("{flag} {spec}: T1 = {t1} is before T0 = {t0}");
    }
    Ok((t0, t1, n))
}

/// N times evenly spaced from t0 to t1.
fn spaced((t0, t1, n): (f64, f64, usize)) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if n == 1 {
                t0
            } else {
                t0 + (t1 - t0) * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// `activenem plot`.
pub fn plot(args: PlotArgs) -> anyhow::Result<ExitCode> {
    let folder = args
        .recording
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let montage = args
        .montage
        .as_deref()
        .map(|s| parse_range("--montage", s, 12))
        .transpose()?;
    let movie = args
        .movie
        .as_deref()
        .map(|s| parse_range("--movie", s, 2000))
        .transpose()?;
    if !(args.fps.is_finite() && (1.0..=50.0).contains(&args.fps)) {
        bail!("--fps {}: frames per second must be from 1 to 50", args.fps);
    }
    if let Some(t) = args.times.iter().find(|t| !t.is_finite()) {
        bail!("--t {t}: a snapshot time must be finite");
    }
    let rec = Recording::open(&args.recording)?;
    for w in &rec.warnings {
        eprintln!("warning: {w}");
    }
    let topology = rec
        .mesh()
        .with_context(|| format!("{}: no mesh topology to draw on", args.recording.display()))?;
    let tables = args.tables.clone().unwrap_or_else(|| folder.clone());
    let defects: Vec<DefectRow> = if table_path::<DefectRow>(&tables).exists() {
        let (rows, meta) = read_table(&table_path::<DefectRow>(&tables))?;
        if meta.source_hash != rec.sha256 {
            // tables of another recording (an older run in the same folder)
            // would put defects where this recording has none
            bail!(
                "{}: the tables there were made from another recording (source hash {}, \
                 this one {}); run `activenem track {}` or give --tables",
                tables.display(),
                meta.source_hash,
                rec.sha256,
                args.recording.display()
            );
        }
        rows
    } else {
        if args.tables.is_some() {
            bail!(
                "{}: no defects table (run `activenem track` first)",
                tables.display()
            );
        }
        Vec::new()
    };
    let objects: Vec<ObjectRow> = if table_path::<ObjectRow>(&tables).exists() {
        read_table(&table_path::<ObjectRow>(&tables))?.0
    } else {
        Vec::new()
    };
    // the requested times: snapshots, then the montage's, then the movie's
    let mut wanted: Vec<f64> = args.times.clone();
    let montage_times = montage.map_or_else(Vec::new, spaced);
    let movie_times = movie.map_or_else(Vec::new, spaced);
    let last_only =
        wanted.is_empty() && montage_times.is_empty() && movie_times.is_empty() && !args.events;
    wanted.extend(&montage_times);
    wanted.extend(&movie_times);
    // one pass over the frames keeps the nearest to each wanted time
    let mut best: Vec<Option<(f64, usize, proto::Frame)>> = vec![None; wanted.len()];
    let mut last: Option<(usize, proto::Frame)> = None;
    for (index, frame) in rec.frames().enumerate() {
        let frame = frame?;
        for (b, &t) in best.iter_mut().zip(&wanted) {
            let d = (frame.t - t).abs();
            if b.as_ref().is_none_or(|(bd, _, _)| d < *bd) {
                *b = Some((d, index, frame.clone()));
            }
        }
        if last_only {
            last = Some((index, frame));
        }
    }
    let out = args.output.unwrap_or_else(|| folder.join("plots/fields"));
    let _lock = FolderLock::take(&out)?;
    let scene = rec.config.scenario_name.clone();
    // the defects seen in frame `index` and the title with m_o
    let marks = |index: usize, frame: &proto::Frame| -> (Vec<DefectRow>, String) {
        let m_o = objects
            .iter()
            .find(|o| o.frame == index as u64)
            .map(|o| o.m_o);
        (
            defects
                .iter()
                .filter(|d| d.frame == Some(index as u64))
                .cloned()
                .collect(),
            match m_o {
                Some(m) => format!("{scene}  t = {:.1}  m_o = {m:+}", frame.t),
                None => format!("{scene}  t = {:.1}", frame.t),
            },
        )
    };
    let physics = Scenario::from_toml_str(&rec.config.scenario_toml, &[])
        .map(|s| s.physics)
        .with_context(|| {
            format!(
                "{}: its recorded scenario does not read",
                args.recording.display()
            )
        })?;
    let arrows = Arrows {
        physics: &physics,
        objects: &rec.objects,
    };
    let mut written = Vec::new();
    let mut draw_one = |index: usize, frame: &proto::Frame| -> anyhow::Result<()> {
        let (defects, title) = marks(index, frame);
        let scales = arrows.scales(std::iter::once(frame));
        let snap = FieldSnapshot {
            topology: &topology,
            frame,
            defects,
            title,
            surface: arrows.surface(frame, scales),
            zoom: None,
        };
        let stem = out.join(format!("field_t{:.1}", frame.t));
        written.extend(save_snapshot(&snap, &stem)?);
        Ok(())
    };
    if let Some((index, frame)) = &last {
        draw_one(*index, frame)?;
    }
    let n_snap = args.times.len();
    for (_, index, frame) in best.iter().take(n_snap).flatten() {
        draw_one(*index, frame)?;
    }
    if let Some((t0, t1, n)) = montage {
        let panels = panels(
            &topology,
            &best[n_snap..n_snap + montage_times.len()],
            &marks,
            &arrows,
        );
        if panels.is_empty() {
            bail!("{}: no frames to draw", args.recording.display());
        }
        let stem = out.join(format!("montage_t{t0}-{t1}_n{n}"));
        written.extend(save_montage(&Montage { panels, columns: 3 }, &stem)?);
    }
    if let Some((t0, t1, n)) = movie {
        let from = n_snap + montage_times.len();
        let frames = panels(&topology, &best[from..], &marks, &arrows);
        let path = out.join(format!("movie_t{t0}-{t1}_n{n}.gif"));
        let delay = (1000.0 / args.fps).round() as u32;
        written.push(save_movie(&frames, &path, delay)?);
    }
    if args.events {
        let stem = out.join("events");
        written.extend(event_figure(&rec, &topology, &tables, &marks, &stem)?);
    }
    if written.is_empty() {
        bail!("{}: no frames to draw", args.recording.display());
    }
    for p in &written {
        println!("wrote {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// What a frame's picture is marked with: its defects and its title.
type Marks<'m> = dyn Fn(usize, &proto::Frame) -> (Vec<DefectRow>, String) + 'm;

/// The length of an active traction arrow at its largest, and of the
/// velocity arrow at the run's largest speed (model length units; the
/// object's radius is 1).
const TRACTION_LENGTH: f64 = 0.3;
const SPEED_LENGTH: f64 = 0.6;

/// What the arrows on the object need: alpha at each time, the object's
/// velocity.
struct Arrows<'a> {
    physics: &'a activenem_schemas::scenario::Physics,
    objects: &'a [proto::ObjectState],
}

impl Arrows<'_> {
    /// The object's velocity at the recorded state nearest `t`.
    fn velocity(&self, t: f64) -> Option<(f64, f64)> {
        let i = self.objects.partition_point(|o| o.t < t);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|i| self.objects.get(i))
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .map(|o| (o.u_x, o.u_y))
    }

    /// The common arrow scales of a figure drawing `frames`: the largest
    /// active traction there can be, `alpha / 2` (`D - I/2` has
    /// eigenvalues `+-(1/2 - lam1)`), 0.3 long at the figure's largest
    /// alpha, so that tractions compare across figures and the lubrication
    /// pressure in a narrow gap does not shrink every other arrow to
    /// nothing; and the run's largest speed 0.6 long (a settled object's
    /// arrow is short in every figure). In model length units; 0 where
    /// there is nothing to draw.
    fn scales<'f>(&self, frames: impl Iterator<Item = &'f proto::Frame>) -> (f64, f64) {
        let alpha = frames.fold(0.0f64, |m, f| m.max(self.physics.at(f.t).alpha.abs()));
        let sp = self
            .objects
            .iter()
            .map(|o| o.u_x.hypot(o.u_y))
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let per = |peak: f64, len: f64| if peak > 0.0 { len / peak } else { 0.0 };
        (per(alpha / 2.0, TRACTION_LENGTH), per(sp, SPEED_LENGTH))
    }

    /// The arrows of `frame` at the figure's `scales`.
    fn surface(&self, frame: &proto::Frame, scales: (f64, f64)) -> Option<Surface> {
        Some(Surface {
            alpha: self.physics.at(frame.t).alpha,
            velocity: self.velocity(frame.t)?,
            traction_scale: scales.0,
            speed_scale: scales.1,
        })
    }
}

/// The frames kept for a range of times, ready to draw, with one arrow
/// scale for all of them.
fn panels<'a>(
    topology: &'a MeshTopology,
    slots: &'a [Option<(f64, usize, proto::Frame)>],
    marks: &Marks,
    arrows: &Arrows,
) -> Vec<FieldSnapshot<'a>> {
    let scales = arrows.scales(slots.iter().flatten().map(|(_, _, f)| f));
    slots
        .iter()
        .flatten()
        .map(|(_, index, frame)| {
            let (defects, title) = marks(*index, frame);
            FieldSnapshot {
                topology,
                frame,
                defects,
                title,
                surface: arrows.surface(frame, scales),
                zoom: None,
            }
        })
        .collect()
}

/// The event kinds in the order the events figure shows them.
const EVENT_KINDS: [&str; 8] = [
    "pair_formation",
    "pair_annihilation",
    "object_emission",
    "object_absorption",
    "wall_emission",
    "wall_absorption",
    "gap_transfer",
    "unbalanced",
];

/// Half the width of an event's window (model lengths), at least; wider
/// by the event's travel.
const EVENT_WINDOW: f64 = 0.45;

/// The first event of each kind in the `events` table in `tables`, drawn as
/// the frame before it and the frame it is seen in, zoomed around its
/// place (for an event without a position, the narrowest point of the gap
/// between object and wall), to `<stem>.svg` and `<stem>.png`.
fn event_figure(
    rec: &Recording,
    topology: &MeshTopology,
    tables: &Path,
    marks: &Marks,
    stem: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let path = table_path::<EventRow>(tables);
    if !path.exists() {
        bail!(
            "{}: no events table (run `activenem track` first)",
            tables.display()
        );
    }
    let (events, meta) = read_table::<EventRow>(&path)?;
    if meta.source_hash != rec.sha256 {
        bail!(
            "{}: made from another recording (source hash {}, this one {})",
            path.display(),
            meta.source_hash,
            rec.sha256
        );
    }
    // each kind's first event with a frame before and a frame at or after it
    let chosen: Vec<(&EventRow, u64)> = EVENT_KINDS
        .iter()
        .filter_map(|k| {
            events
                .iter()
                .find_map(|e| Some((e, e.frame.filter(|&f| e.kind == *k && f >= 1)?)))
        })
        .collect();
    if chosen.is_empty() {
        bail!("{}: no events to draw", path.display());
    }
    let wanted: Vec<u64> = chosen.iter().flat_map(|&(_, f)| [f - 1, f]).collect();
    let mut frames: std::collections::BTreeMap<u64, proto::Frame> = Default::default();
    for (index, frame) in rec.frames().enumerate() {
        let frame = frame?;
        if wanted.contains(&(index as u64)) {
            frames.insert(index as u64, frame);
        }
    }
    let mut panels = Vec::new();
    for &(e, f) in &chosen {
        let (Some(before), Some(at)) = (frames.get(&(f - 1)), frames.get(&f)) else {
            continue;
        };
        // wide enough to hold where the defect came from or went to; an
        // event without a position (across the gap) at the gap, closer in
        let (centre, half) = if e.x.is_finite() && e.y.is_finite() {
            let half = e.travel.map_or(EVENT_WINDOW, |d| EVENT_WINDOW.max(d + 0.2));
            ((e.x, e.y), half)
        } else {
            (narrowest_gap(topology, at), EVENT_WINDOW / 3.0)
        };
        for (index, frame, when) in [(f - 1, before, "before"), (f, at, "at")] {
            let (defects, _) = marks(index as usize, frame);
            panels.push(FieldSnapshot {
                topology,
                frame,
                defects,
                title: format!("{} {when}: t = {:.1}", e.kind, frame.t),
                surface: None,
                zoom: Some((centre, half)),
            });
        }
    }
    Ok(save_montage(&Montage { panels, columns: 4 }, stem)?)
}

/// The midpoint between the object-surface node nearest the wall and the
/// wall node nearest it, in `frame`.
fn narrowest_gap(topology: &MeshTopology, frame: &proto::Frame) -> (f64, f64) {
    let p = |i: u32| (frame.x[i as usize], frame.y[i as usize]);
    let mut best = (f64::INFINITY, (0.0, 0.0));
    for &o in &topology.object_loop {
        for &w in &topology.wall_loop {
            let (a, b) = (p(o), p(w));
            let d = (a.0 - b.0).hypot(a.1 - b.1);
            if d < best.0 {
                best = (d, (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1)));
            }
        }
    }
    best.1
}
