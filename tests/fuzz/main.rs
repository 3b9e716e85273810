//! Fuzzing of every reader of outside bytes: recordings (MCAP), tables
//! (Parquet), scenario files and sweep files (TOML), and checkpoints (a
//! `/checkpoint` message handed to `Simulation::restore`).
//!
//! Each target takes bytes and must return (an error or a value), never
//! panic. The mutations know the formats: MCAP records are cut, dropped,
//! repeated, swapped and given lying lengths, and the messages of an
//! uncompressed copy are mutated in place so that protobuf decoding is
//! reached (an lz4 copy reaches that decoder); Parquet footers get lying lengths; TOML trees get extreme or
//! mistyped values, missing and unknown keys; checkpoints get NaN, huge and
//! truncated arrays. The generator is a fixed-seed SplitMix64, so a run is
//! reproducible.
//!
//! - `corpus_and_reproducers_are_handled`: the default test run replays the
//!   corpus (`tests/fuzz/corpus`, the shipped scenes and sweeps) and every
//!   reproducer in `tests/fuzz/regressions/<target>/` (inputs that once
//!   crashed a reader), a fraction of a second.
//! - `fuzz_every_reader` (ignored; `.ci/run` runs it): a fixed number of
//!   mutants per target (about 20 s each on a 2-core CI machine; times
//!   `ACTIVENEM_FUZZ_SCALE`, default 1) from seed `ACTIVENEM_FUZZ_SEED`
//!   (default 1), printing the count and the time per target. A count, not
//!   a time budget, so that the campaign tries the same inputs on a fast
//!   machine and a slow one, and passes or fails alike on both. An
//!   input that panics is saved to `tests/fuzz/regressions/<target>/` and
//!   fails the test; the input being tried is kept in
//!   `$CARGO_TARGET_TMPDIR/fuzz-current-<target>` so that an abort (an
//!   allocation failure) leaves its reproducer too.

use activenem_schemas::proto;
use activenem_schemas::recording::{Recording, rewritten};
use activenem_schemas::scenario::Scenario;
use activenem_schemas::tables::{EventRow, ObjectRow, SummaryRow, read_table};
use prost::Message as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// SplitMix64: a small, fixed, well-mixed generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in 0..n (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
}

fn here() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz")
}

fn corpus(name: &str) -> Vec<u8> {
    std::fs::read(here().join("corpus").join(name)).unwrap()
}

/// Lengths a lying header might hold, relative to the true one.
fn lying_lengths(truth: u64, remaining: u64) -> [u64; 8] {
    [
        0,
        1,
        truth.wrapping_sub(1),
        truth + 1,
        remaining,
        remaining + 1,
        u64::MAX,
        u64::MAX / 2,
    ]
}

/// Generic byte mutations: flips, overwrites with special bytes, inserts,
/// deletes, truncation, splices of the input into itself.
fn mutate_bytes(rng: &mut Rng, b: &mut Vec<u8>) {
    let n = 1 + rng.below(8);
    for _ in 0..n {
        if b.is_empty() {
            b.push(rng.next() as u8);
            continue;
        }
        let i = rng.below(b.len());
        match rng.below(7) {
            0 => b[i] ^= 1 << rng.below(8),
            1 => b[i] = [0x00, 0xff, 0x7f, 0x80, 0x01][rng.below(5)],
            2 => b.insert(i, rng.next() as u8),
            3 => {
                let end = (i + 1 + rng.below(64)).min(b.len());
                b.drain(i..end);
            }
            4 => b.truncate(i),
            5 => {
                let len = rng.below(64).min(b.len() - i);
                let chunk = b[i..i + len].to_vec();
                let at = rng.below(b.len());
                b.splice(at..at, chunk);
            }
            _ => {
                let end = (i + 8).min(b.len());
                for x in &mut b[i..end] {
                    *x = 0xff;
                }
            }
        }
    }
}

// ---------------------------------------------------------------- MCAP

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// The records of an MCAP file: (start, end) of each, after the magic.
fn mcap_records(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut at = MAGIC.len();
    while at + 9 <= b.len() {
        let len = u64::from_le_bytes(b[at + 1..at + 9].try_into().unwrap());
        let Some(end) = (len as usize).checked_add(at + 9) else {
            break;
        };
        if end > b.len() {
            break;
        }
        out.push((at, end));
        at = end;
    }
    out
}

/// MCAP-aware mutation: whole records cut, dropped, repeated or swapped, a
/// record's length replaced by a lie, bytes inside one record changed.
fn mutate_mcap(rng: &mut Rng, b: &mut Vec<u8>) {
    let recs = mcap_records(b);
    if recs.is_empty() || rng.chance(8) {
        mutate_bytes(rng, b);
        return;
    }
    let (s, e) = recs[rng.below(recs.len())];
    match rng.below(6) {
        0 => {
            let lie = lying_lengths((e - s - 9) as u64, (b.len() - s - 9) as u64)[rng.below(8)];
            b[s + 1..s + 9].copy_from_slice(&lie.to_le_bytes());
        }
        1 => {
            b.drain(s..e);
        }
        2 => {
            let rec = b[s..e].to_vec();
            b.splice(s..s, rec);
        }
        3 => {
            let (s2, e2) = recs[rng.below(recs.len())];
            if s2 > e {
                let second = b[s2..e2].to_vec();
                let first = b[s..e].to_vec();
                b.splice(s2..e2, first);
                b.splice(s..e, second);
            }
        }
        4 => b.truncate(s + rng.below(e - s)),
        _ => {
            // inside the record's body
            let mut body = b[s + 9..e].to_vec();
            mutate_bytes(rng, &mut body);
            let mut rec = vec![b[s]];
            let len = if rng.chance(2) {
                body.len() as u64
            } else {
                (e - s - 9) as u64
            };
            rec.extend_from_slice(&len.to_le_bytes());
            rec.extend_from_slice(&body);
            b.splice(s..e, rec);
        }
    }
}

fn target_mcap(bytes: &[u8]) -> bool {
    let Ok(rec) = Recording::from_bytes(Path::new("fuzz.mcap"), bytes.to_vec()) else {
        return false;
    };
    // what every reader does next: the mesh, the frames, the checkpoint
    let _ = rec.mesh();
    for f in rec.frames().take(50) {
        let _ = f;
    }
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("run.mcap");
    std::fs::write(&path, bytes).unwrap();
    activenem_track::track_recording(&path, tmp.path(), &activenem_track::TrackParams::default())
        .is_ok()
}

// ---------------------------------------------------------------- Parquet

fn mutate_parquet(rng: &mut Rng, b: &mut Vec<u8>) {
    let n = b.len();
    if n >= 12 && rng.chance(3) {
        // the footer length, just before the closing PAR1
        let truth = u32::from_le_bytes(b[n - 8..n - 4].try_into().unwrap()) as u64;
        let lie = lying_lengths(truth, (n - 8) as u64)[rng.below(8)] as u32;
        b[n - 8..n - 4].copy_from_slice(&lie.to_le_bytes());
        return;
    }
    if n > 8 && rng.chance(2) {
        // inside the footer (schema, metadata, statistics)
        let truth = u32::from_le_bytes(b[n - 8..n - 4].try_into().unwrap()) as usize;
        let start = n.saturating_sub(8 + truth).max(4);
        if start >= n - 8 {
            mutate_bytes(rng, b);
            return;
        }
        let mut footer = b[start..n - 8].to_vec();
        mutate_bytes(rng, &mut footer);
        b.splice(start..n - 8, footer);
        return;
    }
    mutate_bytes(rng, b);
}

fn target_parquet(bytes: &[u8]) -> bool {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("table.parquet");
    std::fs::write(&path, bytes).unwrap();
    let a = read_table::<ObjectRow>(&path).is_ok();
    let b = read_table::<EventRow>(&path).is_ok();
    let c = read_table::<SummaryRow>(&path).is_ok();
    a || b || c
}

// ---------------------------------------------------------------- TOML

/// Values a user (or a broken tool) might put anywhere.
fn odd_value(rng: &mut Rng) -> toml::Value {
    use toml::Value as V;
    match rng.below(18) {
        0 => V::Float(f64::NAN),
        1 => V::Float(f64::INFINITY),
        2 => V::Float(f64::NEG_INFINITY),
        3 => V::Float(0.0),
        4 => V::Float(-1.0),
        5 => V::Float(1e308),
        6 => V::Float(-1e-308),
        7 => V::Integer(i64::MAX),
        8 => V::Integer(i64::MIN),
        9 => V::Integer(0),
        10 => V::Integer(1 << 40),
        11 => V::String(String::new()),
        12 => V::String("x".repeat(10_000)),
        13 => V::Boolean(true),
        14 => V::Array(vec![]),
        15 => V::Array(vec![V::Float(1e300); 3]),
        16 => V::Table(toml::Table::new()),
        _ => V::String("../../../../etc/passwd".into()),
    }
}

/// Every path to a leaf or table in `t`.
fn paths(t: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        prefix.push(k.clone());
        out.push(prefix.clone());
        if let toml::Value::Table(sub) = v {
            paths(sub, prefix, out);
        }
        prefix.pop();
    }
}

fn at_path<'a>(t: &'a mut toml::Table, p: &[String]) -> Option<&'a mut toml::Table> {
    let mut cur = t;
    for k in p {
        cur = cur.get_mut(k)?.as_table_mut()?;
    }
    Some(cur)
}

/// TOML-aware mutation: a value replaced by an odd one, multiplied or
/// negated, a key removed, an unknown key added, an array emptied or
/// grown; sometimes the text itself is mutated.
fn mutate_toml(rng: &mut Rng, b: &mut Vec<u8>) {
    let Ok(mut t) = String::from_utf8_lossy(b).parse::<toml::Table>() else {
        mutate_bytes(rng, b);
        return;
    };
    for _ in 0..1 + rng.below(3) {
        let mut all = Vec::new();
        paths(&t, &mut Vec::new(), &mut all);
        if all.is_empty() {
            t.insert("x".into(), odd_value(rng));
            continue;
        }
        let p = all[rng.below(all.len())].clone();
        let (last, parent) = p.split_last().unwrap();
        let Some(table) = at_path(&mut t, parent) else {
            continue;
        };
        match rng.below(6) {
            0 => {
                table.remove(last);
            }
            1 => {
                table.insert(format!("{last}_unknown"), odd_value(rng));
            }
            2 => {
                if let Some(v) = table.get_mut(last) {
                    let new = match &*v {
                        toml::Value::Float(x) => toml::Value::Float(-*x * 1e6),
                        toml::Value::Integer(i) => toml::Value::Integer(i.wrapping_mul(-1000)),
                        toml::Value::Array(a) => {
                            let mut a = a.clone();
                            if rng.chance(2) {
                                a.clear();
                            } else if let Some(x) = a.first().cloned() {
                                a.extend(std::iter::repeat_n(x, 5));
                            }
                            toml::Value::Array(a)
                        }
                        other => other.clone(),
                    };
                    *v = new;
                }
            }
            _ => {
                table.insert(last.clone(), odd_value(rng));
            }
        }
    }
    *b = t.to_string().into_bytes();
    if rng.chance(10) {
        mutate_bytes(rng, b);
    }
}

fn target_scenario(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    let Ok(s) = Scenario::from_toml_str(&text, &[]) else {
        return false;
    };
    {
        // what is accepted is recorded, and what is recorded reads back
        let back = Scenario::from_toml_str(&s.to_toml(), &[])
            .unwrap_or_else(|e| panic!("the resolved scenario does not read back: {e}"));
        assert_eq!(back, s, "the resolved scenario reads back differently");
    }
    true
}

fn target_sweep(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    let Ok(file) = toml::from_str::<activenem_sweep::spec::SweepFile>(&text) else {
        return false;
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweeps");
    activenem_sweep::spec::expand(&file, "fuzz", &dir).is_ok()
}

// ---------------------------------------------------------------- checkpoints

/// Checkpoint-aware mutation: the message's numbers and arrays changed
/// (NaN, huge, negative, truncated, grown, renamed, dropped), then
/// sometimes its encoded bytes.
fn mutate_checkpoint(rng: &mut Rng, b: &mut Vec<u8>) {
    let Ok(mut c) = proto::Checkpoint::decode(b.as_slice()) else {
        mutate_bytes(rng, b);
        return;
    };
    let odd = |rng: &mut Rng| -> f64 {
        [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e300, -1e-300, 0.5][rng.below(7)]
    };
    for _ in 0..1 + rng.below(3) {
        match rng.below(8) {
            0 => c.t = odd(rng),
            1 => c.step = [0, 1, u64::MAX, c.step.wrapping_add(1)][rng.below(4)],
            2 => c.dt = odd(rng),
            _ => {
                let arrays = if rng.chance(3) {
                    &mut c.scalars
                } else {
                    &mut c.arrays
                };
                if arrays.is_empty() {
                    continue;
                }
                let i = rng.below(arrays.len());
                let a = &mut arrays[i];
                match rng.below(5) {
                    0 => {
                        arrays.remove(i);
                    }
                    1 => {
                        let n = rng.below(a.values.len() + 1);
                        a.values.truncate(n);
                    }
                    2 => a
                        .values
                        .extend(std::iter::repeat_n(0.25, 1 + rng.below(10))),
                    3 => a.name.push('x'),
                    _ => {
                        if !a.values.is_empty() {
                            let j = rng.below(a.values.len());
                            a.values[j] = odd(rng);
                        }
                    }
                }
            }
        }
    }
    *b = c.encode_to_vec();
    if rng.chance(6) {
        mutate_bytes(rng, b);
    }
}

/// The smoke recording's scenario and checkpoint (bytes).
fn smoke_checkpoint() -> (Scenario, Vec<u8>) {
    let rec = Recording::from_bytes(Path::new("smoke.mcap"), corpus("smoke.mcap")).unwrap();
    let scenario = Scenario::from_toml_str(&rec.config.scenario_toml, &[]).unwrap();
    let ck = rec.last_checkpoint.expect("a checkpoint in the corpus");
    (scenario, ck.encode_to_vec())
}

fn target_checkpoint(scenario: &Scenario, bytes: &[u8]) -> bool {
    let Ok(c) = proto::Checkpoint::decode(bytes) else {
        return false;
    };
    let mut sim = activenem_sim::simulation::Simulation::new(scenario.clone()).unwrap();
    if sim.restore(&c).is_ok() {
        // a state accepted is one the solver can solve the flow of (or
        // refuse with an error): run with the interrupt set does exactly
        // that one solve and stops
        sim.interrupt_flag()
            .store(true, std::sync::atomic::Ordering::Relaxed);
        let _ = sim.run(|_| {});
        return true;
    }
    false
}

// ---------------------------------------------------------------- driver

/// A reader called on bytes: whether it accepted them (read, parsed,
/// restored).
type Reader = Box<dyn Fn(&[u8]) -> bool>;

/// A reader under test: its name, its seeds, its mutator, the call.
struct Target {
    name: &'static str,
    /// Mutants tried per campaign at scale 1 (about 20 s on CI's machine).
    mutants: u64,
    seeds: Vec<Vec<u8>>,
    mutate: fn(&mut Rng, &mut Vec<u8>),
    run: Reader,
}

fn targets() -> Vec<Target> {
    let smoke = corpus("smoke.mcap");
    // copies as other tools write them: uncompressed (so that mutations
    // reach the messages themselves) and lz4
    let plain = rewritten(&smoke, None).unwrap();
    let lz4 = rewritten(&smoke, Some(mcap::Compression::Lz4)).unwrap();
    let scenes: Vec<Vec<u8>> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenarios"))
            .unwrap()
            .map(|e| std::fs::read(e.unwrap().path()).unwrap())
            .collect();
    let sweeps: Vec<Vec<u8>> = ["smoke_grid.toml", "smoke_chain.toml"]
        .iter()
        .map(|n| {
            std::fs::read(
                Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("data/sweeps")
                    .join(n),
            )
            .unwrap()
        })
        .collect();
    let (scenario, ck) = smoke_checkpoint();
    vec![
        Target {
            name: "mcap",
            mutants: 9_000,
            seeds: vec![smoke, plain, lz4],
            mutate: mutate_mcap,
            run: Box::new(target_mcap),
        },
        Target {
            name: "parquet",
            mutants: 60_000,
            seeds: ["object.parquet", "summary.parquet", "events.parquet"]
                .iter()
                .map(|n| corpus(n))
                .collect(),
            mutate: mutate_parquet,
            run: Box::new(target_parquet),
        },
        Target {
            name: "scenario",
            mutants: 80_000,
            seeds: scenes,
            mutate: mutate_toml,
            run: Box::new(target_scenario),
        },
        Target {
            name: "sweep",
            mutants: 100_000,
            seeds: sweeps,
            mutate: mutate_toml,
            run: Box::new(target_sweep),
        },
        Target {
            name: "checkpoint",
            mutants: 30_000,
            seeds: vec![ck],
            mutate: mutate_checkpoint,
            run: Box::new(move |b| target_checkpoint(&scenario, b)),
        },
    ]
}

thread_local! {
    /// Whether a reader is running (its panics are reported by the test).
    static IN_TARGET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `input` on `t`: whether it was accepted, or the panic message.
fn try_input(t: &Target, input: &[u8]) -> Result<bool, String> {
    IN_TARGET.with(|f| f.set(true));
    let result = catch_unwind(AssertUnwindSafe(|| (t.run)(input)));
    IN_TARGET.with(|f| f.set(false));
    result.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic".into())
    })
}

fn regressions(name: &str) -> Vec<PathBuf> {
    let dir = here().join("regressions").join(name);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// Silences the panic message of a reader under test (the test reports
/// it, with its reproducer); any other panic prints as usual.
fn quiet_panics() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !IN_TARGET.with(std::cell::Cell::get) {
            default(info);
        }
    }));
}

#[test]
fn corpus_and_reproducers_are_handled() {
    quiet_panics();
    let mut n = 0;
    for t in targets() {
        // every seed is read (so that mutants start from real input)
        for s in &t.seeds {
            assert_eq!(try_input(&t, s), Ok(true), "{}: a seed is not read", t.name);
            n += 1;
        }
        for p in regressions(t.name) {
            let input = std::fs::read(&p).unwrap();
            let r = try_input(&t, &input);
            assert!(r.is_ok(), "{} panics: {r:?}", p.display());
            n += 1;
        }
    }
    let _ = std::panic::take_hook();
    assert!(n >= 25, "only {n} inputs");
}

#[test]
#[ignore = "the fuzz campaign: a fixed count of mutants per target (times ACTIVENEM_FUZZ_SCALE, default 1); .ci/run runs it"]
fn fuzz_every_reader() {
    let scale: f64 = std::env::var("ACTIVENEM_FUZZ_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|s: &f64| s.is_finite() && *s >= 0.0)
        .unwrap_or(1.0);
    let seed: u64 = std::env::var("ACTIVENEM_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let current_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    quiet_panics();
    let mut crashes = Vec::new();
    for t in targets() {
        let mut rng = Rng(seed ^ (t.name.len() as u64) << 32);
        let current = current_dir.join(format!("fuzz-current-{}", t.name));
        let start = Instant::now();
        let (mut tried, mut accepted) = (0u64, 0u64);
        let mutants = (t.mutants as f64 * scale).round() as u64;
        while tried < mutants {
            let mut input = t.seeds[rng.below(t.seeds.len())].clone();
            // a few rounds of mutation on one seed
            for _ in 0..1 + rng.below(3) {
                (t.mutate)(&mut rng, &mut input);
            }
            std::fs::write(&current, &input).unwrap();
            tried += 1;
            let r = try_input(&t, &input);
            accepted += u64::from(r == Ok(true));
            if let Err(message) = r {
                let dir = here().join("regressions").join(t.name);
                std::fs::create_dir_all(&dir).unwrap();
                let path = dir.join(format!("crash-{seed}-{tried}"));
                std::fs::write(&path, &input).unwrap();
                crashes.push(format!("{}: {message} ({})", t.name, path.display()));
                if crashes.len() > 20 {
                    break;
                }
            }
        }
        println!(
            "fuzz {:<10} {tried:>7} mutants in {:.1} s (seed {seed}), {accepted} accepted",
            t.name,
            start.elapsed().as_secs_f64()
        );
        let _ = std::fs::remove_file(&current);
    }
    let _ = std::panic::take_hook();
    assert!(crashes.is_empty(), "panics:\n{}", crashes.join("\n"));
}
