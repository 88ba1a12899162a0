#!/usr/bin/env python3
"""Writes a rosbag2-format MCAP bag with an independent writer (rosbags), for the tests that check
that sh_cardio reads recordings it did not write itself (replay, export, info).

Usage: make_rosbag2_recording.py MSG_DIR OUT_BAG_DIR EXPECTED.json

Types are registered from this repository's .msg files (MSG_DIR = msg/msg), so the bag holds
sh_cardio_msgs/msg/BloodPressure and Heartbeat exactly as a `ros2 bag record` of the node would,
in rosbag2 metadata version 9 (Jazzy: string QoS enums, a `rosbag2` metadata record).
EXPECTED.json lists every written message in the checker's format.
"""
import json
import math
import sys
from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def main():
    msg_dir, out_dir, expected_path = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    for name in ("BloodPressure", "Heartbeat"):
        types.update(get_types_from_msg((msg_dir / f"{name}.msg").read_text(), f"sh_cardio_msgs/msg/{name}"))
    typestore.register(types)
    BloodPressure = typestore.types["sh_cardio_msgs/msg/BloodPressure"]
    Heartbeat = typestore.types["sh_cardio_msgs/msg/Heartbeat"]
    Header = typestore.types["std_msgs/msg/Header"]
    Time = typestore.types["builtin_interfaces/msg/Time"]

    inf = QosTime(9223372036, 854775807)
    qos = Qos(QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE, QosDurability.VOLATILE, inf, inf,
              QosLiveliness.AUTOMATIC, inf, False)
    t0 = 1_700_000_000_000_000_000
    expected = {"/blood_pressure": [], "/heartbeat": []}
    with Writer(out_dir, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        bp = writer.add_connection("/blood_pressure", BloodPressure.__msgtype__, typestore=typestore,
                                   offered_qos_profiles=[qos])
        hb = writer.add_connection("/heartbeat", Heartbeat.__msgtype__, typestore=typestore,
                                   offered_qos_profiles=[qos])
        for k in range(300):
            t = k / 100.0
            stamp = t0 + k * 10_000_000
            header = Header(stamp=Time(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id="")
            # Rounded to 9 decimals: the expected values travel through JSON, and short decimals
            # parse to the same double in every JSON reader (long ones may not, by 1 ulp).
            fields = dict(pressure_mmhg=round(100.0 + 20.0 * math.sin(t * 6.1), 9),
                          dp_dt_mmhg_per_s=round(122.0 * math.cos(t * 6.1), 9),
                          tau_v_s=1.9, in_systole=(k % 80) < 12, sim_time_s=t)
            msg = BloodPressure(header=header, **fields)
            writer.write(bp, stamp, typestore.serialize_cdr(msg, BloodPressure.__msgtype__))
            expected["/blood_pressure"].append(
                {"log_time": stamp,
                 "message": {"header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": ""},
                             **fields}})
            if k % 80 == 5:
                i = k // 80
                beat = dict(beat_index=i, beat_time_s=t, rr_interval_s=0.8, heart_rate_bpm=75.0,
                            systolic_mmhg=140.0 + i, diastolic_mmhg=80.5, contractility_mmhg=50.0,
                            theta_cna_s=1.65, theta_vna_s=1.65, xi_cna_s=0.0, xi_vna_s=0.0,
                            theta_cna_nominal_s=1.65, theta_vna_nominal_s=1.65)
                msg = Heartbeat(header=header, **beat)
                writer.write(hb, stamp + 1, typestore.serialize_cdr(msg, Heartbeat.__msgtype__))
                expected["/heartbeat"].append(
                    {"log_time": stamp + 1,
                     "message": {"header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": ""},
                                 **beat}})
    doc = {"topics": {
        "/blood_pressure": {"type": "sh_cardio_msgs/msg/BloodPressure", "messages": expected["/blood_pressure"]},
        "/heartbeat": {"type": "sh_cardio_msgs/msg/Heartbeat", "messages": expected["/heartbeat"]},
    }}
    expected_path.write_text(json.dumps(doc))
    print(next(out_dir.glob("*.mcap")))


if __name__ == "__main__":
    main()
