#!/usr/bin/env python3
"""Record the sh_cardio node's heartbeats as RR intervals in a CSV file (one row per beat).

A small, self-contained rclpy tool: copy it anywhere. It needs ROS 2 (Humble or newer) with the
sh_cardio_msgs package built from the repository's msg/ and sourced:

    source ~/sh_ws/install/setup.bash
    python3 rr_to_csv.py --output rr.csv                 # until Ctrl-C
    python3 rr_to_csv.py --namespace patient1 --beats 300 --output rr.csv
    python3 rr_to_csv.py --beats 20                      # to stdout

Columns: beat_index, stamp_s (the beat onset on ROS time), beat_time_s (simulated seconds since
the model's start or reset), rr_interval_s, heart_rate_bpm, systolic_mmhg, diastolic_mmhg.
The subscription is reliable with a deep history (like the node's heartbeat publisher), so a
recorder that keeps up on average loses no beat; a gap in beat_index (or its restart at a reset)
is reported on stderr. Stops after --beats beats, after --timeout-s without a beat, or on Ctrl-C,
with the file complete either way.
"""

import argparse
import csv
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile

from sh_cardio_msgs.msg import Heartbeat

COLUMNS = (
    "beat_index",
    "stamp_s",
    "beat_time_s",
    "rr_interval_s",
    "heart_rate_bpm",
    "systolic_mmhg",
    "diastolic_mmhg",
)


class RrRecorder(Node):
    """Writes one CSV row per Heartbeat message."""

    def __init__(self, topic, writer, max_beats):
        super().__init__("rr_to_csv")
        self.writer = writer
        self.max_beats = max_beats
        self.beats = 0
        self.gaps = 0
        self.last_index = None
        # The node keeps 1000 beats (reliable); match it so no beat is lost to a short queue.
        self.create_subscription(Heartbeat, topic, self.on_beat, QoSProfile(depth=1000))

    def on_beat(self, beat):
        if self.done():
            return
        if self.last_index is not None and beat.beat_index != self.last_index + 1:
            self.gaps += 1
            print(f"rr_to_csv: beat {beat.beat_index} after {self.last_index}", file=sys.stderr)
        self.last_index = beat.beat_index
        stamp_s = beat.header.stamp.sec + beat.header.stamp.nanosec * 1e-9
        self.writer.writerow(
            (
                beat.beat_index,
                f"{stamp_s:.9f}",
                f"{beat.beat_time_s:.6f}",
                f"{beat.rr_interval_s:.6f}",
                f"{beat.heart_rate_bpm:.3f}",
                f"{beat.systolic_mmhg:.3f}",
                f"{beat.diastolic_mmhg:.3f}",
            )
        )
        self.beats += 1

    def done(self):
        return self.max_beats > 0 and self.beats >= self.max_beats


def main():
    parser = argparse.ArgumentParser(description="Record the sh_cardio node's RR intervals to CSV.")
    parser.add_argument("--namespace", default="", help="the node's namespace, e.g. patient1 (default: /)")
    parser.add_argument("--topic", default="heartbeat", help="heartbeat topic, relative to the namespace")
    parser.add_argument("--beats", type=int, default=0, help="stop after this many beats (0: until Ctrl-C)")
    parser.add_argument("--output", default="-", help="CSV file (default: stdout)")
    parser.add_argument("--timeout-s", type=float, default=0.0, help="stop after this long without a beat (0: never)")
    args = parser.parse_args()

    namespace = args.namespace.strip("/")
    topic = args.topic if args.topic.startswith("/") else (f"/{namespace}/{args.topic}" if namespace else f"/{args.topic}")
    out = sys.stdout if args.output == "-" else open(args.output, "w", newline="")
    writer = csv.writer(out)
    writer.writerow(COLUMNS)

    rclpy.init()
    recorder = RrRecorder(topic, writer, args.beats)
    print(f"rr_to_csv: recording {topic} to {args.output}", file=sys.stderr)
    quiet_s = 0.0
    try:
        while rclpy.ok() and not recorder.done():
            before = recorder.beats
            rclpy.spin_once(recorder, timeout_sec=0.1)
            quiet_s = 0.0 if recorder.beats != before else quiet_s + 0.1
            if args.timeout_s > 0 and quiet_s >= args.timeout_s:
                print(f"rr_to_csv: no beat for {args.timeout_s} s, stopping", file=sys.stderr)
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        out.flush()
        if out is not sys.stdout:
            out.close()
        print(f"rr_to_csv: {recorder.beats} beats, {recorder.gaps} gaps", file=sys.stderr)
        recorder.destroy_node()
        rclpy.try_shutdown()
    # A timeout before the requested number of beats is a failure for scripts that rely on it.
    return 0 if args.beats == 0 or recorder.done() else 1


if __name__ == "__main__":
    sys.exit(main())
