//! Linking defects across frames into tracks.
//!
//! Between consecutive frames, defects of each charge are matched to the live
//! tracks of that charge by a minimum-total-distance assignment
//! ([`crate::assign`]), gated by [`TrackParams::reach`] of the interval. Unmatched defects are
//! births, unmatched tracks deaths; [`crate::events`] classifies them. Track
//! ids count from 0 in order of birth (defects of one frame in element and
//! sub-cell order), so the output is deterministic.

use crate::TrackParams;
use crate::assign::Assignment;
use crate::events::{Change, Classifier, Event, EventKind};

/// One defect of a frame as the linker sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Charge in half-units.
    pub half_charge: i32,
    /// Core position x.
    pub x: f64,
    /// Core position y.
    pub y: f64,
    /// Distance from the object surface.
    pub d_object: f64,
    /// Distance from the container wall.
    pub d_wall: f64,
}

/// A track: one defect followed over frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Id (index in [`Tracker::tracks`]).
    pub id: usize,
    /// Charge in half-units.
    pub half_charge: i32,
    /// First observation (the index given to [`Tracker::push`]).
    pub birth_frame: u64,
    /// Its time.
    pub birth_t: f64,
    /// How it was born (`None`: present in the first frame).
    pub birth_kind: Option<EventKind>,
    /// Last observation it is seen in, once dead.
    pub death_frame: Option<u64>,
    /// Its time.
    pub death_t: Option<f64>,
    /// How it died.
    pub death_kind: Option<EventKind>,
    /// Observations in which it was seen.
    pub n_frames: u64,
    /// Whether it ended because the next observation had no director
    /// ([`Tracker::lose_director`]).
    pub director_lost: bool,
}

/// An event with the observation where it is first seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameEvent {
    /// The index (as given to [`Tracker::push`]) of the observation where
    /// the event is first seen.
    pub frame: u64,
    /// Its time.
    pub t: f64,
    /// The time of the observation before it: the event happened in
    /// `(t_before, t]`.
    pub t_before: f64,
    /// The event.
    pub event: Event,
}

#[derive(Debug, Clone, Copy)]
struct Live {
    track: usize,
    obs: Observation,
}

/// Links frames one at a time; see the module docs.
#[derive(Debug, Clone)]
pub struct Tracker {
    params: TrackParams,
    tracks: Vec<Track>,
    events: Vec<FrameEvent>,
    live: Vec<Live>,
    next_live: Vec<Live>,
    ids: Vec<usize>,
    rows: Vec<usize>,
    cols: Vec<usize>,
    matched: Vec<bool>,
    assignment: Assignment,
    classifier: Classifier,
    births: Vec<Change>,
    deaths: Vec<Change>,
    frame_events: Vec<Event>,
    prev: Option<(u64, f64, i32, i32)>,
}

impl Tracker {
    /// A tracker with no frames yet.
    pub fn new(params: TrackParams) -> Self {
        Self {
            params,
            tracks: Vec::new(),
            events: Vec::new(),
            live: Vec::new(),
            next_live: Vec::new(),
            ids: Vec::new(),
            rows: Vec::new(),
            cols: Vec::new(),
            matched: Vec::new(),
            assignment: Assignment::new(),
            classifier: Classifier::new(),
            births: Vec::new(),
            deaths: Vec::new(),
            frame_events: Vec::new(),
            prev: None,
        }
    }

    /// Every track so far.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// Every event so far.
    pub fn events(&self) -> &[FrameEvent] {
        &self.events
    }

    fn new_track(&mut self, half_charge: i32, frame: u64, t: f64) -> usize {
        let id = self.tracks.len();
        self.tracks.push(Track {
            id,
            half_charge,
            birth_frame: frame,
            birth_t: t,
            birth_kind: None,
            death_frame: None,
            death_t: None,
            death_kind: None,
            n_frames: 0,
            director_lost: false,
        });
        id
    }

    /// An observation without a director (an isotropic field, see
    /// [`crate::detect::DIRECTOR_GAP_MIN`]): its windings are undefined, so
    /// the live tracks end at the last observation, marked
    /// [`Track::director_lost`] and with no event, and the next observation
    /// starts afresh as a first one does (its defects are born without an
    /// event, and no charge change is explained across the gap).
    pub fn lose_director(&mut self) {
        if let Some((frame_prev, t_prev, _, _)) = self.prev.take() {
            for l in &self.live {
                let tr = &mut self.tracks[l.track];
                tr.death_frame = Some(frame_prev);
                tr.death_t = Some(t_prev);
                tr.director_lost = true;
            }
        }
        self.live.clear();
    }

    /// Adds frame `frame` at time `t` with its defects and charges (half-units
    /// `half_o`, `half_wall`); returns the track id of each defect.
    pub fn push(
        &mut self,
        frame: u64,
        t: f64,
        obs: &[Observation],
        half_o: i32,
        half_wall: i32,
    ) -> &[usize] {
        self.ids.clear();
        self.ids.resize(obs.len(), usize::MAX);
        self.matched.clear();
        self.matched.resize(self.live.len(), false);
        let prev = self.prev;
        if let Some((_, t_prev, _, _)) = prev {
            let gate = self.params.reach(t - t_prev);
            for q in [1, -1] {
                self.rows.clear();
                self.rows
                    .extend((0..self.live.len()).filter(|&i| self.live[i].obs.half_charge == q));
                self.cols.clear();
                self.cols
                    .extend((0..obs.len()).filter(|&i| obs[i].half_charge == q));
                let (rows, cols, live) = (&self.rows, &self.cols, &self.live);
                let result = self.assignment.solve(rows.len(), cols.len(), |r, c| {
                    let (a, b) = (&live[rows[r]].obs, &obs[cols[c]]);
                    let d = (a.x - b.x).hypot(a.y - b.y);
                    if d <= gate { d } else { f64::INFINITY }
                });
                for (r, c) in result.iter().enumerate() {
                    if let Some(c) = *c {
                        self.ids[cols[c]] = live[rows[r]].track;
                        self.matched[rows[r]] = true;
                    }
                }
            }
        }
        self.births.clear();
        for (i, o) in obs.iter().enumerate() {
            if self.ids[i] == usize::MAX {
                let id = self.new_track(o.half_charge, frame, t);
                self.ids[i] = id;
                if prev.is_some() {
                    self.births.push(Change {
                        track: id,
                        half_charge: o.half_charge,
                        x: o.x,
                        y: o.y,
                        d_object: o.d_object,
                        d_wall: o.d_wall,
                    });
                }
            }
            self.tracks[self.ids[i]].n_frames += 1;
        }
        self.deaths.clear();
        for (l, &m) in self.live.iter().zip(&self.matched) {
            if !m {
                self.deaths.push(Change {
                    track: l.track,
                    half_charge: l.obs.half_charge,
                    x: l.obs.x,
                    y: l.obs.y,
                    d_object: l.obs.d_object,
                    d_wall: l.obs.d_wall,
                });
            }
        }
        if let Some((frame_prev, t_prev, h_o, h_w)) = prev {
            self.frame_events.clear();
            self.classifier.classify(
                &self.births,
                &self.deaths,
                half_o - h_o,
                half_wall - h_w,
                t - t_prev,
                &self.params,
                &mut self.frame_events,
            );
            for d in &self.deaths {
                let tr = &mut self.tracks[d.track];
                tr.death_frame = Some(frame_prev);
                tr.death_t = Some(t_prev);
            }
            for e in &self.frame_events {
                for id in [e.track_a, e.track_b].into_iter().flatten() {
                    let tr = &mut self.tracks[id];
                    if tr.birth_frame == frame && tr.birth_kind.is_none() {
                        tr.birth_kind = Some(e.kind);
                    } else if tr.death_frame.is_some() && tr.death_kind.is_none() {
                        tr.death_kind = Some(e.kind);
                    }
                }
                self.events.push(FrameEvent {
                    frame,
                    t,
                    t_before: t_prev,
                    event: *e,
                });
            }
        }
        self.next_live.clear();
        for (i, o) in obs.iter().enumerate() {
            self.next_live.push(Live {
                track: self.ids[i],
                obs: *o,
            });
        }
        std::mem::swap(&mut self.live, &mut self.next_live);
        self.prev = Some((frame, t, half_o, half_wall));
        &self.ids
    }
}
