//! Sequences of synthetic frames written to a real MCAP file and tracked end
//! to end: events classified exactly, tracks continuous, tables read back.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::file_sha256;
use activenem_schemas::tables::{DefectRow, EventRow, ObjectRow, TrackRow, read_table, table_path};
use activenem_track::synth::{SyntheticField, circle_frame, write_recording};
use activenem_track::{TrackParams, track_recording};

const DT: f64 = 0.1;

struct Tables {
    objects: Vec<ObjectRow>,
    defects: Vec<DefectRow>,
    tracks: Vec<TrackRow>,
    events: Vec<EventRow>,
    summary: activenem_track::TrackSummary,
}

fn run(fields: &[SyntheticField], objects: &[proto::ObjectState]) -> Tables {
    run_every(fields, objects, DT)
}

/// [`run`] with frames `dt` apart.
fn run_every(fields: &[SyntheticField], objects: &[proto::ObjectState], dt: f64) -> Tables {
    let topo = MeshTopology::o_grid(3, 24, 4);
    let frames: Vec<proto::Frame> = fields
        .iter()
        .enumerate()
        .map(|(i, f)| circle_frame(&topo, f, i as f64 * dt, 10 * i as u64))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let toml = "[scene]\nname = \"synthetic\"\n";
    write_recording(&path, toml, &topo, &frames, objects).unwrap();
    let out = dir.path().join("tables");
    let params = TrackParams {
        max_speed: 2.0,
        ..Default::default()
    };
    let summary = track_recording(&path, &out, &params).unwrap();
    let sha = file_sha256(&path).unwrap();
    let (objects, m1) = read_table::<ObjectRow>(&table_path::<ObjectRow>(&out)).unwrap();
    let (defects, m2) = read_table::<DefectRow>(&table_path::<DefectRow>(&out)).unwrap();
    let (tracks, m3) = read_table::<TrackRow>(&table_path::<TrackRow>(&out)).unwrap();
    let (events, m4) = read_table::<EventRow>(&table_path::<EventRow>(&out)).unwrap();
    for m in [m1, m2, m3, m4] {
        assert_eq!(m.source_hash, sha);
        assert_eq!(m.run_config, toml);
        assert_eq!(m.schema_version, activenem_schemas::SCHEMA_VERSION);
    }
    assert_eq!(objects.len(), fields.len());
    assert!(summary.identity_failures.is_empty());
    assert!(summary.other_charge_frames.is_empty());
    // every track is continuous: one defect row per frame from birth to death
    for tr in &tracks {
        let frames: Vec<u64> = defects
            .iter()
            .filter(|d| d.track_id == tr.id)
            .map(|d| d.frame.expect("frames only"))
            .collect();
        let last = tr.death_frame.unwrap_or(fields.len() as u64 - 1);
        assert_eq!(
            frames,
            (tr.birth_frame.expect("seen in a frame")..=last).collect::<Vec<_>>(),
            "track {tr:?}"
        );
        assert!(
            defects
                .iter()
                .filter(|d| d.track_id == tr.id)
                .all(|d| d.charge == tr.charge)
        );
    }
    // the object table's counts match the defect rows; a frame without a
    // director has neither charges nor defects
    for o in &objects {
        if o.m_o.is_nan() {
            assert!(o.m_wall.is_nan(), "frame {}", o.frame);
            assert_eq!((o.n_plus, o.n_minus, o.n_other), (0, 0, 0));
            assert!(defects.iter().all(|d| d.frame != Some(o.frame)));
            continue;
        }
        let n = |q: f64| {
            defects
                .iter()
                .filter(|d| d.frame == Some(o.frame) && d.charge == q)
                .count() as u32
        };
        assert_eq!((o.n_plus, o.n_minus, o.n_other), (n(0.5), n(-0.5), 0));
        let bulk: f64 = defects
            .iter()
            .filter(|d| d.frame == Some(o.frame))
            .map(|d| d.charge)
            .sum();
        assert_eq!(bulk, o.m_wall - o.m_o, "frame {}", o.frame);
    }
    Tables {
        objects,
        defects,
        tracks,
        events,
        summary,
    }
}

/// A pair forms in the bulk, drifts apart, comes back and annihilates.
/// An event as (kind, place, frame, dm_o, dm_wall, balanced).
type EventKey<'a> = (&'a str, &'a str, u64, f64, f64, bool);

/// The one event of `t` and its travel; fails if there is not exactly one.
fn only_event(t: &Tables) -> (EventKey<'_>, Option<f64>) {
    assert_eq!(t.events.len(), 1, "{:?}", t.events);
    let e = &t.events[0];
    (
        (
            e.kind.as_str(),
            e.place.as_str(),
            e.frame.expect("at a frame"),
            e.dm_o,
            e.dm_wall,
            e.balanced,
        ),
        e.travel,
    )
}

#[test]
fn pair_forms_and_annihilates() {
    let x_o = |i: usize| (0.2 + 0.01 * i as f64 * DT, 0.0);
    let sep = [
        0.0, 0.0, 0.0, 0.3, 0.4, 0.5, 0.6, 0.7, 0.6, 0.5, 0.4, 0.3, 0.0, 0.0,
    ];
    let fields: Vec<SyntheticField> = sep
        .iter()
        .enumerate()
        .map(|(i, &s)| SyntheticField {
            object_centre: x_o(i),
            background: 0.3,
            defects: if s > 0.0 {
                vec![(-1.3, 0.2 - s / 2.0, 0.5), (-1.3, 0.2 + s / 2.0, -0.5)]
            } else {
                vec![]
            },
            ..Default::default()
        })
        .collect();
    let t = run(&fields, &[]);
    assert_eq!(t.tracks.len(), 2);
    assert_eq!(t.events.len(), 2, "{:?}", t.events);
    let (f, a) = (&t.events[0], &t.events[1]);
    assert_eq!(
        (
            f.kind.as_str(),
            f.place.as_str(),
            f.frame.expect("at a frame")
        ),
        ("pair_formation", "bulk", 3)
    );
    assert_eq!(
        (
            a.kind.as_str(),
            a.place.as_str(),
            a.frame.expect("at a frame")
        ),
        ("pair_annihilation", "bulk", 12)
    );
    assert!(f.balanced && a.balanced);
    assert_eq!((f.dm_o, f.dm_wall, a.dm_o, a.dm_wall), (0.0, 0.0, 0.0, 0.0));
    assert!(
        (f.x + 1.3).abs() < 0.02 && (f.y - 0.2).abs() < 0.02,
        "{f:?}"
    );
    let plus = t.tracks.iter().find(|tr| tr.charge == 0.5).unwrap();
    let minus = t.tracks.iter().find(|tr| tr.charge == -0.5).unwrap();
    assert_eq!((f.track_a, f.track_b), (Some(plus.id), Some(minus.id)));
    for tr in &t.tracks {
        assert_eq!(
            (
                tr.birth_frame.expect("seen in a frame"),
                tr.birth_kind.as_str()
            ),
            (3, "pair_formation")
        );
        assert_eq!(tr.death_frame, Some(11));
        assert_eq!(tr.death_kind.as_deref(), Some("pair_annihilation"));
        assert!((tr.death_t.unwrap() - 1.1).abs() < 1e-12);
    }
    // positions follow the prescribed path
    let mut worst: f64 = 0.0;
    for d in &t.defects {
        let s = sep[d.frame.expect("frames only") as usize];
        let want = if d.charge > 0.0 {
            0.2 - s / 2.0
        } else {
            0.2 + s / 2.0
        };
        worst = worst.max((d.x + 1.3).hypot(d.y - want));
        assert!(d.lam1 > 0.49);
    }
    println!("pair: worst core position error {worst:.2e}");
    assert!(worst < 0.02);
    // no /object messages: U from finite differences of x_o, Omega unknown
    for o in &t.objects {
        assert_eq!((o.m_o, o.m_wall), (0.0, 0.0));
        assert!((o.u_x - 0.01).abs() < 1e-9 && o.u_y.abs() < 1e-12, "{o:?}");
        assert!(o.omega.is_nan());
        assert!((o.r - o.x.hypot(o.y)).abs() < 1e-15);
    }
    assert_eq!(t.summary.n_unbalanced, 0);
}

/// A `-1/2` leaves the object: `m_o` goes from 1/2 to 1.
#[test]
fn minus_half_emitted_from_object() {
    let xo = (0.1, 0.05);
    let dir = (0.4f64.cos(), 0.4f64.sin());
    let fields: Vec<SyntheticField> = (0..10)
        .map(|i| {
            let rho = 0.75 + 0.1 * i as f64;
            SyntheticField {
                object_centre: xo,
                object_winding: 1.0,
                defects: vec![(xo.0 + rho * dir.0, xo.1 + rho * dir.1, -0.5)],
                ..Default::default()
            }
        })
        .collect();
    let objects: Vec<proto::ObjectState> = (0..40)
        .map(|i| proto::ObjectState {
            t: i as f64 * 0.025,
            x_o: xo.0,
            y_o: xo.1,
            u_x: 0.001 * i as f64,
            omega: -0.002 * i as f64,
            force_pressure_x: 0.5 * i as f64,
            force_viscous_x: -0.25 * i as f64,
            force_active_y: 0.125 * i as f64,
            ..Default::default()
        })
        .collect();
    let t = run(&fields, &objects);
    let m_o: Vec<f64> = t.objects.iter().map(|o| o.m_o).collect();
    assert_eq!(m_o, [0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    assert!(t.objects.iter().all(|o| o.m_wall == 0.5));
    assert_eq!(t.events.len(), 1, "{:?}", t.events);
    let e = &t.events[0];
    assert_eq!(
        (
            e.kind.as_str(),
            e.place.as_str(),
            e.frame.expect("at a frame")
        ),
        ("object_emission", "object", 3)
    );
    assert_eq!((e.dm_o, e.dm_wall, e.balanced), (0.5, 0.0, true));
    assert_eq!(t.tracks.len(), 1);
    assert_eq!(t.tracks[0].birth_kind, "object_emission");
    assert_eq!(t.tracks[0].death_kind, None);
    // U, Omega and the summed force from the nearest /object message
    // (t = 0.1 i = 0.025 (4 i))
    for o in &t.objects {
        let j = (o.t / 0.025).round();
        assert!((o.u_x - 0.001 * j).abs() < 1e-12 && (o.omega + 0.002 * j).abs() < 1e-12);
        assert_eq!((o.f_x, o.f_y), (Some(0.25 * j), Some(0.125 * j)), "{o:?}");
    }
}

/// A `+1/2` reaches the wall and is absorbed: `m_wall` goes from 1/2 to 0.
#[test]
fn plus_half_absorbed_at_wall() {
    let dir = (0.3f64.cos(), 0.3f64.sin());
    let fields: Vec<SyntheticField> = (0..9)
        .map(|i| {
            let rho = 1.45 + 0.1 * i as f64;
            SyntheticField {
                object_centre: (-0.2, 0.0),
                background: -0.4,
                defects: vec![(rho * dir.0, rho * dir.1, 0.5)],
                ..Default::default()
            }
        })
        .collect();
    let t = run(&fields, &[]);
    let m_wall: Vec<f64> = t.objects.iter().map(|o| o.m_wall).collect();
    assert_eq!(m_wall, [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0]);
    assert!(t.objects.iter().all(|o| o.m_o == 0.0));
    assert_eq!(t.events.len(), 1, "{:?}", t.events);
    let e = &t.events[0];
    assert_eq!(
        (
            e.kind.as_str(),
            e.place.as_str(),
            e.frame.expect("at a frame")
        ),
        ("wall_absorption", "wall", 6)
    );
    assert_eq!((e.dm_o, e.dm_wall, e.balanced), (0.0, -0.5, true));
    assert_eq!(t.tracks.len(), 1);
    let tr = &t.tracks[0];
    assert_eq!(
        (tr.birth_kind.as_str(), tr.birth_frame),
        ("initial", Some(0))
    );
    assert_eq!(
        (tr.death_frame, tr.death_kind.as_deref()),
        (Some(5), Some("wall_absorption"))
    );
    // orientation of the +1/2 is recorded: theta = arg/2 - 0.4 gives -0.8
    for d in &t.defects {
        let o = d.orientation.unwrap();
        assert!((o + 0.8).abs() < 0.1, "orientation {o}");
    }
}

/// A defect that vanishes in the bulk breaks the balance and is flagged.
#[test]
fn vanishing_defect_is_unbalanced() {
    let fields: Vec<SyntheticField> = (0..5)
        .map(|i| SyntheticField {
            defects: if i < 3 {
                vec![(0.0, 1.5, -0.5)]
            } else {
                vec![]
            },
            ..Default::default()
        })
        .collect();
    let t = run(&fields, &[]);
    assert!(t.summary.n_unbalanced >= 1);
    assert!(t.events.iter().all(|e| !e.balanced));
    assert!(
        t.events
            .iter()
            .any(|e| e.kind == "unbalanced" && e.place == "bulk" && e.frame == Some(3))
    );
    assert!(
        t.events
            .iter()
            .any(|e| e.kind == "unbalanced" && e.place == "wall" && e.dm_wall == 0.5)
    );
    assert_eq!(t.tracks[0].death_kind.as_deref(), Some("unbalanced"));
    assert!(!t.summary.warnings.is_empty());
}

/// The paper's limit-cycle event: a uniform object (`m_o = 0`) sheds two
/// `-1/2` defects at once and becomes `m_o = +1`; then a `+1/2` appears at
/// the wall, crosses the bulk and is absorbed by the object (`m_o = 3/2`).
#[test]
fn two_minus_halves_shed_then_plus_half_absorbed() {
    let xo = (-0.2, 0.1);
    let d1 = (1.2f64.cos(), 1.2f64.sin());
    let d2 = ((-1.6f64).cos(), (-1.6f64).sin());
    let d3 = (2.9f64.cos(), 2.9f64.sin());
    let fields: Vec<SyntheticField> = (0..12)
        .map(|i| {
            let rho = (0.75 + 0.1 * i as f64).min(1.5);
            // the +1/2 leaves the wall at frame 5 and enters the object at frame 10
            let rho3 = 1.65 - 0.15 * (i as f64 - 5.0);
            let mut defects = vec![
                (xo.0 + rho * d1.0, xo.1 + rho * d1.1, -0.5),
                (xo.0 + rho * d2.0, xo.1 + rho * d2.1, -0.5),
            ];
            if i >= 5 {
                defects.push((xo.0 + rho3 * d3.0, xo.1 + rho3 * d3.1, 0.5));
            }
            SyntheticField {
                object_centre: xo,
                object_winding: 1.0,
                defects,
                ..Default::default()
            }
        })
        .collect();
    let t = run(&fields, &[]);
    let m_o: Vec<f64> = t.objects.iter().map(|o| o.m_o).collect();
    let m_wall: Vec<f64> = t.objects.iter().map(|o| o.m_wall).collect();
    println!("m_o {m_o:?}\nm_wall {m_wall:?}\nevents {:#?}", t.events);
    assert_eq!(&m_o[..5], &[0.0, 0.0, 0.0, 1.0, 1.0]);
    let kinds: Vec<(&str, u64, f64, f64, bool)> = t
        .events
        .iter()
        .map(|e| {
            (
                e.kind.as_str(),
                e.frame.expect("at a frame"),
                e.dm_o,
                e.dm_wall,
                e.balanced,
            )
        })
        .collect();
    assert_eq!(&m_o[5..], &[1.0, 1.0, 1.0, 1.0, 1.0, 1.5, 1.5]);
    assert_eq!(
        &m_wall[..],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    );
    let absorbed_at = 10;
    assert_eq!(
        kinds,
        [
            ("object_emission", 3, 0.5, 0.0, true),
            ("object_emission", 3, 0.5, 0.0, true),
            ("wall_emission", 5, 0.0, 0.5, true),
            ("object_absorption", absorbed_at, 0.5, 0.0, true),
        ]
    );
}

/// A pair that forms between two frames one output interval (1) apart and
/// is first seen 0.8 apart (beyond pair_distance 0.5): one balanced pair
/// formation, whose travel is the separation (emitting both from the
/// object, 0.55 away each, would balance too, with more motion).
#[test]
fn a_pair_formed_between_two_frames_is_one_event() {
    let fields: Vec<SyntheticField> = (0..6)
        .map(|i| SyntheticField {
            object_centre: (0.3, 0.0),
            background: 0.2,
            defects: if i >= 3 {
                let s = 0.8 + 0.05 * (i - 3) as f64;
                vec![(-1.25, 0.1 - s / 2.0, 0.5), (-1.25, 0.1 + s / 2.0, -0.5)]
            } else {
                vec![]
            },
            ..Default::default()
        })
        .collect();
    let t = run_every(&fields, &[], 1.0);
    let (e, travel) = only_event(&t);
    assert_eq!(e, ("pair_formation", "bulk", 3, 0.0, 0.0, true));
    assert!((travel.unwrap() - 0.8).abs() < 0.02, "{travel:?}");
    assert_eq!(t.summary.n_unbalanced, 0);
}

/// The object 0.01 from the wall; a half-unit of winding moves from the
/// object to the wall between two frames with nothing in the bulk (a +1/2
/// crossing the gap faster than a frame): m_o and m_wall fall by 1/2
/// together, one balanced gap transfer.
#[test]
fn a_half_defect_across_a_narrow_gap_is_one_gap_transfer() {
    let fields: Vec<SyntheticField> = (0..5)
        .map(|i| SyntheticField {
            object_centre: (0.99, 0.0),
            object_winding: if i < 2 { 0.5 } else { 0.0 },
            ..Default::default()
        })
        .collect();
    let t = run(&fields, &[]);
    let m: Vec<(f64, f64)> = t.objects.iter().map(|o| (o.m_o, o.m_wall)).collect();
    assert_eq!(m[1], (0.5, 0.5));
    assert_eq!(m[2], (0.0, 0.0));
    assert_eq!(
        only_event(&t).0,
        ("gap_transfer", "gap", 2, -0.5, -0.5, true)
    );
    assert!(t.defects.is_empty());
}

/// A -1/2 emitted by the object and first seen 0.45 from its surface (beyond
/// boundary_distance 0.3) one output interval (1) later, while m_o rises by
/// 1/2: within max_speed x interval of the object, so an object emission,
/// balanced, with that distance as its travel.
#[test]
fn an_emission_first_seen_far_from_the_object_is_the_objects() {
    let xo = (0.1, 0.0);
    // inside the object (radius 1) until frame 2, then 0.45 out
    let fields: Vec<SyntheticField> = (0..5)
        .map(|i| SyntheticField {
            object_centre: xo,
            object_winding: 1.0,
            defects: vec![(
                xo.0 - if i < 2 {
                    0.7
                } else {
                    1.45 + 0.02 * (i - 2) as f64
                },
                0.0,
                -0.5,
            )],
            ..Default::default()
        })
        .collect();
    let t = run_every(&fields, &[], 1.0);
    let m_o: Vec<f64> = t.objects.iter().map(|o| o.m_o).collect();
    assert_eq!(m_o, [0.5, 0.5, 1.0, 1.0, 1.0]);
    let (e, travel) = only_event(&t);
    assert_eq!(e, ("object_emission", "object", 2, 0.5, 0.0, true));
    assert!((travel.unwrap() - 0.45).abs() < 0.03, "{travel:?}");
}

/// A field that turns isotropic (to 1e-13, below the detector's director
/// floor) and orders again: the tracks end at the last frame with a
/// director, marked `isotropic`, no event is made of the gap, and the
/// defects after it start new tracks as in a first frame.
#[test]
fn isotropic_frames_end_tracks_without_events() {
    let lam1_far = [0.02, 0.02, 0.02, 0.5 - 1e-13, 0.5 - 1e-13, 0.02, 0.02];
    let fields: Vec<SyntheticField> = lam1_far
        .iter()
        .map(|&l| SyntheticField {
            object_centre: (0.2, 0.0),
            background: 0.3,
            defects: vec![(-1.3, -0.1, 0.5), (-1.3, 0.5, -0.5)],
            lam1_far: l,
            ..Default::default()
        })
        .collect();
    let t = run(&fields, &[]);
    assert!(t.events.is_empty(), "{:?}", t.events);
    let m_o: Vec<f64> = t.objects.iter().map(|o| o.m_o).collect();
    assert!(m_o[3].is_nan() && m_o[4].is_nan(), "{m_o:?}");
    assert!([0, 1, 2, 5, 6].iter().all(|&i| m_o[i] == 0.0), "{m_o:?}");
    let ends: Vec<_> = t
        .tracks
        .iter()
        .map(|tr| {
            (
                tr.charge,
                tr.birth_frame,
                tr.birth_kind.as_str(),
                tr.death_frame,
                tr.death_kind.as_deref(),
            )
        })
        .collect();
    assert_eq!(
        ends,
        [
            (-0.5, Some(0), "initial", Some(2), Some("isotropic")),
            (0.5, Some(0), "initial", Some(2), Some("isotropic")),
            (-0.5, Some(5), "initial", None, None),
            (0.5, Some(5), "initial", None, None),
        ]
    );
}
