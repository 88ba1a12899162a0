//! Fault injection for every tool that reads a recording: `mcap info`, `mcap recover` (both CRC
//! policies), `export` and replay's loader, fed real recordings (the node's message types,
//! zstd, lz4 and uncompressed chunks) with bytes flipped, runs of bytes flipped, declared sizes
//! overwritten, and the file cut short at many offsets.
//!
//! What must hold for every damaged file: no tool panics, aborts or hangs; `recover` keeps every
//! message of every chunk that ends before the first damaged byte, and writes a valid, indexed
//! file; `info` and the replay loader see at least those messages too. The bulk runs through the
//! library in-process (each case on its own thread with a watchdog, so a hang is reported, not
//! waited for); a handful of cases run through the real binary to check that exit codes are 0 or
//! 1 and never a signal. `SH_CARDIO_FAULTS_BINARY=all` sends every case through the binary,
//! and `SH_CARDIO_FAULTS_BIN=/path/to/sh_cardio` picks another binary (e.g. an older build, to
//! count what it crashes on).
//!
//! Seeds are fixed, so every run damages the same bytes; nothing here measures time.

mod record_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use mcap::records::op;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngAlgorithm, TestRng, TestRunner};
use sh_cardio::record::export::{export_csv, Decoders};
use sh_cardio::record::scan::{scan, BadCrcPolicy, ScanEvent};
use sh_cardio::record::writer::{Ros2Writer, WriterOptions};
use sh_cardio::record::{info, recover, Compression};

/// Messages per chunk: the writer is flushed after this many, so a fixture has a dozen chunks.
const MESSAGES_PER_CHUNK: usize = 40;

/// A call that has not returned after this long is taken to hang. Far above what any case
/// needs (milliseconds); a watchdog, not a timing assertion.
const WATCHDOG: Duration = Duration::from_secs(120);

/// Seeded cases per fixture: single-byte flips, multi-byte flips, truncations.
const SINGLE_FLIPS: usize = 150;
const MULTI_FLIPS: usize = 40;
const TRUNCATIONS: usize = 40;

/// splitmix64: a tiny deterministic generator, so the cases do not depend on a crate's stream.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn nonzero_byte(&mut self) -> u8 {
        1 + (self.next() % 255) as u8
    }
}

/// Where one chunk record lies in a fixture and how many messages the file holds up to its end.
#[derive(Debug, Clone, Copy)]
struct ChunkSpan {
    /// Offset of the chunk record's opcode.
    start: usize,
    /// Offset just past the chunk record.
    end: usize,
    /// Messages in this chunk and every chunk before it.
    messages_through: u64,
}

/// A message as written: log time, publish time, payload. What a reader may hand back for a
/// damaged file under the default CRC policy: these, or nothing, never something else.
type Original = (u64, u64, Vec<u8>);

/// A real recording and the layout of its chunks.
struct Fixture {
    name: &'static str,
    bytes: Vec<u8>,
    chunks: Vec<ChunkSpan>,
    messages: u64,
    originals: Arc<BTreeSet<Original>>,
}

impl Fixture {
    /// Messages of the chunks that end at or before `offset` (the first damaged byte, or the
    /// length a file was cut to): what recovery must keep.
    fn intact_before(&self, offset: usize) -> u64 {
        self.chunks
            .iter()
            .take_while(|c| c.end <= offset)
            .last()
            .map_or(0, |c| c.messages_through)
    }
}

/// Records the node's message mix (a few seconds at 50 Hz) with `compression`, one chunk per
/// [`MESSAGES_PER_CHUNK`] messages, finished with summary and indexes.
fn fixture(name: &'static str, compression: Compression) -> Fixture {
    let specs = record_support::topic_specs();
    let stream = record_support::sample_stream(4.0, 50.0);
    let options = WriterOptions {
        compression,
        ..WriterOptions::default()
    };
    let mut writer = Ros2Writer::new(Cursor::new(Vec::new()), options).unwrap();
    let channels: BTreeMap<String, _> = specs
        .iter()
        .map(|s| (s.topic.clone(), writer.add_topic(s).unwrap()))
        .collect();
    writer
        .write_metadata(
            "sh_cardio.run",
            &BTreeMap::from([("seed".to_string(), "42".to_string())]),
        )
        .unwrap();
    for (i, m) in stream.iter().enumerate() {
        writer
            .write(
                channels[m.topic],
                m.log_time_ns,
                m.publish_time_ns,
                &m.payload,
            )
            .unwrap();
        if (i + 1) % MESSAGES_PER_CHUNK == 0 {
            writer.flush().unwrap();
        }
    }
    let bytes = writer.finish().unwrap().0.into_inner();
    let mut through = 0;
    let chunks = chunk_spans(&bytes)
        .into_iter()
        .map(|(start, end, messages)| {
            through += messages;
            ChunkSpan {
                start,
                end,
                messages_through: through,
            }
        })
        .collect();
    assert_eq!(through, stream.len() as u64, "every message is in a chunk");
    Fixture {
        name,
        bytes,
        chunks,
        messages: stream.len() as u64,
        originals: Arc::new(
            stream
                .iter()
                .map(|m| (m.log_time_ns, m.publish_time_ns, m.payload.clone()))
                .collect(),
        ),
    }
}

/// `(start, end, messages)` of every chunk record of an intact file, read with mcap's own
/// reader.
fn chunk_spans(bytes: &[u8]) -> Vec<(usize, usize, u64)> {
    let mut reader =
        LinearReader::new_with_options(LinearReaderOptions::default().with_emit_chunks(true));
    let mut fed = false;
    let mut offset = mcap::MAGIC.len();
    let mut spans = Vec::new();
    while let Some(event) = reader.next_event() {
        match event.unwrap() {
            LinearReadEvent::ReadRequest(_) => {
                if fed {
                    reader.notify_read(0);
                } else {
                    reader.insert(bytes.len()).copy_from_slice(bytes);
                    reader.notify_read(bytes.len());
                    fed = true;
                }
            }
            LinearReadEvent::Record { opcode, data } => {
                let end = offset + 9 + data.len();
                if opcode == op::CHUNK {
                    let Ok(mcap::records::Record::Chunk { header, data }) =
                        mcap::parse_record(opcode, data)
                    else {
                        panic!("chunk at {offset} does not parse");
                    };
                    let messages = mcap::read::ChunkReader::new(header, &data)
                        .unwrap()
                        .filter(|r| matches!(r, Ok(mcap::records::Record::Message { .. })))
                        .count() as u64;
                    spans.push((offset, end, messages));
                }
                if opcode == op::DATA_END {
                    break;
                }
                offset = end;
            }
        }
    }
    spans
}

fn fixtures() -> Vec<Fixture> {
    vec![
        fixture("zstd", Compression::Zstd),
        fixture("lz4", Compression::Lz4),
        fixture("none", Compression::None),
    ]
}

/// What was done to a file.
#[derive(Debug, Clone)]
enum Damage {
    /// `bytes[offset] ^= mask` for each pair.
    Flip(Vec<(usize, u8)>),
    /// The file ends after `len` bytes.
    Truncate(usize),
    /// A little-endian u64 field overwritten (a declared size or length).
    SetU64 { offset: usize, value: u64 },
}

impl Damage {
    fn apply(&self, bytes: &[u8]) -> Vec<u8> {
        let mut out = bytes.to_vec();
        match self {
            Damage::Flip(flips) => {
                for &(offset, mask) in flips {
                    out[offset] ^= mask;
                }
            }
            Damage::Truncate(len) => out.truncate(*len),
            Damage::SetU64 { offset, value } => {
                out[*offset..*offset + 8].copy_from_slice(&value.to_le_bytes());
            }
        }
        out
    }

    /// The first byte that differs from the intact file.
    fn first_offset(&self) -> usize {
        match self {
            Damage::Flip(flips) => flips.iter().map(|f| f.0).min().unwrap_or(usize::MAX),
            Damage::Truncate(len) => *len,
            Damage::SetU64 { offset, .. } => *offset,
        }
    }
}

/// One damaged file and what recovery owes.
#[derive(Debug, Clone)]
struct Case {
    fixture: &'static str,
    label: String,
    bytes: Vec<u8>,
    /// Messages of the chunks before the damage.
    must_keep: u64,
    /// Every message of the intact file.
    originals: Arc<BTreeSet<Original>>,
}

fn case(f: &Fixture, label: String, damage: Damage) -> Case {
    Case {
        fixture: f.name,
        label: format!("{} {label} {damage:?}", f.name),
        bytes: damage.apply(&f.bytes),
        must_keep: f.intact_before(damage.first_offset()),
        originals: f.originals.clone(),
    }
}

/// The declared sizes of each chunk, overwritten with values no chunk has: the fields an
/// allocation could be made to trust.
fn declared_size_cases(f: &Fixture) -> Vec<Case> {
    let mut cases = Vec::new();
    for (k, chunk) in f.chunks.iter().enumerate().take(3) {
        // Chunk record body: start time, end time, uncompressed size, CRC, compression, size.
        let uncompressed_size_at = chunk.start + 9 + 16;
        let compression_len = u32::from_le_bytes(
            f.bytes[uncompressed_size_at + 12..uncompressed_size_at + 16]
                .try_into()
                .unwrap(),
        ) as usize;
        let compressed_size_at = uncompressed_size_at + 16 + compression_len;
        let first_inner_len_at = compressed_size_at + 8 + 1;
        for value in [u64::MAX, u64::MAX - 8, 1 << 40, 1 << 33, 1 << 31, 1 << 27] {
            let label = format!("chunk {k} uncompressed_size");
            let damage = Damage::SetU64 {
                offset: uncompressed_size_at,
                value,
            };
            cases.push(case(f, label, damage));
            let damage = Damage::SetU64 {
                offset: compressed_size_at,
                value,
            };
            cases.push(case(f, format!("chunk {k} compressed_size"), damage));
            if f.name == "none" {
                // The first record inside an uncompressed chunk is in the clear.
                let damage = Damage::SetU64 {
                    offset: first_inner_len_at,
                    value,
                };
                cases.push(case(
                    f,
                    format!("chunk {k} first inner record length"),
                    damage,
                ));
            }
        }
    }
    cases
}

/// Every case for one fixture, from `seed`.
fn cases(f: &Fixture, seed: u64) -> Vec<Case> {
    let mut rng = SplitMix(seed);
    let len = f.bytes.len();
    let mut cases = Vec::new();
    for i in 0..SINGLE_FLIPS {
        let flip = (rng.below(len), rng.nonzero_byte());
        cases.push(case(
            f,
            format!("single flip #{i}"),
            Damage::Flip(vec![flip]),
        ));
    }
    for i in 0..MULTI_FLIPS {
        // Half scattered over the file, half a burst (a damaged sector).
        let n = 2 + rng.below(15);
        let flips = if i % 2 == 0 {
            (0..n)
                .map(|_| (rng.below(len), rng.nonzero_byte()))
                .collect()
        } else {
            let at = rng.below(len - n);
            (0..n).map(|j| (at + j, rng.nonzero_byte())).collect()
        };
        cases.push(case(f, format!("multi flip #{i}"), Damage::Flip(flips)));
    }
    for i in 0..TRUNCATIONS {
        let cut = rng.below(len);
        cases.push(case(f, format!("cut #{i}"), Damage::Truncate(cut)));
    }
    // Cuts at the edges that matter: inside the magic and header, at and around chunk ends.
    for cut in [0, 1, 7, 8, 9, 12, 20, 40] {
        cases.push(case(f, "cut early".into(), Damage::Truncate(cut)));
    }
    for chunk in f.chunks.iter().step_by(3) {
        for cut in [chunk.end - 1, chunk.end, chunk.end + 1] {
            cases.push(case(f, "cut at chunk end".into(), Damage::Truncate(cut)));
        }
    }
    cases.extend(declared_size_cases(f));
    cases
}

fn all_cases(fixtures: &[Fixture]) -> Vec<Case> {
    fixtures
        .iter()
        .enumerate()
        .flat_map(|(i, f)| cases(f, 0x5eed_0000 + i as u64))
        .collect()
}

/// What the library tools made of one damaged file.
#[derive(Debug)]
struct Outcome {
    info_messages: Option<u64>,
    recovered_drop: Option<u64>,
    recovered_keep: Option<u64>,
    replay_messages: Option<u64>,
    problems: Vec<String>,
}

/// Checks that a recovered file is a valid, indexed MCAP holding `expected` messages, each of
/// them one of `originals` when given (the default policy never passes on altered messages).
fn check_recovered(
    path: &Path,
    expected: u64,
    originals: Option<&BTreeSet<Original>>,
    problems: &mut Vec<String>,
) {
    let bytes = std::fs::read(path).unwrap();
    let summary = match mcap::Summary::read(&bytes) {
        Ok(Some(summary)) => summary,
        other => {
            problems.push(format!("recovered file has no readable summary: {other:?}"));
            return;
        }
    };
    let stats = summary.stats.map(|s| s.message_count);
    let streamed = mcap::MessageStream::new(&bytes).map(|s| s.count() as u64);
    if stats != Some(expected) || streamed.as_ref().ok() != Some(&expected) {
        problems.push(format!(
            "recovered file: report says {expected} messages, statistics {stats:?}, stream {streamed:?}"
        ));
    }
    if let (Some(originals), Ok(stream)) = (originals, mcap::MessageStream::new(&bytes)) {
        let altered = stream
            .filter_map(Result::ok)
            .filter(|m| {
                !originals.contains(&(m.log_time, m.publish_time, m.data.clone().into_owned()))
            })
            .count();
        if altered > 0 {
            problems.push(format!("recovered file holds {altered} altered messages"));
        }
    }
}

/// Runs every tool on `case` in `dir` through the library.
fn run_library_tools(case: &Case, dir: &Path) -> Outcome {
    let input = dir.join("damaged.mcap");
    std::fs::write(&input, &case.bytes).unwrap();
    let mut problems = Vec::new();

    let info_messages = info::info_file(&input).ok().map(|i| i.messages);

    let mut recovered = [None, None];
    for (slot, policy) in [BadCrcPolicy::Drop, BadCrcPolicy::Keep]
        .into_iter()
        .enumerate()
    {
        let output = dir.join(format!("recovered-{slot}.mcap"));
        match recover::recover_file(&input, &output, policy) {
            Ok(report) => {
                let originals = (policy == BadCrcPolicy::Drop).then_some(&*case.originals);
                check_recovered(&output, report.messages, originals, &mut problems);
                recovered[slot] = Some(report.messages);
            }
            Err(_) => {
                if output.exists() {
                    problems.push(format!("{policy:?}: failed recovery left {output:?}"));
                }
            }
        }
    }

    let csv = dir.join("csv");
    let _ = export_csv(&input, &csv, &[], &Decoders::project());

    let replay = sh_cardio::replay::load(&input, &[]).ok();
    if let Some(recording) = &replay {
        let altered = recording
            .messages
            .iter()
            .filter(|m| {
                !case
                    .originals
                    .contains(&(m.log_time_ns, m.publish_time_ns, m.payload.clone()))
            })
            .count();
        if altered > 0 {
            problems.push(format!("replay loaded {altered} altered messages"));
        }
    }
    let replay_messages = replay.map(|r| r.messages.len() as u64);

    Outcome {
        info_messages,
        recovered_drop: recovered[0],
        recovered_keep: recovered[1],
        replay_messages,
        problems,
    }
}

/// The guarantees, checked on one outcome.
fn judge(case: &Case, outcome: &Outcome) -> Vec<String> {
    let mut failures: Vec<String> = outcome.problems.clone();
    let need = case.must_keep;
    if need > 0 {
        let at_least = |what: &str, got: Option<u64>, failures: &mut Vec<String>| {
            if got.is_none_or(|n| n < need) {
                failures.push(format!(
                    "{what}: {got:?} messages, expected at least {need}"
                ));
            }
        };
        at_least("recover", outcome.recovered_drop, &mut failures);
        at_least(
            "recover --keep-bad-crc",
            outcome.recovered_keep,
            &mut failures,
        );
        at_least("info", outcome.info_messages, &mut failures);
        at_least("replay load", outcome.replay_messages, &mut failures);
    }
    if let (Some(drop), Some(keep)) = (outcome.recovered_drop, outcome.recovered_keep) {
        if keep < drop {
            failures.push(format!("--keep-bad-crc kept {keep} < default {drop}"));
        }
    }
    failures
}

/// A scratch directory, in memory where the machine has `/dev/shm`: `recover` and `export`
/// fsync what they write before moving it into place, and hundreds of fsyncs on a shared disk
/// would make this test slow for no gain (durability is not what it checks).
fn scratch_dir() -> tempfile::TempDir {
    let shm = Path::new("/dev/shm");
    if shm.is_dir() {
        if let Ok(dir) = tempfile::tempdir_in(shm) {
            return dir;
        }
    }
    tempfile::tempdir().unwrap()
}

/// With `SH_CARDIO_FAULTS_KEEP=DIR`, a failing case's damaged file is saved as
/// `DIR/case-N.mcap`, to run the tools on it by hand.
fn keep_for_inspection(index: usize, case: &Case) {
    if let Some(dir) = std::env::var_os("SH_CARDIO_FAULTS_KEEP") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(format!("case-{index}.mcap")), &case.bytes).unwrap();
    }
}

/// Runs `f` on its own thread; a panic or a call that outlives [`WATCHDOG`] is an error.
fn guarded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, String> {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(WATCHDOG) {
        Ok(value) => {
            handle.join().ok();
            Ok(value)
        }
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no answer after {WATCHDOG:?}")),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err(match handle.join() {
            Err(panic) => format!(
                "panicked: {}",
                panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            ),
            Ok(()) => "worker ended without an answer".into(),
        }),
    }
}

#[test]
fn every_damaged_recording_is_read_without_a_crash_and_keeps_its_intact_chunks() {
    let fixtures = fixtures();
    for f in &fixtures {
        assert!(
            f.chunks.len() >= 10,
            "{}: {} chunks",
            f.name,
            f.chunks.len()
        );
    }
    let cases = all_cases(&fixtures);
    let root = scratch_dir();
    let mut failures = Vec::new();
    let mut by_fixture: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, case) in cases.iter().enumerate() {
        *by_fixture.entry(case.fixture).or_default() += 1;
        let dir = root.path().join(format!("case-{i}"));
        std::fs::create_dir(&dir).unwrap();
        let owned = case.clone();
        let dir_for_worker = dir.clone();
        match guarded(move || run_library_tools(&owned, &dir_for_worker)) {
            Ok(outcome) => {
                let found = judge(case, &outcome);
                if !found.is_empty() {
                    keep_for_inspection(i, case);
                }
                for failure in found {
                    failures.push(format!("case-{i} {}: {failure}", case.label));
                }
            }
            Err(crash) => {
                keep_for_inspection(i, case);
                failures.push(format!("case-{i} {}: {crash}", case.label));
                if crash.starts_with("no answer") {
                    break;
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
    println!(
        "{} damaged files ({by_fixture:?}), each through info, recover, recover --keep-bad-crc, \
         export and replay's loader: {} failures",
        cases.len(),
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn an_undamaged_recording_is_recovered_whole() {
    for f in fixtures() {
        let mut out = Cursor::new(Vec::new());
        let report = recover::recover(Cursor::new(&f.bytes), &mut out, BadCrcPolicy::Drop).unwrap();
        assert_eq!(report.messages, f.messages, "{}", f.name);
        assert_eq!(f.intact_before(f.bytes.len()), f.messages, "{}", f.name);
    }
}

// ---------------------------------------------------------------------------------------------
// Through the binary

/// The binary under test (`SH_CARDIO_FAULTS_BIN` overrides, e.g. with an older build).
fn binary() -> PathBuf {
    std::env::var_os("SH_CARDIO_FAULTS_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_sh_cardio")))
}

/// How one run of the binary ended.
#[derive(Debug)]
enum Exit {
    Code(i32),
    Signal(#[allow(dead_code)] i32),
    Hung,
}

/// Runs the binary with `args`, killing it after [`WATCHDOG`].
fn run_binary(args: &[&std::ffi::OsStr], domain_id: u32) -> Exit {
    let mut child = Command::new(binary())
        .args(args)
        .env("ROS_DOMAIN_ID", domain_id.to_string())
        .env("RUST_LOG", "off")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("starting sh_cardio");
    let deadline = std::time::Instant::now() + WATCHDOG;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return match (status.code(), status.signal()) {
                (Some(code), _) => Exit::Code(code),
                (None, Some(signal)) => Exit::Signal(signal),
                (None, None) => Exit::Signal(-1),
            };
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Exit::Hung;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Every MCAP command on `case`: `(command, exit)`.
fn run_commands(case: &Case, dir: &Path, domain_id: u32) -> Vec<(&'static str, Exit)> {
    let input = dir.join("damaged.mcap");
    std::fs::write(&input, &case.bytes).unwrap();
    let out = dir.join("out.mcap");
    let csv = dir.join("csv");
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    let runs: Vec<(&'static str, Vec<&std::ffi::OsStr>)> = vec![
        ("mcap info", vec![os("mcap"), os("info"), input.as_os_str()]),
        (
            "mcap recover",
            vec![
                os("mcap"),
                os("recover"),
                input.as_os_str(),
                out.as_os_str(),
            ],
        ),
        (
            "mcap recover --keep-bad-crc",
            vec![
                os("mcap"),
                os("recover"),
                os("--keep-bad-crc"),
                input.as_os_str(),
                out.as_os_str(),
            ],
        ),
        (
            "export",
            vec![
                os("export"),
                input.as_os_str(),
                os("--csv"),
                csv.as_os_str(),
            ],
        ),
        (
            "replay",
            vec![os("replay"), input.as_os_str(), os("--rate"), os("1000")],
        ),
    ];
    runs.into_iter()
        .map(|(name, args)| {
            let _ = std::fs::remove_file(&out);
            (name, run_binary(&args, domain_id))
        })
        .collect()
}

#[test]
fn the_binary_exits_with_0_or_1_on_damaged_recordings_and_never_by_a_signal() {
    let fixtures = fixtures();
    let cases = all_cases(&fixtures);
    let every = std::env::var("SH_CARDIO_FAULTS_BINARY").as_deref() == Ok("all");
    // By default a handful: the first flips, a cut inside the header, the declared sizes.
    let chosen: Vec<&Case> = if every {
        cases.iter().collect()
    } else {
        let mut chosen: Vec<&Case> = Vec::new();
        for f in &fixtures {
            let mine: Vec<&Case> = cases.iter().filter(|c| c.fixture == f.name).collect();
            chosen.extend(mine.iter().take(4));
            chosen.extend(mine.iter().filter(|c| c.label.contains("Truncate(12)")));
            chosen.extend(
                mine.iter()
                    .filter(|c| c.label.contains("uncompressed_size"))
                    .take(2),
            );
        }
        chosen
    };
    let root = scratch_dir();
    let mut failures = Vec::new();
    let mut tally: BTreeMap<String, usize> = BTreeMap::new();
    for (i, case) in chosen.iter().enumerate() {
        let dir = root.path().join(format!("case-{i}"));
        std::fs::create_dir(&dir).unwrap();
        for (command, exit) in run_commands(case, &dir, 170) {
            *tally.entry(format!("{command}: {exit:?}")).or_default() += 1;
            if !matches!(exit, Exit::Code(0 | 1)) {
                failures.push(format!("{}: {command}: {exit:?}", case.label));
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
    println!(
        "{} damaged files through {}: {tally:#?}",
        chosen.len(),
        binary().display()
    );
    assert!(
        failures.is_empty(),
        "{} runs ended badly:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------------
// Property tests of the scanner

/// Cases per property, and the seed: the same inputs on every run.
fn runner(cases: u32, seed: u8) -> TestRunner {
    let config = ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    TestRunner::new_with_rng(
        config,
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

/// Scans `bytes` with both policies and recovers them: nothing may panic, and a recovery that
/// succeeds writes a valid file.
fn scan_and_recover(bytes: &[u8]) -> Result<(), TestCaseError> {
    for policy in [BadCrcPolicy::Drop, BadCrcPolicy::Keep] {
        let _ = scan(Cursor::new(bytes), policy, |event| {
            if let ScanEvent::Message { data, .. } = event {
                std::hint::black_box(data.len());
            }
            Ok::<(), std::convert::Infallible>(())
        });
        let mut out = Cursor::new(Vec::new());
        if let Ok(report) = recover::recover(Cursor::new(bytes), &mut out, policy) {
            let out = out.into_inner();
            let stats = mcap::Summary::read(&out)
                .ok()
                .flatten()
                .and_then(|s| s.stats)
                .map(|s| s.message_count);
            prop_assert_eq!(stats, Some(report.messages));
        }
    }
    Ok(())
}

#[test]
fn arbitrary_bytes_after_the_magic_never_crash_the_scanner() {
    let strategy = proptest::collection::vec(any::<u8>(), 0..4096).prop_map(|tail| {
        let mut bytes = mcap::MAGIC.to_vec();
        bytes.extend(tail);
        bytes
    });
    runner(512, 1)
        .run(&strategy, |bytes| scan_and_recover(&bytes))
        .unwrap();
}

#[test]
fn mutated_recordings_never_crash_the_scanner() {
    let fixtures = fixtures();
    let strategy = (
        0..fixtures.len(),
        proptest::collection::vec((any::<prop::sample::Index>(), 1..=255u8), 1..8),
        proptest::option::of(any::<prop::sample::Index>()),
    );
    runner(256, 2)
        .run(&strategy, |(which, flips, cut)| {
            let mut bytes = fixtures[which].bytes.clone();
            for (at, mask) in flips {
                let at = at.index(bytes.len());
                bytes[at] ^= mask;
            }
            if let Some(cut) = cut {
                bytes.truncate(cut.index(bytes.len()));
            }
            scan_and_recover(&bytes)
        })
        .unwrap();
}
