"""A Foxglove WebSocket client of the node's live view, written against the protocol, not the
node: Python `websockets` (RFC 6455) offering the `foxglove.sdk.v1` subprotocol, channels
decoded from the schema the server advertises with `mcap-ros2-support`'s decoder factory (the
ROS 2 `.msg` parser and CDR reader Foxglove's own MCAP tools use); a `json` channel (the ECG
trace) with Python's `json`. Optionally also a Cyclone
DDS subscriber (the types of cyclone_peer.py, as rmw_cyclonedds puts them on the wire) on the
same topics, so the Rust test can compare what the two transports delivered.

  python live_view_peer.py watch URL --expect T1,T2 --watch T1,T2 --min N --deadline-s S
         [--dds DOMAIN --compare T1,T2]
      Connects, waits until every `--expect` topic is advertised, subscribes to the `--watch`
      topics (each `T` or `T=N`: N messages of it instead of --min), and takes messages until
      each watched topic has its count (and, with --dds,
      until each `--compare` topic has N stamps received on both transports), or the deadline
      passes. Prints one JSON object: the negotiated subprotocol, every advertised channel
      (topic, encodings, schema name and text), and per topic each message received over the
      WebSocket (log time, payload hex, the decoded fields) and, with --dds, over DDS (the
      decoded fields and Cyclone's own serialization of the sample, hex).

  python live_view_peer.py probe URL PROTOCOL[,PROTOCOL...]
      Opens the WebSocket handshake offering those subprotocols; prints whether the server
      accepted, which subprotocol it chose, or the HTTP status it refused with.

Floats are printed in Python's shortest round-trip form, so the Rust test reads back the exact
float64 sent. The checks are in the Rust test (tests/live_view.rs). CYCLONEDDS_URI must keep
Cyclone on loopback (the Rust test sets it).
"""

import argparse
import json
import math
import os
import struct
import sys
import time

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect
from websockets.typing import Subprotocol

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

# Binary opcodes of the server (Foxglove WebSocket protocol v1).
MESSAGE_DATA = 0x01


def plain(value):
    """A decoded ROS message (or field) as JSON-able values, field by field (a float that is not
    finite, such as an HRV metric not computed, as null: JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    slots = getattr(value, "__slots__", None)
    if slots:
        return {name: plain(getattr(value, name)) for name in slots}
    if hasattr(value, "__dict__"):
        return {k: plain(v) for k, v in vars(value).items() if not k.startswith("_")}
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def stamp_ns(header):
    """A ROS header's stamp (`nanosec`), or a Foxglove JSON one's (`nsec`), in ns."""
    stamp = header["stamp"]
    return stamp["sec"] * 1_000_000_000 + stamp.get("nanosec", stamp.get("nsec", 0))


def connect_when_listening(url, offered, deadline, **options):
    """`connect`, retried while nothing listens yet (the node binds as it starts)."""
    while True:
        try:
            return connect(url, subprotocols=[Subprotocol(p) for p in offered], **options)
        except ConnectionRefusedError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def probe(url, offered):
    try:
        with connect_when_listening(url, offered, time.monotonic() + 120, open_timeout=30) as ws:
            return {"accepted": True, "subprotocol": ws.subprotocol}
    except InvalidStatus as exc:
        return {"accepted": False, "status": exc.response.status_code}


class DdsSide:
    """Cyclone DDS readers of `topics` (absolute names ending in `ecg` or `blood_pressure`)."""

    def __init__(self, domain_id, topics):
        uri = os.environ.get("CYCLONEDDS_URI", "")
        if '<NetworkInterface address="127.0.0.1"' not in uri or "<AllowMulticast>false</AllowMulticast>" not in uri:
            sys.exit("refusing to start: CYCLONEDDS_URI must pin Cyclone DDS to 127.0.0.1 without multicast")
        from cyclone_peer import BloodPressure_, Ecg_, Receiver, qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        types = {"ecg": (Ecg_, 1000), "blood_pressure": (BloodPressure_, 1000)}
        self.participant = DomainParticipant(domain_id)
        self.samples = {}
        self.listeners = []
        self.readers = []
        for topic in topics:
            kind, depth = types[topic.rsplit("/", 1)[-1]]
            got = []
            listener = Receiver(got)
            dds_topic = Topic(self.participant, "rt/" + topic.strip("/"), kind)
            self.readers.append(DataReader(self.participant, dds_topic, qos(depth), listener=listener))
            self.samples[topic] = got
            self.listeners.append(listener)

    def stamps(self, topic):
        return {s.header.stamp.sec * 1_000_000_000 + s.header.stamp.nanosec for s in list(self.samples[topic])}

    def close(self):
        for listener in self.listeners:
            listener.closed = True

    def result(self):
        out = {}
        for topic, got in self.samples.items():
            out[topic] = [
                {"fields": plain_idl(s), "cdr_hex": s.serialize().hex()} for s in list(got)
            ]
        return out


def plain_idl(sample):
    """A Cyclone IdlStruct sample as the same field tree the ROS decoder gives."""
    if hasattr(sample, "__dataclass_fields__"):
        return {name: plain_idl(getattr(sample, name)) for name in sample.__dataclass_fields__}
    if isinstance(sample, (list, tuple)):
        return [plain_idl(v) for v in sample]
    if isinstance(sample, float) and not math.isfinite(sample):
        return None
    return sample


def watch(args):
    offered = args.offer.split(",")
    expect = [t for t in args.expect.split(",") if t]
    # `topic` or `topic=N`: N messages of that topic (else --min)
    minimum = {}
    for entry in filter(None, args.watch.split(",")):
        topic, _, count = entry.partition("=")
        minimum[topic] = int(count) if count else args.min
    wanted = list(minimum)
    compare = [t for t in args.compare.split(",") if t]
    deadline = time.monotonic() + args.deadline_s
    dds = DdsSide(args.dds, compare) if args.dds is not None else None
    channels = {}
    by_subscription = {}
    received = {t: [] for t in wanted}
    decoders = DecoderFactory()
    subscribed = False
    with connect_when_listening(args.url, offered, deadline, open_timeout=args.deadline_s, max_size=None) as ws:
        negotiated = ws.subprotocol
        next_subscription = 0

        def done():
            if not subscribed:
                return False
            if any(len(received[t]) < minimum[t] for t in wanted):
                return False
            if dds is not None:
                for topic in compare:
                    ws_stamps = {m["stamp_ns"] for m in received[topic]}
                    if len(ws_stamps & dds.stamps(topic)) < args.min:
                        return False
            return True

        while time.monotonic() < deadline and not done():
            try:
                frame = ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                message = json.loads(frame)
                if message.get("op") == "advertise":
                    for channel in message["channels"]:
                        channels[channel["id"]] = channel
            elif frame and frame[0] == MESSAGE_DATA:
                subscription, log_time = struct.unpack_from("<IQ", frame, 1)
                payload = bytes(frame[13:])
                channel = by_subscription[subscription]
                schema = Schema(
                    id=channel["id"],
                    name=channel["schemaName"],
                    encoding=channel["schemaEncoding"],
                    data=channel["schema"].encode(),
                )
                if channel["encoding"] == "json":
                    # the live view's own JSON channels (the ECG trace): plain JSON text
                    fields = json.loads(payload.decode("utf-8"))
                else:
                    decode = decoders.decoder_for(channel["encoding"], schema)
                    fields = plain(decode(payload))
                received[channel["topic"]].append(
                    {
                        "log_time_ns": log_time,
                        "stamp_ns": stamp_ns(fields["header"]) if "header" in fields else None,
                        "cdr_hex": payload.hex(),
                        "fields": fields,
                    }
                )
            advertised = {c["topic"] for c in channels.values()}
            if not subscribed and all(t in advertised for t in expect):
                subscriptions = []
                for channel in channels.values():
                    if channel["topic"] in wanted:
                        by_subscription[next_subscription] = channel
                        subscriptions.append({"id": next_subscription, "channelId": channel["id"]})
                        next_subscription += 1
                ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
                subscribed = True
        finished = done()
    if dds is not None:
        dds.close()
    print(
        json.dumps(
            {
                "subprotocol": negotiated,
                "complete": finished,
                "channels": sorted(
                    (
                        {
                            "topic": c["topic"],
                            "encoding": c["encoding"],
                            "schemaName": c["schemaName"],
                            "schemaEncoding": c["schemaEncoding"],
                            "schema": c["schema"],
                        }
                        for c in channels.values()
                    ),
                    key=lambda c: c["topic"],
                ),
                "websocket": received,
                "dds": dds.result() if dds is not None else {},
            }
        )
    )


def main():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="mode", required=True)
    w = sub.add_parser("watch")
    w.add_argument("url")
    w.add_argument("--offer", default="foxglove.sdk.v1")
    w.add_argument("--expect", default="")
    w.add_argument("--watch", default="")
    w.add_argument("--min", type=int, default=1)
    w.add_argument("--deadline-s", type=float, default=120.0)
    w.add_argument("--dds", type=int)
    w.add_argument("--compare", default="")
    p = sub.add_parser("probe")
    p.add_argument("url")
    p.add_argument("offer")
    args = parser.parse_args()
    if args.mode == "probe":
        print(json.dumps(probe(args.url, args.offer.split(","))))
    else:
        watch(args)


if __name__ == "__main__":
    main()
