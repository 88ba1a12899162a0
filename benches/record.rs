//! Criterion benchmarks of the MCAP recorder with the node's message types (the mix the node
//! publishes at default rates: blood_pressure and neural_activity every tick, heartbeat per beat,
//! status at 1 Hz, already serialized as the node's sink does):
//! - `writer/*`: the sans-thread `Ros2Writer` (zstd chunks, indexes) into memory and into a file;
//! - `recorder/file`: the whole path — `RecorderHandle::record` (queue) → writer thread → file,
//!   including the final summary — i.e. what a recording costs per message end to end;
//! - `sink/file`: what the node's publish path pays: typed messages through the `MessageSink`
//!   hook of `McapSink` (serialization, topic lookup, queue) → writer thread → file.
//!
//! Figures (messages/s on one core) go into docs/RECORDING.md.

use std::collections::BTreeMap;
use std::io::Cursor;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use sh_cardio::interfaces::messages::header_at;
use sh_cardio::interfaces::{
    ros2msg_schema, to_cdr, BloodPressure, Heartbeat, NeuralActivity, RosInterface,
    SimulationStatus,
};
use sh_cardio::ports::TopicQos;
use sh_cardio::ports::{MessageSink, Outgoing, PublishedMessage, TopicInfo};
use sh_cardio::record::recorder::RecorderOptions;
use sh_cardio::record::sink::McapSink;
use sh_cardio::record::writer::{Ros2Writer, WriterOptions};
use sh_cardio::record::{QosProfile, RecordConfig, Recorder, TopicSpec};

const MESSAGES: u64 = 100_000;

fn spec<T: RosInterface>(topic: &str) -> TopicSpec {
    TopicSpec::new(
        topic,
        T::TYPE.ros_name(),
        ros2msg_schema::<T>(),
        QosProfile::default(),
    )
}

fn specs() -> Vec<TopicSpec> {
    vec![
        spec::<BloodPressure>("/blood_pressure"),
        spec::<NeuralActivity>("/neural_activity"),
        spec::<Heartbeat>("/heartbeat"),
        spec::<SimulationStatus>("/status"),
    ]
}

/// (topic index, log time, payload) in the node's default-rate mix, with changing values.
fn stream(n: u64) -> Vec<(usize, u64, Vec<u8>)> {
    let mut out = Vec::with_capacity(n as usize);
    let mut k = 0u64;
    while (out.len() as u64) < n {
        let t = k as f64 * 0.01;
        let stamp = 1_700_000_000_000_000_000u64 + k * 10_000_000;
        let header = header_at(stamp as i64);
        let bp = BloodPressure {
            header: header.clone(),
            pressure_mmhg: 110.0 + 30.0 * (t * 7.3).sin(),
            dp_dt_mmhg_per_s: 200.0 * (t * 7.3).cos(),
            tau_v_s: 1.8,
            in_systole: (t * 1.2).fract() < 0.15,
            sim_time_s: t,
        };
        out.push((0, stamp, to_cdr(&bp).unwrap()));
        let na = NeuralActivity {
            header: header.clone(),
            baroreceptor_activity: 0.02 * bp.pressure_mmhg,
            sympathetic_activity: 0.4 + 0.1 * t.sin(),
            c_cna: 0.5 + 0.01 * t.cos(),
            sinus_phase: (t / 0.83).fract(),
            sim_time_s: t,
            ..NeuralActivity::default()
        };
        out.push((1, stamp + 1, to_cdr(&na).unwrap()));
        if k.is_multiple_of(83) {
            let beat = Heartbeat {
                header: header.clone(),
                beat_index: k / 83,
                rr_interval_s: 0.83,
                systolic_mmhg: 139.0 + 0.001 * k as f64,
                ..Heartbeat::default()
            };
            out.push((2, stamp + 2, to_cdr(&beat).unwrap()));
        }
        if k.is_multiple_of(100) {
            let status = SimulationStatus {
                header,
                sim_time_s: t,
                steps: k * 10,
                noise_mode: "per-beat".into(),
                preset: "printed".into(),
                ..SimulationStatus::default()
            };
            out.push((3, stamp + 3, to_cdr(&status).unwrap()));
        }
        k += 1;
    }
    out.truncate(n as usize);
    out
}

fn writer_throughput(c: &mut Criterion) {
    let messages = stream(MESSAGES);
    let mut group = c.benchmark_group("writer");
    group.throughput(Throughput::Elements(MESSAGES));
    group.sample_size(10);
    group.bench_function("memory_zstd", |b| {
        b.iter(|| {
            let mut w = Ros2Writer::new(
                Cursor::new(Vec::with_capacity(8 << 20)),
                WriterOptions::default(),
            )
            .unwrap();
            let channels: Vec<_> = specs().iter().map(|s| w.add_topic(s).unwrap()).collect();
            for (topic, t, payload) in &messages {
                w.write(channels[*topic], *t, *t, payload).unwrap();
            }
            w.finish().unwrap().0.into_inner().len()
        })
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    group.bench_function("file_zstd", |b| {
        b.iter(|| {
            let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
            let mut w = Ros2Writer::new(file, WriterOptions::default()).unwrap();
            let channels: Vec<_> = specs().iter().map(|s| w.add_topic(s).unwrap()).collect();
            for (topic, t, payload) in &messages {
                w.write(channels[*topic], *t, *t, payload).unwrap();
            }
            w.finish().unwrap();
        })
    });
    group.finish();
}

fn recorder_throughput(c: &mut Criterion) {
    let messages = stream(MESSAGES);
    let mut group = c.benchmark_group("recorder");
    group.throughput(Throughput::Elements(MESSAGES));
    group.sample_size(10);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("recorder.mcap");
    let config = RecordConfig {
        // Deep enough that nothing is dropped while the producer outruns the writer.
        queue_depth: MESSAGES as usize,
        ..RecordConfig::default()
    };
    group.bench_function("file", |b| {
        b.iter_batched(
            || {
                // Recordings never replace a file: the previous iteration's goes first.
                let _ = std::fs::remove_file(&path);
                messages.clone()
            },
            |batch| {
                let recorder = Recorder::start(
                    &path,
                    specs(),
                    BTreeMap::new(),
                    RecorderOptions::from_config(&config).unwrap(),
                )
                .unwrap();
                let handle = recorder.handle();
                let keys: Vec<_> = specs()
                    .iter()
                    .map(|s| handle.key(&s.topic).unwrap())
                    .collect();
                for (topic, t, payload) in batch {
                    handle.record(keys[topic], t, t, payload);
                }
                let summary = recorder.stop().unwrap();
                assert_eq!(summary.messages, MESSAGES);
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

/// The typed messages of [`stream`], as the node hands them to its sink.
fn typed_stream(n: u64) -> Vec<PublishedMessage> {
    let mut out = Vec::with_capacity(n as usize);
    let mut k = 0u64;
    while (out.len() as u64) < n {
        let t = k as f64 * 0.01;
        let stamp = 1_700_000_000_000_000_000u64 + k * 10_000_000;
        let header = header_at(stamp as i64);
        let bp = BloodPressure {
            header: header.clone(),
            pressure_mmhg: 110.0 + 30.0 * (t * 7.3).sin(),
            dp_dt_mmhg_per_s: 200.0 * (t * 7.3).cos(),
            tau_v_s: 1.8,
            in_systole: (t * 1.2).fract() < 0.15,
            sim_time_s: t,
        };
        let na = NeuralActivity {
            header: header.clone(),
            baroreceptor_activity: 0.02 * bp.pressure_mmhg,
            sympathetic_activity: 0.4 + 0.1 * t.sin(),
            c_cna: 0.5 + 0.01 * t.cos(),
            sinus_phase: (t / 0.83).fract(),
            sim_time_s: t,
            ..NeuralActivity::default()
        };
        let mut push = |topic_index: usize, offset_ns: u64, payload: Outgoing| {
            out.push(PublishedMessage {
                topic_index,
                log_time_ns: stamp + offset_ns,
                publish_time_ns: stamp,
                payload,
            })
        };
        push(0, 0, Outgoing::BloodPressure(bp));
        push(1, 1, Outgoing::NeuralActivity(na));
        if k.is_multiple_of(83) {
            let beat = Heartbeat {
                header: header.clone(),
                beat_index: k / 83,
                rr_interval_s: 0.83,
                systolic_mmhg: 139.0 + 0.001 * k as f64,
                ..Heartbeat::default()
            };
            push(2, 2, Outgoing::Heartbeat(beat));
        }
        if k.is_multiple_of(100) {
            let status = SimulationStatus {
                header,
                sim_time_s: t,
                steps: k * 10,
                noise_mode: "per-beat".into(),
                preset: "printed".into(),
                ..SimulationStatus::default()
            };
            push(3, 3, Outgoing::Status(status));
        }
        k += 1;
    }
    out.truncate(n as usize);
    out
}

fn topic_infos() -> Vec<TopicInfo> {
    let qos = TopicQos {
        reliable: true,
        transient_local: false,
        depth: 10,
    };
    let info = |topic: &str, type_name| TopicInfo {
        topic: topic.into(),
        type_name,
        qos,
    };
    vec![
        info("/blood_pressure", BloodPressure::TYPE),
        info("/neural_activity", NeuralActivity::TYPE),
        info("/heartbeat", Heartbeat::TYPE),
        info("/status", SimulationStatus::TYPE),
    ]
}

fn sink_throughput(c: &mut Criterion) {
    let messages = typed_stream(MESSAGES);
    let mut group = c.benchmark_group("sink");
    group.throughput(Throughput::Elements(MESSAGES));
    group.sample_size(10);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sink.mcap");
    let config = RecordConfig {
        queue_depth: MESSAGES as usize,
        directory: dir.path().to_path_buf(),
        ..RecordConfig::default()
    };
    let topics = topic_infos();
    group.bench_function("file", |b| {
        b.iter_batched(
            || {
                let _ = std::fs::remove_file(&path);
                messages.clone()
            },
            |batch| {
                let mut sink = McapSink::new(config.clone(), BTreeMap::new());
                sink.advertise(&topics);
                sink.start(Some(path.to_str().unwrap())).expect("start");
                for message in batch {
                    sink.on_message(message);
                }
                let (_, written) = sink.stop().expect("stop");
                assert_eq!(written, MESSAGES);
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(
    benches,
    writer_throughput,
    recorder_throughput,
    sink_throughput
);
criterion_main!(benches);
