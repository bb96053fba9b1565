#!/usr/bin/env python3
"""Independent check of an `analyzer --mcap-out` file against its input and the JSON report.

Reads both files with the PyPI `mcap` reader and decodes every message with the protobuf schema
stored in the file (`mcap-protobuf-support`); nothing of the Rust code is trusted. Checks that
the measured channels are copied whole, that the prediction channel has one message per tick
with errors = predicted - measured, that the RMSE recomputed from the error fields equals the
report's within 1e-9, and that the predicted leg's frames hang from `body` under `predicted/`.

Usage: verify_analysis_mcap.py ANALYSIS.mcap INPUT.mcap REPORT.json
Prints "<what> <value>" lines; exits non-zero on any problem.
"""
import json
import math
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

JOINT_FIELDS = ("q_measured_rad", "q_pred_rad", "q_error_rad", "q_open_loop_rad",
                "q_open_loop_error_rad", "link_end_error_m")
PREDICTED_CHAIN = [("body", "predicted/body"), ("predicted/body", "predicted/hip"),
                   ("predicted/hip", "predicted/thigh"), ("predicted/thigh", "predicted/knee"),
                   ("predicted/knee", "predicted/foot")]


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def messages(path):
    """(topic, schema name, log_time, decoded) for every message, and the summary."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), Ros2DecoderFactory()])
        summary = reader.get_summary()
        if summary is None:
            fail(f"{path}: no summary section")
        out = [(ch.topic, schema.name, msg.log_time, dec)
               for schema, ch, msg, dec in reader.iter_decoded_messages(log_time_order=False)]
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = sorted(a.name for a in reader.iter_attachments())
    return out, summary, meta, attachments


def rmse(values):
    return math.sqrt(sum(v * v for v in values) / len(values))


def main(analysis_path, input_path, report_path):
    report = json.load(open(report_path))
    out, summary, meta, attachments = messages(analysis_path)
    src, _, src_meta, src_attachments = messages(input_path)
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        # The URDF is a ROS 2 string, as the viewers read it; the rest is protobuf.
        want = ("cdr", "ros2msg") if ch.topic == "/robot_description" else ("protobuf",) * 2
        if (ch.message_encoding, schema.encoding) != want:
            fail(f"{ch.topic}: encodings {ch.message_encoding}, {schema.encoding}")
    # The measured channels, message for message.
    def wire(d):  # protobuf messages re-encoded; the ROS 2 URDF string as its text
        return d.SerializeToString() if hasattr(d, "SerializeToString") else d.data.encode()

    copied = [(t, s, lt, wire(d)) for t, s, lt, d in out if not t.startswith("/analysis/")]
    original = [(t, s, lt, wire(d)) for t, s, lt, d in src]
    if sorted(copied, key=lambda m: (m[0], m[2])) != sorted(original, key=lambda m: (m[0], m[2])):
        fail(f"measured channels differ from the input ({len(copied)} vs {len(original)} messages)")
    for name, values in src_meta.items():
        if meta.get(name) != values:
            fail(f"metadata `{name}` not copied")
    if not set(src_attachments) <= set(attachments):
        fail(f"attachments {attachments}, input had {src_attachments}")
    if "analysis" not in meta or float(meta["analysis"]["horizon_secs"]) != report["horizon_s"]:
        fail(f"analysis metadata {meta.get('analysis')}")
    # The prediction: one per tick, at the tick's log time.
    ticks = {lt: d for t, _, lt, d in out if t == "/leg/joints"}
    rows = [(lt, d) for t, s, lt, d in out if t == "/analysis/joints"]
    if len(rows) != report["ticks"]:
        fail(f"{len(rows)} prediction messages for {report['ticks']} ticks")
    # The report names joints; the file's calibration says which index each name is.
    joints = [src_meta["calibration"][f"joint{j}.name"] for j in range(3)]
    errors = {"k_step": [[] for _ in range(3)], "open_loop": [[] for _ in range(3)]}
    foot = []
    windows = set()
    for lt, row in rows:
        if lt not in ticks or ticks[lt].tick != row.tick:
            fail(f"prediction at {lt} ns has no /leg/joints tick {row.tick}")
        for field in JOINT_FIELDS:
            if len(getattr(row, field)) != 3:
                fail(f"{field} has {len(getattr(row, field))} values")
        for j in range(3):
            e = row.q_pred_rad[j] - row.q_measured_rad[j]
            if abs(e - row.q_error_rad[j]) > 1e-12:
                fail(f"tick {row.tick}: q_error_rad[{j}] {row.q_error_rad[j]} != {e}")
            errors["k_step"][j].append(row.q_error_rad[j])
            errors["open_loop"][j].append(row.q_open_loop_error_rad[j])
        foot.append(row.link_end_error_m[2])
        windows.add(row.window)
    if len(windows) != report["horizon_windows"]:
        fail(f"{len(windows)} windows, the report says {report['horizon_windows']}")
    worst = 0.0
    for j, name in enumerate(joints):
        mine = rmse(errors["k_step"][j])
        theirs = report["k_step"]["joints"][name]["rmse_rad"]
        worst = max(worst, abs(mine - theirs))
        if abs(mine - theirs) > 1e-9:
            fail(f"k_step {name}: RMSE from the file {mine} != report {theirs}")
        print(f"k_step.{name}.rmse_rad {mine:.12g}")
    # Open loop: the span until |error| first exceeds the threshold (a NaN counts), its RMSE
    # and largest error there.
    threshold = report["open_loop_span"]["threshold_rad"]
    for j, name in enumerate(joints):
        span = []
        for e in errors["open_loop"][j]:
            if not abs(e) <= threshold:
                break
            span.append(e)
        theirs = report["open_loop_span"]["joints"][name]
        if len(span) != theirs["samples"]:
            fail(f"open loop {name}: {len(span)} ticks within {threshold} rad in the file, "
                 f"the report says {theirs['samples']}")
        if not span:
            fail(f"open loop {name}: the first tick is off by more than {threshold} rad")
        for what, mine in (("rmse_rad", rmse(span)), ("max_rad", max(map(abs, span)))):
            worst = max(worst, abs(mine - theirs[what]))
            if abs(mine - theirs[what]) > 1e-9:
                fail(f"open loop {name}: {what} from the file {mine} != report {theirs[what]}")
        print(f"open_loop_span.{name}.samples {len(span)} rmse_rad {rmse(span):.12g}")
    o4 = report["k_step"]["link_ends"]["O4"]["rmse_m"]
    if abs(rmse(foot) - o4) > 1e-9:
        fail(f"O4 RMSE from the file {rmse(foot)} != report {o4}")
    print(f"k_step.O4.rmse_m {rmse(foot):.12g}")
    print(f"largest RMSE difference {worst:.3g}")
    # The predicted leg.
    tfs = [(lt, d) for t, _, lt, d in out if t == "/analysis/tf"]
    measured_tf = [lt for t, _, lt, _ in out if t == "/tf"]
    if not tfs or [lt for lt, _ in tfs] != measured_tf:
        fail(f"{len(tfs)} predicted legs at other times than the {len(measured_tf)} /tf messages")
    for _, tf in tfs:
        chain = [(t.parent_frame_id, t.child_frame_id) for t in tf.transforms]
        if chain != PREDICTED_CHAIN:
            fail(f"predicted chain {chain}")
    print(f"/analysis/joints {len(rows)}")
    print(f"/analysis/tf {len(tfs)}")


if __name__ == "__main__":
    main(*sys.argv[1:4])
