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
//! [`crate::TrackParams::pair_distance`], by a minimum-distance assignment);
//! those left that are farther than `boundary_distance` from both
//! boundaries, which no boundary can explain, are then paired at any
//! distance (a pair that separated or met faster than `pair_distance` per
//! interval);
//! each lone one within [`crate::TrackParams::boundary_distance`] of the
//! object or the wall is given to that boundary (to the one whose measured
//! change it helps explain if both are near, else the nearer). The sum of the
//! changes so assigned is then compared with the measured `dm_o` and
//! `dm_wall` of the frame. Equal residuals of `m_o` and `m_wall` with
//! nothing in the bulk to explain them are a half-defect that crossed the gap
//! between the object and the wall within the interval (the object near
//! contact: the crossing is faster than an output interval): one
//! `gap_transfer` event carrying both changes, balanced (the sign of the
//! changes does not tell a `+1/2` going to the wall from a `-1/2` coming
//! from it, and its position is not observed: NaN). Any other mismatch
//! marks that boundary's events unbalanced and adds an `unbalanced` event
//! carrying the residual. A lone birth or death far from both boundaries is
//! `unbalanced` too.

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
                out.push(Event {
                    kind,
                    place: Place::Bulk,
                    track_a: Some(p.track),
                    track_b: Some(m.track),
                    x: 0.5 * (p.x + m.x),
                    y: 0.5 * (p.y + m.y),
                    dh_o: 0,
                    dh_wall: 0,
                    balanced: true,
                });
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

    /// Classifies `births` and `deaths` between two frames whose measured
    /// changes of `m_o`, `m_wall` are `dh_o`, `dh_wall` (half-units),
    /// appending the events to `out`.
    pub fn classify(
        &mut self,
        births: &[Change],
        deaths: &[Change],
        dh_o: i32,
        dh_wall: i32,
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
            out.push(Event {
                kind,
                place,
                track_a: Some(c.track),
                track_b: None,
                x: c.x,
                y: c.y,
                dh_o: dh_o_e,
                dh_wall: dh_w_e,
                balanced: kind != EventKind::Unbalanced,
            });
        }
        self.lone = lone_deaths;
        // what is left of m_o and m_wall together crossed the gap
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
            });
            (rest_o, rest_w) = (0, 0);
        }
        // the measured changes must be explained exactly
        for (rest, place) in [(rest_o, Place::Object), (rest_w, Place::Wall)] {
            if rest == 0 {
                continue;
            }
            for e in &mut out[first..] {
                if e.place == place {
                    e.balanced = false;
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
            });
        }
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
        // an object emission whose sign does not match the measured change
        let e = one(&[change(0, 1, 0.0, 0.05, 1.0)], &[], 1, 0);
        assert!(e.iter().all(|e| !e.balanced));
        assert_eq!(e.last().unwrap().dh_o, 2);
        // two like charges never pair
        let e = one(
            &[change(0, 1, 0.0, 1.0, 1.0), change(1, 1, 0.1, 1.0, 1.0)],
            &[],
            0,
            0,
        );
        assert!(e.iter().all(|e| e.kind == EventKind::Unbalanced));
    }
}
