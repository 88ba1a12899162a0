#!/usr/bin/env python3
"""Independent check of an sh_cardio MCAP recording with two third-party readers.

Usage: check_recording.py RECORDING.mcap EXPECTED.json [--allow-missing-tail-s S | --prefix]

EXPECTED.json (written by the Rust test that made the recording):
  {"topics": {"/blood_pressure": {"type": "sh_cardio_msgs/msg/BloodPressure",
                                   "messages": [{"log_time": ns, "message": {...}}, ...]}, ...}}

Checks, with `mcap` + `mcap-ros2-support` (decoding every message from the schema embedded in the
file) and with `rosbags` (its own MCAP reader and CDR deserializer, types from the embedded
definitions):
  * header profile "ros2", schemas "ros2msg", channels "cdr" with parseable offered_qos_profiles;
  * every topic's decoded messages equal the expected ones, field by field, in order; with
    --allow-missing-tail-s the file may miss the expected messages of the last S seconds
    (crash recovery), but nothing before them and nothing that was not published.
    --prefix: the file may miss any tail of each topic (what a crash leaves, however long the
    writer was held up before it), but nothing before it and nothing that was not published.
Prints a JSON summary on success; exits 1 with the first difference otherwise.
"""
import json
import sys
from pathlib import Path

from ruamel.yaml import YAML  # a dependency of rosbags
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def to_plain(obj):
    """A decoded message (mcap_ros2 dynamic class or rosbags dataclass) as nested dicts."""
    if hasattr(obj, "__slots__") and not isinstance(obj, (str, bytes)):
        return {k: to_plain(getattr(obj, k)) for k in obj.__slots__ if not k.startswith("_")}
    if hasattr(obj, "__dataclass_fields__"):
        return {k: to_plain(getattr(obj, k)) for k in obj.__dataclass_fields__ if k != "__msgtype__"}
    if isinstance(obj, (list, tuple)):
        return [to_plain(x) for x in obj]
    if hasattr(obj, "tolist"):  # numpy arrays from rosbags
        return obj.tolist()
    return obj


def compare(reader_name, topic, got, want, allow_tail_ns):
    """got/want: lists of (log_time, message dict)."""
    if len(got) > len(want):
        fail(f"{reader_name} {topic}: {len(got)} messages in file, only {len(want)} published")
    if len(got) < len(want):
        if allow_tail_ns is None:
            fail(f"{reader_name} {topic}: {len(got)} messages in file, {len(want)} published")
        last_want = want[-1][0]
        first_missing = want[len(got)][0]
        if last_want - first_missing > allow_tail_ns:
            fail(
                f"{reader_name} {topic}: lost {len(want) - len(got)} messages spanning "
                f"{(last_want - first_missing) / 1e9:.3f} s, allowed {allow_tail_ns / 1e9:.3f} s"
            )
    for i, ((gt, gm), (wt, wm)) in enumerate(zip(got, want)):
        if gt != wt:
            fail(f"{reader_name} {topic}[{i}]: log_time {gt}, expected {wt}")
        if gm != wm:
            fail(f"{reader_name} {topic}[{i}]: decoded {gm}, expected {wm}")


def main():
    args = sys.argv[1:]
    allow_tail_ns = None
    if "--prefix" in args:
        allow_tail_ns = float("inf")
        args.remove("--prefix")
    if "--allow-missing-tail-s" in args:
        i = args.index("--allow-missing-tail-s")
        allow_tail_ns = int(float(args[i + 1]) * 1e9)
        del args[i : i + 2]
    recording, expected_path = Path(args[0]), Path(args[1])
    expected = json.loads(expected_path.read_text())["topics"]
    want = {t: [(m["log_time"], m["message"]) for m in v["messages"]] for t, v in expected.items()}
    summary = {"mcap": {}, "rosbags": {}}

    # 1. mcap + mcap-ros2-support, decoding from the embedded schema.
    with open(recording, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        if header.profile != "ros2":
            fail(f"header profile {header.profile!r}, expected 'ros2'")
        got = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            if schema.encoding != "ros2msg":
                fail(f"{channel.topic}: schema encoding {schema.encoding!r}, expected 'ros2msg'")
            if channel.message_encoding != "cdr":
                fail(f"{channel.topic}: message encoding {channel.message_encoding!r}, expected 'cdr'")
            qos = YAML(typ="safe").load(channel.metadata["offered_qos_profiles"])
            if not (isinstance(qos, list) and qos and "reliability" in qos[0]):
                fail(f"{channel.topic}: offered_qos_profiles is not a rosbag2 QoS list: {qos!r}")
            if channel.topic in expected and schema.name != expected[channel.topic]["type"]:
                fail(f"{channel.topic}: schema {schema.name}, expected {expected[channel.topic]['type']}")
            got.setdefault(channel.topic, []).append((message.log_time, to_plain(decoded)))
        for topic in want:
            compare("mcap", topic, got.get(topic, []), want[topic], allow_tail_ns)
            summary["mcap"][topic] = len(got.get(topic, []))
        extra = set(got) - set(want)
        if extra:
            fail(f"mcap: unexpected topics {sorted(extra)}")

    # 2. rosbags: its own MCAP reader, types registered from the file's definitions.
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    with AnyReader([recording], default_typestore=typestore) as reader:
        got = {}
        for connection, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            got.setdefault(connection.topic, []).append((timestamp, to_plain(msg)))
        for connection in reader.connections:
            if not connection.ext.offered_qos_profiles:
                fail(f"rosbags: {connection.topic} has no offered QoS profiles")
        for topic in want:
            compare("rosbags", topic, got.get(topic, []), want[topic], allow_tail_ns)
            summary["rosbags"][topic] = len(got.get(topic, []))

    print(json.dumps(summary, sort_keys=True))


if __name__ == "__main__":
    main()
