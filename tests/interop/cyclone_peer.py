"""An independent DDS peer for the sh_cardio node: Eclipse Cyclone DDS through its Python binding.

It does what rclpy on rmw_cyclonedds does on the wire, without any ROS installation:
  * subscribes to rt/blood_pressure and rt/heartbeat with the DDS type names rosidl generates
    (sh_cardio_msgs::msg::dds_::BloodPressure_, ...), final structs in XCDR1 (plain CDR), and
    decodes the values;
  * calls the set_delays service in rmw_cyclonedds' request/reply format: topics
    rq/set_delaysRequest and rr/set_delaysReply, each sample prefixed by rmw_cyclonedds'
    cdds_request_header_t {uint64 guid; int64 seq} (the node must run with
    --service-mapping cyclonedds).
It prints one JSON object on stdout that the Rust test (tests/node_cyclone_interop.rs) checks.
Latency is the reception wall time, taken first thing in the reader's listener, minus the sample's
DDS source timestamp (both this host's clock), in microseconds.

With --parameters it also calls the node's rcl_interfaces parameter services as `ros2 param`
on rmw_cyclonedds does (rq/sh_cardio/set_parametersRequest, get_parameters, list_parameters),
in the same request format.

With --subscribe-all it also takes rt/neural_activity (counted only), so every 100 Hz topic
has a subscriber (for the CPU benchmark); with --subscribe-ecg it takes rt/ecg (counted only).

With --min-pressure N and --min-beats N it listens on after SECONDS until that many samples and
beats arrived (a test asserts on counts, not on what a loaded machine delivers in SECONDS);
--patience-s S bounds every wait (discovery, those counts, a service reply; default 30).

Usage: python cyclone_peer.py DOMAIN_ID SECONDS [--no-service] [--parameters] [--subscribe-all]
       [--subscribe-ecg] [--min-pressure N] [--min-beats N] [--patience-s S]
CYCLONEDDS_URI must keep Cyclone on loopback (the Rust test sets it).
"""

import json
import os
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Listener, Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, int32, int64, sequence, uint8, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


@dataclass
@final
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
@final
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_
    frame_id: str


@dataclass
@final
class BloodPressure_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::BloodPressure_"):
    header: Header_
    pressure_mmhg: float64
    dp_dt_mmhg_per_s: float64
    tau_v_s: float64
    in_systole: bool
    sim_time_s: float64


@dataclass
@final
class NeuralActivity_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::NeuralActivity_"):
    header: Header_
    baroreceptor_activity: float64
    sympathetic_activity: float64
    parasympathetic_activity: float64
    sympathetic_activity_delayed_cardiac: float64
    sympathetic_activity_delayed_vascular: float64
    parasympathetic_activity_delayed: float64
    c_cna: float64
    c_vna: float64
    sinus_phase: float64
    sim_time_s: float64


@dataclass
@final
class Heartbeat_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::Heartbeat_"):
    header: Header_
    beat_index: uint64
    beat_time_s: float64
    rr_interval_s: float64
    heart_rate_bpm: float64
    systolic_mmhg: float64
    diastolic_mmhg: float64
    contractility_mmhg: float64
    theta_cna_s: float64
    theta_vna_s: float64
    xi_cna_s: float64
    xi_vna_s: float64
    theta_cna_nominal_s: float64
    theta_vna_nominal_s: float64


@dataclass
@final
class Ecg_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::Ecg_"):
    header: Header_
    sim_time_s: float64
    first_sample_index: uint64
    sample_rate_hz: float64
    latency_s: float64
    lead: str
    unit: str
    samples_mv: sequence[float64]
    r_peak_offsets: sequence[uint32]
    r_peak_beat_indices: sequence[uint64]


@dataclass
@final
class SetDelays_Request_(IdlStruct, typename="sh_cardio_msgs::srv::dds_::SetDelays_Request_"):
    # rmw_cyclonedds' cdds_request_header_t, prepended to every request and reply
    client_guid: uint64
    sequence_number: int64
    theta_cna_s: float64
    theta_vna_s: float64


@dataclass
@final
class SetDelays_Response_(IdlStruct, typename="sh_cardio_msgs::srv::dds_::SetDelays_Response_"):
    client_guid: uint64
    sequence_number: int64
    success: bool
    message: str


# rcl_interfaces, as rosidl generates them for DDS.
@dataclass
@final
class ParameterValue_(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: uint8
    bool_value: bool
    integer_value: int64
    double_value: float64
    string_value: str
    byte_array_value: sequence[uint8]
    bool_array_value: sequence[bool]
    integer_array_value: sequence[int64]
    double_array_value: sequence[float64]
    string_array_value: sequence[str]


def double_value(x):
    return ParameterValue_(3, False, 0, x, "", [], [], [], [], [])


def integer_value(x):
    return ParameterValue_(2, False, x, 0.0, "", [], [], [], [], [])


@dataclass
@final
class Parameter_(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str
    value: ParameterValue_


@dataclass
@final
class SetParametersResult_(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool
    reason: str


@dataclass
@final
class SetParameters_Request_(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    client_guid: uint64
    sequence_number: int64
    parameters: sequence[Parameter_]


@dataclass
@final
class SetParameters_Response_(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    client_guid: uint64
    sequence_number: int64
    results: sequence[SetParametersResult_]


@dataclass
@final
class GetParameters_Request_(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    client_guid: uint64
    sequence_number: int64
    names: sequence[str]


@dataclass
@final
class GetParameters_Response_(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    client_guid: uint64
    sequence_number: int64
    values: sequence[ParameterValue_]


@dataclass
@final
class ListParametersResult_(IdlStruct, typename="rcl_interfaces::msg::dds_::ListParametersResult_"):
    names: sequence[str]
    prefixes: sequence[str]


@dataclass
@final
class ListParameters_Request_(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Request_"):
    client_guid: uint64
    sequence_number: int64
    prefixes: sequence[str]
    depth: uint64


@dataclass
@final
class ListParameters_Response_(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Response_"):
    client_guid: uint64
    sequence_number: int64
    result: ListParametersResult_


def call_parameters(participant, node, timeout_s):
    """`ros2 param set/get/list` against the node, in rmw_cyclonedds' request format."""
    def client(service, request_type, response_type):
        return Client(participant, f"{node}/{service}", request_type, response_type)

    out = {}
    setter = client("set_parameters", SetParameters_Request_, SetParameters_Response_)
    getter = client("get_parameters", GetParameters_Request_, GetParameters_Response_)
    lister = client("list_parameters", ListParameters_Request_, ListParameters_Response_)
    deadline = time.monotonic() + timeout_s
    for c in (setter, getter, lister):
        if not c.wait_matched(deadline):
            return {"error": f"{c.service} never matched"}
    reply = setter.call(deadline, [Parameter_("theta_cna_s", double_value(2.5))])
    out["set"] = [{"successful": r.successful, "reason": r.reason} for r in reply.results] if reply else None
    reply = setter.call(
        deadline,
        [Parameter_("theta_cna_s", double_value(-1.0)), Parameter_("xi_cna_s", integer_value(1))],
    )
    out["refused"] = [{"successful": r.successful, "reason": r.reason} for r in reply.results] if reply else None
    # The set action applies on the simulation thread: read back until it shows (or the
    # deadline passes; the test then sees the old value).
    while True:
        reply = getter.call(deadline, ["theta_cna_s", "no_such_parameter"])
        if reply is None or reply.values[0].double_value == 2.5 or time.monotonic() >= deadline:
            break
        time.sleep(0.1)
    out["get"] = [{"type": v.type, "double_value": v.double_value} for v in reply.values] if reply else None
    reply = lister.call(deadline, [], 0)
    out["list"] = sorted(reply.result.names) if reply else None
    return out


class Client:
    """A request/reply pair in rmw_cyclonedds' format: every sample starts with
    cdds_request_header_t {uint64 client guid; int64 sequence number}."""

    def __init__(self, participant, service, request_type, response_type):
        self.service = service
        self.writer = DataWriter(participant, Topic(participant, f"rq/{service}Request", request_type), qos(10))
        self.reader = DataReader(participant, Topic(participant, f"rr/{service}Reply", response_type), qos(10))
        self.request_type = request_type
        self.guid = int.from_bytes(os.urandom(8), "little") >> 1
        self.seq = 0

    def wait_matched(self, deadline):
        while time.monotonic() < deadline:
            if self.writer.get_matched_subscriptions() and self.reader.get_matched_publications():
                return True
            time.sleep(0.05)
        return False

    def call(self, deadline, *fields):
        """Sends the request (again, with a new sequence number, every 2 s without a reply)
        until its reply arrives or `deadline` passes; None then."""
        while time.monotonic() < deadline:
            self.seq += 1
            self.writer.write(self.request_type(self.guid, self.seq, *fields))
            resend_at = time.monotonic() + 2.0
            while time.monotonic() < min(resend_at, deadline):
                for reply in self.reader.take(10):
                    if getattr(reply, "client_guid", None) == self.guid and reply.sequence_number == self.seq:
                        return reply
                time.sleep(0.01)
        return None


class Receiver(Listener):
    """Takes samples as they arrive, on Cyclone's receive thread (a polling loop would hold the
    GIL that the Python sertype needs, and add its poll interval to the latency). With
    `latencies`, stamps the arrival before anything else: reception wall time minus the DDS
    source timestamp, and header stamp minus arrival."""

    def __init__(self, samples, latencies=None, offsets=None):
        super().__init__()
        self.samples, self.latencies, self.offsets = samples, latencies, offsets
        self.closed = False

    def on_data_available(self, reader):
        now_ns = time.time_ns()
        for sample in reader.take(256):
            if self.closed:
                return
            if self.latencies is not None:
                self.latencies.append((now_ns - sample.sample_info.source_timestamp) / 1000.0)
                stamp = sample.header.stamp
                self.offsets.append((stamp.sec * 1_000_000_000 + stamp.nanosec - now_ns) / 1000.0)
            self.samples.append(sample)


def qos(depth, reliable=True):
    """rmw_cyclonedds: reliable keep-last, XCDR1 (plain CDR) data representation."""
    reliability = (
        Policy.Reliability.Reliable(max_blocking_time=100_000_000)
        if reliable
        else Policy.Reliability.BestEffort
    )
    return Qos(
        reliability,
        Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


def quantile(values, q):
    if not values:
        return None
    ordered = sorted(values)
    rank = max(1, min(len(ordered), int(-(-q * len(ordered) // 1))))
    return ordered[rank - 1]


def call_set_delays(participant, theta_cna_s, theta_vna_s, timeout_s):
    client = Client(participant, "set_delays", SetDelays_Request_, SetDelays_Response_)
    deadline = time.monotonic() + timeout_s
    if not client.wait_matched(deadline):
        return {"error": "set_delays server never matched"}
    reply = client.call(deadline, theta_cna_s, theta_vna_s)
    if reply is None:
        return {"error": "no reply to set_delays"}
    return {"success": reply.success, "message": reply.message, "sequence_number": client.seq}


def option(name, default):
    """The value after `name` on the command line, else `default` (of the same type)."""
    if name in sys.argv:
        return type(default)(sys.argv[sys.argv.index(name) + 1])
    return default


def wait_until(predicate, deadline):
    """Polls `predicate` until it holds or `deadline` (time.monotonic()) passes."""
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)


def main():
    uri = os.environ.get("CYCLONEDDS_URI", "")
    if '<NetworkInterface address="127.0.0.1"' not in uri or "<AllowMulticast>false</AllowMulticast>" not in uri:
        sys.exit("refusing to start: CYCLONEDDS_URI must pin Cyclone DDS to 127.0.0.1 without multicast")
    domain_id = int(sys.argv[1])
    seconds = float(sys.argv[2])
    with_service = "--no-service" not in sys.argv
    with_parameters = "--parameters" in sys.argv
    subscribe_all = "--subscribe-all" in sys.argv
    subscribe_ecg = "--subscribe-ecg" in sys.argv
    min_pressure = option("--min-pressure", 0)
    min_beats = option("--min-beats", 0)
    patience_s = option("--patience-s", 30.0)
    participant = DomainParticipant(domain_id)

    result = {"blood_pressure": [], "heartbeat": []}
    latencies = []
    offsets = []
    bp_listener = Receiver(result["blood_pressure"], latencies, offsets)
    hb_listener = Receiver(result["heartbeat"])
    # Keep the readers referenced: a collected DataReader is deleted, and stops receiving.
    readers = [
        DataReader(participant, Topic(participant, "rt/blood_pressure", BloodPressure_), qos(100), listener=bp_listener),
        DataReader(participant, Topic(participant, "rt/heartbeat", Heartbeat_), qos(1000), listener=hb_listener),
    ]
    neural = []
    if subscribe_all:
        na_listener = Receiver(neural)
        readers.append(
            DataReader(participant, Topic(participant, "rt/neural_activity", NeuralActivity_), qos(100), listener=na_listener)
        )
    ecg = []
    if subscribe_ecg:
        ecg_listener = Receiver(ecg)
        readers.append(DataReader(participant, Topic(participant, "rt/ecg", Ecg_), qos(1000), listener=ecg_listener))

    # Wait for the first blood-pressure sample (discovery), then listen for `seconds` and on
    # until the counts asked for arrived. The samples arrive in the listeners, on Cyclone's
    # receive thread; this one only sleeps.
    wait_until(lambda: result["blood_pressure"], time.monotonic() + patience_s)
    time.sleep(seconds)
    wait_until(
        lambda: len(result["blood_pressure"]) >= min_pressure and len(result["heartbeat"]) >= min_beats,
        time.monotonic() + patience_s,
    )

    def new_delay_arrived():
        return any(abs(b.theta_cna_s - 2.5) < 1e-9 for b in list(result["heartbeat"]))

    if with_service:
        result["set_delays"] = call_set_delays(participant, 2.5, 1.5, patience_s)
        # Beats after the change report the new delays.
        wait_until(new_delay_arrived, time.monotonic() + patience_s)

    if with_parameters:
        result["parameters"] = call_parameters(participant, "sh_cardio", patience_s)
        # The model runs with the new θ_cNa: the next beats carry it.
        wait_until(new_delay_arrived, time.monotonic() + patience_s)

    bp_listener.closed = hb_listener.closed = True
    del readers
    result["blood_pressure"] = [
        {"pressure_mmhg": s.pressure_mmhg, "sim_time_s": s.sim_time_s, "in_systole": s.in_systole}
        for s in result["blood_pressure"]
    ]
    result["heartbeat"] = [
        {
            "beat_index": b.beat_index,
            "rr_interval_s": b.rr_interval_s,
            "systolic_mmhg": b.systolic_mmhg,
            "diastolic_mmhg": b.diastolic_mmhg,
            "theta_cna_s": b.theta_cna_s,
            "theta_vna_s": b.theta_vna_s,
            "xi_cna_s": b.xi_cna_s,
            "xi_vna_s": b.xi_vna_s,
            "theta_cna_nominal_s": b.theta_cna_nominal_s,
            "theta_vna_nominal_s": b.theta_vna_nominal_s,
        }
        for b in result["heartbeat"]
    ]
    result["latency_us_p50"] = quantile(latencies, 0.5)
    result["latency_us_p99"] = quantile(latencies, 0.99)
    result["latency_us_max"] = max(latencies) if latencies else None
    # Stamp (simulated time on ROS time) minus arrival: constant if sim time does not drift.
    tenth = max(1, len(offsets) // 10)
    result["offset_us_first_tenth_median"] = quantile(offsets[:tenth], 0.5)
    result["offset_us_last_tenth_median"] = quantile(offsets[-tenth:], 0.5)
    result["listen_s"] = seconds
    result["neural_activity_count"] = len(neural)
    result["ecg_block_count"] = len(ecg)
    result["ecg_sample_count"] = sum(len(b.samples_mv) for b in ecg)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
