//! Classifying births and deaths of tracks between two frames.
//!
//! The charge identity `sum of bulk charges = m_wall - m_o` holds on every
//! frame, so between two frames
//!
//! ```text
//! (charge born) - (charge died) = dm_wall - dm_o.
//! ```
//!
//! Hence, for a defect of charge `q`:
//!
//! | event | dm_o | dm_wall |
//! |---|---|---|
//! | pair formation / annihilation in the bulk (`q + (-q)`) | 0 | 0 |
//! | emitted by the object | `-q` | 0 |
//! | absorbed by the object | `+q` | 0 |
//! | emitted by the wall | 0 | `+q` |
//! | absorbed by the wall | 0 | `-q` |
//! | across the gap, object to wall (or `-q` wall to object) | `-q` | `-q` |
//!
//! (a `-1/2` emitted from the object raises `m_o` by `1/2`). Births and
//! deaths are first paired (opposite charges within
//! [`crate::TrackParams::pair_distance`], by a minimum-distance
//! assignment). The lone ones left are explained by charge bookkeeping:
//! every assignment of a role to each (emitted or absorbed by the object,
//! by the wall, one of a pair with another lone one of the same kind and
//! opposite charge, or unexplained) is tried, and the one kept leaves the
//! least charge unexplained (in lone changes, and in what is left of the
//! measured `dm_o` and `dm_wall`), then needs the least motion within the
//! interval. A boundary role costs the defect's distance from that boundary
//! and is open only within `reach = max_speed x interval` (the tracker's
//! own bound on how far a defect moves; at least `boundary_distance`), a
//! pair costs the distance between its two (at most `2 reach`). Equal
//! residuals of `m_o` and `m_wall` are a half-defect that crossed the gap
//! between the object and the wall within the interval (the object near
//! contact: faster than an output interval), one `gap_transfer` event,
//! balanced, costing `boundary_distance` per half-unit (the sign of the
//! changes does not tell a `+1/2` going to the wall from a `-1/2` coming
//! from it, and its position is not observed: NaN). What is left unequal
//! marks that boundary's events unbalanced and adds an `unbalanced` event
//! carrying the residual. Every event carries the motion its explanation
//! needs (`travel`), and every unbalanced one the reason ([`Why`]). More
//! than [`MAX_SEARCH`] lone changes in one interval fall back to pairing
//! those far from both boundaries at any distance and giving each other
//! one within `boundary_distance` to the nearer boundary.

use crate::assign::Assignment;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum EventKind {
    /// A `+1/2`, `-1/2` pair born together in the bulk.
    PairFormation,
    /// A `+1/2`, `-1/2` pair annihilating in the bulk.
    PairAnnihilation,
    /// A defect leaving the object.
    ObjectEmission,
    /// A defect absorbed by the object.
    ObjectAbsorption,
    /// A defect leaving the wall.
    WallEmission,
    /// A defect absorbed by the wall.
    WallAbsorption,
    /// A half-defect that crossed the gap between object and wall within
    /// one interval (`m_o` and `m_wall` change together).
    GapTransfer,
    /// A change of charge nothing explains.
    Unbalanced,
}

impl EventKind {
    /// The name used in the tables.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::PairFormation => "pair_formation",
            EventKind::PairAnnihilation => "pair_annihilation",
            EventKind::ObjectEmission => "object_emission",
            EventKind::ObjectAbsorption => "object_absorption",
            EventKind::WallEmission => "wall_emission",
            EventKind::WallAbsorption => "wall_absorption",
            EventKind::GapTransfer => "gap_transfer",
            EventKind::Unbalanced => "unbalanced",
        }
    }
}

/// Where it happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Place {
    /// In the fluid.
    Bulk,
    /// At the object surface.
    Object,
    /// At the container wall.
    Wall,
    /// In the gap between the object and the wall.
    Gap,
}

impl Place {
    /// The name used in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Place::Bulk => "bulk",
            Place::Object => "object",
            Place::Wall => "wall",
            Place::Gap => "gap",
        }
    }
}

/// A track born or dying between two frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Change {
    /// Track index.
    pub track: usize,
    /// Charge in half-units.
    pub half_charge: i32,
    /// Position (first position for a birth, last for a death).
    pub x: f64,
    /// Position y.
    pub y: f64,
    /// Distance from the object surface there.
    pub d_object: f64,
    /// Distance from the wall there.
    pub d_wall: f64,
}

/// One classified event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// What happened.
    pub kind: EventKind,
    /// Where.
    pub place: Place,
    /// First track (the `+1/2` one of a pair).
    pub track_a: Option<usize>,
    /// Second track (the `-1/2` one of a pair).
    pub track_b: Option<usize>,
    /// Position x.
    pub x: f64,
    /// Position y.
    pub y: f64,
    /// Change of `m_o`, in half-units.
    pub dh_o: i32,
    /// Change of `m_wall`, in half-units.
    pub dh_wall: i32,
    /// Whether charge balances.
    pub balanced: bool,
    /// The motion the explanation needs within the interval: the defect's
    /// distance from the boundary it left or reached, or the distance
    /// between a pair's two; NaN for a gap transfer (its path is not
    /// observed) and for what is not explained.
    pub travel: f64,
    /// Why an unbalanced event is not explained (None when balanced).
    pub why: Option<Why>,
}

impl Event {
    /// The event of one lone change `c` of `kind` at `place`, with the
    /// changes `(dh_o, dh_wall)` it explains; travel is its distance from
    /// that boundary.
    fn single(kind: EventKind, place: Place, c: &Change, dh: (i32, i32), why: Option<Why>) -> Self {
        Event {
            kind,
            place,
            track_a: Some(c.track),
            track_b: None,
            x: c.x,
            y: c.y,
            dh_o: dh.0,
            dh_wall: dh.1,
            balanced: kind != EventKind::Unbalanced,
            travel: match place {
                Place::Object => c.d_object,
                Place::Wall => c.d_wall,
                Place::Bulk | Place::Gap => f64::NAN,
            },
            why,
        }
    }

    /// A balanced pair event of `kind` between the `+1/2` change `p` and
    /// the `-1/2` change `m`, placed midway.
    fn pair(kind: EventKind, p: &Change, m: &Change) -> Self {
        Event {
            kind,
            place: Place::Bulk,
            track_a: Some(p.track),
            track_b: Some(m.track),
            x: 0.5 * (p.x + m.x),
            y: 0.5 * (p.y + m.y),
            dh_o: 0,
            dh_wall: 0,
            balanced: true,
            travel: (p.x - m.x).hypot(p.y - m.y),
            why: None,
        }
    }
}

/// Why an event does not balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Why {
    /// A lone birth or death with no boundary within `reach` and no
    /// opposite charge born (or dying) within `2 reach`: no role it could
    /// take moves it less than the tracker's `max_speed` allows.
    OutOfReach {
        /// The distance a defect moves in the interval at `max_speed`.
        reach: f64,
    },
    /// A lone birth or death each of whose roles within reach would leave
    /// more of the measured changes of `m_o` and `m_wall` unexplained.
    WorseRoles,
    /// The measured change of `m_o` (or `m_wall`) exceeds what the events
    /// explain by `rest` half-units, and not equally at both boundaries.
    Residual {
        /// The boundary.
        place: Place,
        /// The change left, in half-units.
        rest: i32,
    },
    /// An event at a boundary whose measured change its events do not
    /// explain (the residual is the `Residual` row of the same frame).
    AtUnbalancedBoundary,
    /// More lone births and deaths in one interval than the exhaustive
    /// search takes ([`MAX_SEARCH`]); this one is farther than
    /// `boundary_distance` from both boundaries.
    FarFromBoundaries,
}

impl Why {
    /// A sentence for the events table.
    pub fn describe(&self) -> String {
        match self {
            Why::OutOfReach { reach } => format!(
                "no boundary within {reach:.3} and no opposite charge within {:.3} (max_speed x interval)",
                2.0 * reach
            ),
            Why::WorseRoles => "every role within reach (object, wall, pair) leaves more of dm_o and dm_wall unexplained".into(),
            Why::Residual { place, rest } => format!(
                "m_{} changed by {:+} more than its events explain, and not equally at the other boundary",
                if *place == Place::Wall { "wall" } else { "o" },
                0.5 * *rest as f64
            ),
            Why::AtUnbalancedBoundary => "its boundary's measured change is not explained (see that frame's unbalanced row)".into(),
            Why::FarFromBoundaries => format!("more than {MAX_SEARCH} lone births and deaths in the interval; this one is far from both boundaries"),
        }
    }
}

/// Work space for [`Classifier::classify`].
#[derive(Debug, Clone, Default)]
pub struct Classifier {
    assignment: Assignment,
    plus: Vec<usize>,
    minus: Vec<usize>,
    paired: Vec<bool>,
    lone: Vec<usize>,
}

impl Classifier {
    /// Empty work space.
    pub fn new() -> Self {
        Self::default()
    }

    fn pairs(
        &mut self,
        list: &[Change],
        kind: EventKind,
        pair_distance: f64,
        out: &mut Vec<Event>,
    ) {
        self.plus.clear();
        self.minus.clear();
        self.paired.clear();
        self.paired.resize(list.len(), false);
        for (i, c) in list.iter().enumerate() {
            match c.half_charge {
                1 => self.plus.push(i),
                -1 => self.minus.push(i),
                _ => {}
            }
        }
        let (plus, minus) = (&self.plus, &self.minus);
        let matched = self.assignment.solve(plus.len(), minus.len(), |a, b| {
            let (p, m) = (&list[plus[a]], &list[minus[b]]);
            let d = (p.x - m.x).hypot(p.y - m.y);
            if d <= pair_distance { d } else { f64::INFINITY }
        });
        for (a, b) in matched.iter().enumerate() {
            if let Some(b) = *b {
                let (p, m) = (&list[plus[a]], &list[minus[b]]);
                self.paired[plus[a]] = true;
                self.paired[minus[b]] = true;
                out.push(Event::pair(kind, p, m));
            }
        }
    }

    /// Pairs the opposite charges among the `lone` changes of `list` that
    /// are farther than `boundary_distance` from both boundaries, at any
    /// distance; returns the lone ones left.
    fn far_pairs(
        &mut self,
        list: &[Change],
        lone: Vec<usize>,
        kind: EventKind,
        params: &crate::TrackParams,
        out: &mut Vec<Event>,
    ) -> Vec<usize> {
        let bd = params.boundary_distance;
        let far: Vec<usize> = lone
            .iter()
            .copied()
            .filter(|&i| list[i].d_object > bd && list[i].d_wall > bd)
            .collect();
        if far.len() < 2 {
            return lone;
        }
        let sub: Vec<Change> = far.iter().map(|&i| list[i]).collect();
        self.pairs(&sub, kind, f64::INFINITY, out);
        let paired: Vec<usize> = far
            .iter()
            .zip(&self.paired)
            .filter(|(_, p)| **p)
            .map(|(&i, _)| i)
            .collect();
        lone.into_iter().filter(|i| !paired.contains(i)).collect()
    }

    /// Classifies `births` and `deaths` between two frames `interval` apart
    /// whose measured changes of `m_o`, `m_wall` are `dh_o`, `dh_wall`
    /// (half-units), appending the events to `out`.
    #[allow(clippy::too_many_arguments)]
    pub fn classify(
        &mut self,
        births: &[Change],
        deaths: &[Change],
        dh_o: i32,
        dh_wall: i32,
        interval: f64,
        params: &crate::TrackParams,
        out: &mut Vec<Event>,
    ) {
        let first = out.len();
        self.pairs(births, EventKind::PairFormation, params.pair_distance, out);
        let lone_births: Vec<usize> = (0..births.len()).filter(|&i| !self.paired[i]).collect();
        self.pairs(
            deaths,
            EventKind::PairAnnihilation,
            params.pair_distance,
            out,
        );
        self.lone.clear();
        self.lone
            .extend((0..deaths.len()).filter(|&i| !self.paired[i]));
        let lone_deaths = std::mem::take(&mut self.lone);
        if lone_births.len() + lone_deaths.len() <= MAX_SEARCH {
            let items: Vec<(bool, Change)> = lone_births
                .iter()
                .map(|&i| (true, births[i]))
                .chain(lone_deaths.iter().map(|&i| (false, deaths[i])))
                .collect();
            let reach = params.reach(interval);
            let best = least_motion(&items, dh_o, dh_wall, reach, params.boundary_distance);
            emit(&items, &best, (dh_o, dh_wall), reach, first, out);
            self.lone = lone_deaths;
            return;
        }
        // lone ones far from both boundaries cannot be the object's or the
        // wall's: charge conservation pairs opposite ones among them at any
        // distance (a pair that separated, or met, faster than
        // pair_distance per interval), least total distance first
        let lone_births =
            self.far_pairs(births, lone_births, EventKind::PairFormation, params, out);
        let lone_deaths = self.far_pairs(
            deaths,
            lone_deaths,
            EventKind::PairAnnihilation,
            params,
            out,
        );
        // lone changes, nearest to a boundary first (ties in list order)
        let mut lone: Vec<(bool, usize)> = lone_births
            .iter()
            .map(|&i| (true, i))
            .chain(lone_deaths.iter().map(|&i| (false, i)))
            .collect();
        let get = |&(birth, i): &(bool, usize)| if birth { &births[i] } else { &deaths[i] };
        lone.sort_by(|a, b| {
            let (ca, cb) = (get(a), get(b));
            ca.d_object
                .min(ca.d_wall)
                .total_cmp(&cb.d_object.min(cb.d_wall))
        });
        let (mut rest_o, mut rest_w) = (dh_o, dh_wall);
        for item in &lone {
            let c = get(item);
            let birth = item.0;
            let q = c.half_charge;
            // the change each boundary would take
            let (obj_dh, wall_dh) = if birth { (-q, q) } else { (q, -q) };
            let near_o = c.d_object <= params.boundary_distance;
            let near_w = c.d_wall <= params.boundary_distance;
            let helps = |rest: i32, d: i32| rest != 0 && rest.signum() == d.signum();
            let place = match (near_o, near_w) {
                (false, false) => Place::Bulk,
                (true, false) => Place::Object,
                (false, true) => Place::Wall,
                (true, true) => match (helps(rest_o, obj_dh), helps(rest_w, wall_dh)) {
                    (true, false) => Place::Object,
                    (false, true) => Place::Wall,
                    _ if c.d_object <= c.d_wall => Place::Object,
                    _ => Place::Wall,
                },
            };
            let (kind, dh_o_e, dh_w_e) = match (place, birth) {
                (Place::Object, true) => (EventKind::ObjectEmission, obj_dh, 0),
                (Place::Object, false) => (EventKind::ObjectAbsorption, obj_dh, 0),
                (Place::Wall, true) => (EventKind::WallEmission, 0, wall_dh),
                (Place::Wall, false) => (EventKind::WallAbsorption, 0, wall_dh),
                // a lone change is never placed in the gap (above)
                (Place::Bulk | Place::Gap, _) => (EventKind::Unbalanced, 0, 0),
            };
            rest_o -= dh_o_e;
            rest_w -= dh_w_e;
            let why = (kind == EventKind::Unbalanced).then_some(Why::FarFromBoundaries);
            out.push(Event::single(kind, place, c, (dh_o_e, dh_w_e), why));
        }
        self.lone = lone_deaths;
        residuals(rest_o, rest_w, first, out);
    }
}

/// Most lone births and deaths in one interval whose explanations are
/// searched exhaustively (more fall back to the nearest-boundary-first
/// rule).
pub const MAX_SEARCH: usize = 8;

/// What a lone birth or death is taken to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    /// Emitted by (birth) or absorbed by (death) the object.
    Object,
    /// Emitted by or absorbed by the wall.
    Wall,
    /// One of a pair with the lone change of this index (same kind,
    /// opposite charge).
    Pair(usize),
    /// Nothing explains it.
    Unexplained,
}

/// The best roles found and their score: (half-units of charge left
/// unexplained, in lone changes and in the boundaries' residuals; then the
/// total travel).
#[derive(Debug, Clone)]
struct Best {
    roles: Vec<Role>,
    score: (u32, f64),
}

/// The roles of the lone `items` (birth?, change) that explain the
/// measured `dh_o`, `dh_wall` leaving the least charge unexplained, then
/// with the least motion: a boundary event costs the defect's distance from that
/// boundary (at most `reach`, the distance a defect moves in the interval
/// at the tracker's `max_speed`), a pair the distance between its two (at
/// most `2 reach`), and a half-defect across the gap (what is left of
/// `m_o` and `m_wall` when equal) `gap_cost`. Every assignment is tried.
fn least_motion(
    items: &[(bool, Change)],
    dh_o: i32,
    dh_wall: i32,
    reach: f64,
    gap_cost: f64,
) -> Best {
    struct Search<'a> {
        items: &'a [(bool, Change)],
        dh: (i32, i32),
        reach: f64,
        gap_cost: f64,
        roles: Vec<Role>,
        best: Best,
    }
    impl Search<'_> {
        fn go(&mut self, i: usize, sum: (i32, i32), unexplained: u32, travel: f64) {
            if unexplained > self.best.score.0 {
                return;
            }
            if i == self.items.len() {
                let (ro, rw) = (self.dh.0 - sum.0, self.dh.1 - sum.1);
                let (mismatch, gap) = if ro == rw {
                    (0, f64::from(ro.unsigned_abs()) * self.gap_cost)
                } else {
                    (ro.unsigned_abs() + rw.unsigned_abs(), 0.0)
                };
                let score = (unexplained + mismatch, travel + gap);
                if score.0 < self.best.score.0
                    || (score.0 == self.best.score.0 && score.1 < self.best.score.1)
                {
                    self.best = Best {
                        roles: self.roles.clone(),
                        score,
                    };
                }
                return;
            }
            if let Role::Pair(_) = self.roles[i] {
                // taken by an earlier one's pair
                return self.go(i + 1, sum, unexplained, travel);
            }
            let (birth, c) = self.items[i];
            let q = c.half_charge;
            let (obj_dh, wall_dh) = if birth { (-q, q) } else { (q, -q) };
            if c.d_object <= self.reach {
                self.roles[i] = Role::Object;
                self.go(
                    i + 1,
                    (sum.0 + obj_dh, sum.1),
                    unexplained,
                    travel + c.d_object,
                );
            }
            if c.d_wall <= self.reach {
                self.roles[i] = Role::Wall;
                self.go(
                    i + 1,
                    (sum.0, sum.1 + wall_dh),
                    unexplained,
                    travel + c.d_wall,
                );
            }
            for j in i + 1..self.items.len() {
                let (b2, c2) = self.items[j];
                let d = (c.x - c2.x).hypot(c.y - c2.y);
                if b2 != birth
                    || c2.half_charge != -q
                    || self.roles[j] != Role::Unexplained
                    || d > 2.0 * self.reach
                {
                    continue;
                }
                self.roles[i] = Role::Pair(j);
                self.roles[j] = Role::Pair(i);
                self.go(i + 1, sum, unexplained, travel + d);
                self.roles[j] = Role::Unexplained;
            }
            self.roles[i] = Role::Unexplained;
            self.go(i + 1, sum, unexplained + 1, travel);
        }
    }
    let n = items.len();
    let mut s = Search {
        items,
        dh: (dh_o, dh_wall),
        reach,
        gap_cost,
        roles: vec![Role::Unexplained; n],
        best: Best {
            roles: vec![Role::Unexplained; n],
            score: (u32::MAX, f64::INFINITY),
        },
    };
    s.go(0, (0, 0), 0, 0.0);
    s.best
}

/// Appends the events of the roles `best` of `items` (`reach` as in
/// [`least_motion`]), then the gap transfer or the unbalanced residuals
/// (marking the events at a boundary whose change is not matched, from
/// index `first` of `out`).
fn emit(
    items: &[(bool, Change)],
    best: &Best,
    (dh_o, dh_wall): (i32, i32),
    reach: f64,
    first: usize,
    out: &mut Vec<Event>,
) {
    let (mut rest_o, mut rest_w) = (dh_o, dh_wall);
    for (i, (&(birth, c), role)) in items.iter().zip(&best.roles).enumerate() {
        let q = c.half_charge;
        let (obj_dh, wall_dh) = if birth { (-q, q) } else { (q, -q) };
        let (kind, place, dho, dhw) = match (*role, birth) {
            (Role::Object, true) => (EventKind::ObjectEmission, Place::Object, obj_dh, 0),
            (Role::Object, false) => (EventKind::ObjectAbsorption, Place::Object, obj_dh, 0),
            (Role::Wall, true) => (EventKind::WallEmission, Place::Wall, 0, wall_dh),
            (Role::Wall, false) => (EventKind::WallAbsorption, Place::Wall, 0, wall_dh),
            (Role::Pair(j), _) => {
                if j < i {
                    continue;
                }
                let c2 = items[j].1;
                let (p, m) = if q > 0 { (c, c2) } else { (c2, c) };
                let kind = if birth {
                    EventKind::PairFormation
                } else {
                    EventKind::PairAnnihilation
                };
                out.push(Event::pair(kind, &p, &m));
                continue;
            }
            (Role::Unexplained, _) => (EventKind::Unbalanced, Place::Bulk, 0, 0),
        };
        rest_o -= dho;
        rest_w -= dhw;
        let why = (kind == EventKind::Unbalanced).then(|| {
            let partner = items.iter().any(|&(b2, c2)| {
                b2 == birth && c2.half_charge == -q && (c.x - c2.x).hypot(c.y - c2.y) <= 2.0 * reach
            });
            if c.d_object > reach && c.d_wall > reach && !partner {
                Why::OutOfReach { reach }
            } else {
                Why::WorseRoles
            }
        });
        out.push(Event::single(kind, place, &c, (dho, dhw), why));
    }
    residuals(rest_o, rest_w, first, out);
}

/// What is left of the measured changes: equal residuals of `m_o` and
/// `m_wall` crossed the gap (one balanced event); any other residual marks
/// that boundary's events (from index `first` of `out`) unbalanced and adds
/// an `unbalanced` event carrying it.
fn residuals(rest_o: i32, rest_w: i32, first: usize, out: &mut Vec<Event>) {
    if rest_o != 0 && rest_o == rest_w {
        out.push(Event {
            kind: EventKind::GapTransfer,
            place: Place::Gap,
            track_a: None,
            track_b: None,
            x: f64::NAN,
            y: f64::NAN,
            dh_o: rest_o,
            dh_wall: rest_w,
            balanced: true,
            travel: f64::NAN,
            why: None,
        });
        return;
    }
    for (rest, place) in [(rest_o, Place::Object), (rest_w, Place::Wall)] {
        if rest == 0 {
            continue;
        }
        for e in &mut out[first..] {
            if e.place == place {
                e.balanced = false;
                e.why = Some(Why::AtUnbalancedBoundary);
            }
        }
        out.push(Event {
            kind: EventKind::Unbalanced,
            place,
            track_a: None,
            track_b: None,
            x: f64::NAN,
            y: f64::NAN,
            dh_o: if place == Place::Object { rest } else { 0 },
            dh_wall: if place == Place::Wall { rest } else { 0 },
            balanced: false,
            travel: f64::NAN,
            why: Some(Why::Residual { place, rest }),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TrackParams;

    fn change(track: usize, q: i32, x: f64, d_object: f64, d_wall: f64) -> Change {
        Change {
            track,
            half_charge: q,
            x,
            y: 0.0,
            d_object,
            d_wall,
        }
    }

    fn one(births: &[Change], deaths: &[Change], dh_o: i32, dh_w: i32) -> Vec<Event> {
        let mut out = Vec::new();
        Classifier::new().classify(
            births,
            deaths,
            dh_o,
            dh_w,
            1.0,
            &TrackParams::default(),
            &mut out,
        );
        out
    }

    /// m_o and m_wall falling by 1/2 together with no birth or death: a
    /// +1/2 that left the object and reached the wall within one interval
    /// (it was two `unbalanced` events); a lone m_o change stays unbalanced.
    /// A +1/2 and a -1/2 born 0.7 apart in the bulk (farther than
    /// pair_distance 0.5: the pair separated within one interval) are one
    /// pair formation, balanced (they were two unbalanced events); one near
    /// the object is still the object's.
    #[test]
    fn a_pair_that_separated_fast_is_still_a_pair() {
        let births = [change(0, 1, 0.0, 1.0, 1.0), change(1, -1, 0.7, 1.0, 1.0)];
        let e = one(&births, &[], 0, 0);
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(
            (e[0].kind, e[0].track_a, e[0].track_b, e[0].balanced),
            (EventKind::PairFormation, Some(0), Some(1), true)
        );
        assert!((e[0].x - 0.35).abs() < 1e-15);
        let deaths = [change(0, -1, 0.0, 1.0, 1.0), change(1, 1, 0.8, 1.0, 1.0)];
        let e = one(&[], &deaths, 0, 0);
        assert_eq!(
            (e.len(), e[0].kind, e[0].balanced),
            (1, EventKind::PairAnnihilation, true)
        );
        // a -1/2 emitted by the object while a +1/2 appears far away: the
        // object's emission stands, the far one stays unexplained
        let births = [change(0, -1, 0.0, 0.05, 1.0), change(1, 1, 0.9, 1.0, 1.0)];
        let e = one(&births, &[], 1, 0);
        assert!(
            e.iter().any(|e| e.kind == EventKind::ObjectEmission),
            "{e:?}"
        );
        assert!(e.iter().any(|e| e.kind == EventKind::Unbalanced), "{e:?}");
    }

    #[test]
    fn a_crossing_of_the_gap_is_one_balanced_event() {
        let e = one(&[], &[], -1, -1);
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(
            (
                e[0].kind,
                e[0].place,
                e[0].dh_o,
                e[0].dh_wall,
                e[0].balanced
            ),
            (EventKind::GapTransfer, Place::Gap, -1, -1, true)
        );
        let e = one(&[], &[], 1, 1);
        assert_eq!(
            (e[0].kind, e[0].dh_o, e[0].balanced),
            (EventKind::GapTransfer, 1, true)
        );
        // unequal changes are not a crossing
        let e = one(&[], &[], -1, 0);
        assert!(
            e.iter()
                .all(|e| e.kind == EventKind::Unbalanced && !e.balanced),
            "{e:?}"
        );
        let e = one(&[], &[], -1, 1);
        assert!(e.iter().all(|e| e.kind == EventKind::Unbalanced), "{e:?}");
    }

    #[test]
    fn signs_of_the_boundary_events() {
        // +1/2 absorbed by the object: m_o rises by 1/2
        let e = one(&[], &[change(0, 1, 0.0, 0.05, 1.0)], 1, 0);
        assert_eq!(
            (e.len(), e[0].kind, e[0].dh_o, e[0].balanced),
            (1, EventKind::ObjectAbsorption, 1, true)
        );
        // +1/2 emitted by the object: m_o falls by 1/2
        let e = one(&[change(0, 1, 0.0, 0.05, 1.0)], &[], -1, 0);
        assert_eq!(
            (e[0].kind, e[0].dh_o, e[0].balanced),
            (EventKind::ObjectEmission, -1, true)
        );
        // -1/2 emitted by the wall: m_wall falls by 1/2
        let e = one(&[change(0, -1, 0.0, 1.0, 0.05)], &[], 0, -1);
        assert_eq!(
            (e[0].kind, e[0].dh_wall, e[0].balanced),
            (EventKind::WallEmission, -1, true)
        );
        // -1/2 absorbed by the wall: m_wall rises by 1/2
        let e = one(&[], &[change(0, -1, 0.0, 1.0, 0.05)], 0, 1);
        assert_eq!(
            (e[0].kind, e[0].dh_wall, e[0].balanced),
            (EventKind::WallAbsorption, 1, true)
        );
    }

    #[test]
    fn near_both_boundaries_the_measured_change_decides() {
        // in a narrow gap, nearer the object, but only m_wall changed
        let e = one(&[], &[change(0, 1, 0.0, 0.05, 0.1)], 0, -1);
        assert_eq!(
            (e.len(), e[0].kind, e[0].balanced),
            (1, EventKind::WallAbsorption, true)
        );
        let e = one(&[], &[change(0, 1, 0.0, 0.1, 0.05)], 1, 0);
        assert_eq!(
            (e.len(), e[0].kind, e[0].balanced),
            (1, EventKind::ObjectAbsorption, true)
        );
    }

    #[test]
    fn pairs_first_and_residuals_flagged() {
        let births = [change(0, 1, 0.0, 1.0, 1.0), change(1, -1, 0.2, 1.0, 1.0)];
        let e = one(&births, &[], 0, 0);
        assert_eq!(
            (e.len(), e[0].kind, e[0].track_a, e[0].track_b),
            (1, EventKind::PairFormation, Some(0), Some(1))
        );
        // m_o changed with no defect near it
        let e = one(&births, &[], 1, 0);
        assert_eq!(e.len(), 2);
        assert_eq!(
            (e[1].kind, e[1].place, e[1].dh_o, e[1].balanced),
            (EventKind::Unbalanced, Place::Object, 1, false)
        );
        // a +1/2 born next to the object while m_o rose: an emission would
        // leave a full unit of m_o unexplained, so the birth is unexplained
        // and so is the object's half
        let e = one(&[change(0, 1, 0.0, 0.05, 1.0)], &[], 1, 0);
        assert!(e.iter().all(|e| !e.balanced));
        assert_eq!(e[0].kind, EventKind::Unbalanced);
        assert_eq!(e.last().unwrap().dh_o, 1);
        // two like charges never pair
        let e = one(
            &[change(0, 1, 0.0, 1.0, 1.0), change(1, 1, 0.1, 1.0, 1.0)],
            &[],
            0,
            0,
        );
        assert!(e.iter().all(|e| e.kind == EventKind::Unbalanced));
    }

    /// The bookkeeping of circle_chaotic_x05 at t = 671 (re-tracked with
    /// the polynomial windings): a +1/2 and a -1/2 0.08 apart and another
    /// +1/2 0.25 from the object all end while m_o rises by 1/2. The least
    /// motion that balances it: the pair annihilates, the other +1/2 is
    /// absorbed by the object, 0.35 from it (beyond boundary_distance = 0.3
    /// but within max_speed x interval = 1).
    #[test]
    fn the_least_motion_that_balances_every_charge() {
        let deaths = [
            change(0, 1, 0.0, 0.6, 0.8),
            change(1, -1, 0.08, 0.6, 0.8),
            change(2, 1, 1.0, 0.35, 0.9),
        ];
        let e = one(&[], &deaths, 1, 0);
        let kinds: Vec<_> = e.iter().map(|e| (e.kind, e.balanced)).collect();
        assert_eq!(
            kinds,
            vec![
                (EventKind::PairAnnihilation, true),
                (EventKind::ObjectAbsorption, true)
            ],
            "{e:?}"
        );
        assert!((e[1].travel - 0.35).abs() < 1e-15 && e[1].why.is_none());
        // of two ways to pair four births, the one with less motion
        let births = [
            change(0, 1, 0.0, 1.0, 1.0),
            change(1, -1, 1.2, 1.0, 1.0),
            change(2, 1, 1.9, 1.0, 1.0),
            change(3, -1, 0.6, 1.0, 1.0),
        ];
        let e = one(&births, &[], 0, 0);
        let mut pairs: Vec<_> = e.iter().map(|e| (e.track_a, e.track_b)).collect();
        pairs.sort();
        assert_eq!(pairs, vec![(Some(0), Some(3)), (Some(2), Some(1))], "{e:?}");
        assert!(
            e.iter()
                .all(|e| e.balanced && e.kind == EventKind::PairFormation)
        );
    }

    /// A lone +1/2 born 1.2 from both boundaries with nothing to pair with
    /// within 2 x max_speed x interval = 2: no role reaches it, and the row
    /// says so; with a longer interval (reach 1.5) the object can take it.
    #[test]
    fn an_unbalanced_row_says_why() {
        let births = [change(0, 1, 0.0, 1.2, 1.2)];
        let e = one(&births, &[], -1, 0);
        assert_eq!(e[0].kind, EventKind::Unbalanced);
        assert_eq!(e[0].why, Some(Why::OutOfReach { reach: 1.0 }));
        assert!(
            e[0].why
                .unwrap()
                .describe()
                .contains("no boundary within 1.000")
        );
        let last = e.last().unwrap();
        assert_eq!(
            last.why,
            Some(Why::Residual {
                place: Place::Object,
                rest: -1
            })
        );
        let mut out = Vec::new();
        Classifier::new().classify(&births, &[], -1, 0, 1.5, &TrackParams::default(), &mut out);
        assert_eq!(
            (out.len(), out[0].kind, out[0].balanced, out[0].travel),
            (1, EventKind::ObjectEmission, true, 1.2)
        );
    }
}
