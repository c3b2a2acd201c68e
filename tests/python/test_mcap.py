"""to_mcap() and `python -m backstep run --mcap`: every channel read back and checked against the log.

Read with the mcap package's reader; protobuf messages decoded from the schema the file
carries (mcap_protobuf's DecoderFactory, as a viewer would), JSON ones with json.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import backstep
from conftest import optional

PER_PERIOD = {
    # topic: (schema name, message encoding, schema encoding)
    "/tf": ("foxglove.FrameTransforms", "protobuf", "protobuf"),
    "/robot/pose": ("foxglove.PoseInFrame", "protobuf", "protobuf"),
    "/reference/pose": ("foxglove.PoseInFrame", "protobuf", "protobuf"),
    "/measurement": ("backstep.Measurement", "json", "jsonschema"),
    "/command": ("backstep.Command", "json", "jsonschema"),
    "/velocity": ("backstep.Velocity", "json", "jsonschema"),
    "/error": ("backstep.TrackingError", "json", "jsonschema"),
    "/torque": ("backstep.WheelTorques", "json", "jsonschema"),
    "/gains": ("backstep.Gains", "json", "jsonschema"),
    "/status": ("backstep.Status", "json", "jsonschema"),
}
ONCE = {"/reference/path": ("foxglove.SceneUpdate", "protobuf", "protobuf")}
#: One message per period whose measurement was not lost.
MEASURED = {"/robot/measured": ("foxglove.PoseInFrame", "protobuf", "protobuf")}
#: The log columns the protobuf channels carry (the rest are in JSON_FIELDS).
POSE_COLUMNS = {"t", "x", "y", "theta", "x_r", "y_r", "theta_r", "x_m", "y_m", "theta_m"}

#: JSON topic -> {field: log column}
JSON_FIELDS = {
    "/command": {"v_c": "v_c", "omega_c": "omega_c"},
    "/velocity": {"v": "v", "omega": "omega", "v_r": "v_r", "omega_r": "omega_r", "e_v": "e_v", "e_omega": "e_omega"},
    "/error": {"e_x": "e_x", "e_y": "e_y", "e_theta": "e_theta"},
    "/measurement": {"x_m": "x_m", "y_m": "y_m", "theta_m": "theta_m", "v_m": "v_m", "omega_m": "omega_m"},
    "/torque": {"tau_r": "tau_r", "tau_l": "tau_l", "tau_r_applied": "tau_r_applied", "tau_l_applied": "tau_l_applied"},
    "/gains": {"k_x": "k_x", "k_y": "k_y", "k_theta": "k_theta"},
    "/status": {"status": "status"},
}


def read_mcap(path):
    """{topic: [(log_time, decoded message)]}, {topic: (schema name, message enc., schema enc., schema)}, metadata."""
    reader_mod = optional("mcap.reader", "mcap")
    decoder_mod = optional("mcap_protobuf.decoder", "mcap")
    factory = decoder_mod.DecoderFactory()
    messages, channels = {}, {}
    with open(path, "rb") as f:
        reader = reader_mod.make_reader(f)
        summary = reader.get_summary()
        counts = dict(summary.statistics.channel_message_counts)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if channel.message_encoding == "protobuf":
                decode = factory.decoder_for(channel.message_encoding, schema)
                assert decode is not None, f"{channel.topic}: no protobuf decoder from the file's schema"
                value = decode(message.data)
            else:
                assert channel.message_encoding == "json"
                value = json.loads(message.data)
            messages.setdefault(channel.topic, []).append((message.log_time, value))
            channels[channel.topic] = (schema.name, channel.message_encoding, schema.encoding, schema)
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    by_topic = {summary.channels[cid].topic: n for cid, n in counts.items()}
    return messages, channels, metadata, by_topic


def heading(q) -> float:
    assert q.x == 0.0 and q.y == 0.0
    assert math.isclose(q.z * q.z + q.w * q.w, 1.0, rel_tol=0, abs_tol=1e-15)
    return 2.0 * math.atan2(q.z, q.w)


def same_angle(a: float, b: float) -> bool:
    return abs(math.remainder(a - b, 2.0 * math.pi)) <= 1e-12


@pytest.fixture(scope="module")
def run():
    # Detuned gains and an adaptive controller: the gains move, so /gains is not a constant. Noisy
    # sensors that lose a measurement now and then, and motors with a lag: what the controller
    # measured differs from the truth, and the applied torques from the commanded ones.
    return backstep.simulate({"name": "mcap_check", "duration": 3.0, "trajectory": {"type": "circular"},
                              "controller": {"gains": {"k_y": 5.0, "k_theta": 2.0}},
                              "sensors": {"pose_noise": [0.01, 0.01, 0.01], "dropout": 0.1},
                              "plant": {"actuator": {"time_constant": 0.05}}}, "adaptive-exact")


def test_every_channel_matches_the_log(run, tmp_path):
    path = tmp_path / "run.mcap"
    run.to_mcap(path)
    messages, channels, metadata, counts = read_mcap(path)
    log = run.log
    rows = log.rows
    assert rows == 300

    # Topics, schemas, encodings, counts.
    expected = {**PER_PERIOD, **ONCE, **MEASURED}
    assert set(channels) == set(expected)
    for topic, (schema, msg_enc, schema_enc) in expected.items():
        assert channels[topic][:3] == (schema, msg_enc, schema_enc), topic
    for topic in PER_PERIOD:
        assert counts[topic] == len(messages[topic]) == rows, topic
    assert counts["/reference/path"] == len(messages["/reference/path"]) == 1
    measured = np.isfinite(log["x_m"]) & np.isfinite(log["y_m"]) & np.isfinite(log["theta_m"])
    assert 0 < measured.sum() < rows  # the dropouts happened
    assert counts["/robot/measured"] == len(messages["/robot/measured"]) == measured.sum()
    # The whole log is in the file: every column on a channel.
    assert set(backstep.log_column_names) == POSE_COLUMNS | {c for f in JSON_FIELDS.values() for c in f.values()}

    # Each message at its period's time, in order.
    t_ns = [round(t * 1e9) for t in log["t"]]
    for topic in PER_PERIOD:
        assert [ns for ns, _ in messages[topic]] == t_ns, topic

    # The poses: /tf (world -> robot, world -> reference) and the two PoseInFrame channels.
    x, y, th = log["x"], log["y"], log["theta"]
    xr, yr, thr = log["x_r"], log["y_r"], log["theta_r"]
    for k, (_, tf) in enumerate(messages["/tf"]):
        robot, ref = tf.transforms
        assert (robot.parent_frame_id, robot.child_frame_id) == ("world", "robot")
        assert (ref.parent_frame_id, ref.child_frame_id) == ("world", "reference")
        assert robot.timestamp.seconds * 10**9 + robot.timestamp.nanos == t_ns[k]
        assert (robot.translation.x, robot.translation.y, robot.translation.z) == (x[k], y[k], 0.0)
        assert (ref.translation.x, ref.translation.y) == (xr[k], yr[k])
        assert same_angle(heading(robot.rotation), th[k]) and same_angle(heading(ref.rotation), thr[k]), k
    kept = np.flatnonzero(measured)  # the periods /robot/measured has a message for
    poses = (("/robot/pose", (x, y, th), range(rows)), ("/reference/pose", (xr, yr, thr), range(rows)),
             ("/robot/measured", (log["x_m"], log["y_m"], log["theta_m"]), kept))
    for topic, (px, py, pth), periods in poses:
        assert [ns for ns, _ in messages[topic]] == [t_ns[k] for k in periods], topic
        for k, (_, msg) in zip(periods, messages[topic]):
            assert msg.frame_id == "world"
            assert msg.timestamp.seconds * 10**9 + msg.timestamp.nanos == t_ns[k]
            assert (msg.pose.position.x, msg.pose.position.y) == (px[k], py[k]), (topic, k)
            assert same_angle(heading(msg.pose.orientation), pth[k]), (topic, k)

    # The path: the whole reference as one line in the world frame, and the robot's outline.
    (_, scene), = messages["/reference/path"]
    entities = {e.id: e for e in scene.entities}
    assert set(entities) == {"reference_path", "robot"}
    line = entities["reference_path"].lines[0]
    assert entities["reference_path"].frame_id == "world"
    assert [(p.x, p.y) for p in line.points] == list(zip(xr.tolist(), yr.tolist()))
    robot_box = entities["robot"]
    assert robot_box.frame_id == "robot" and robot_box.frame_locked
    assert robot_box.cubes[0].size.y == pytest.approx(2.0 * run.config.plant.robot.half_track)

    # Commands, velocities, errors, torques, gains, status: every field, exactly.
    for topic, fields in JSON_FIELDS.items():
        schema = json.loads(channels[topic][3].data)
        assert set(schema["properties"]) == set(schema["required"]) == set(fields), topic
        for k, (_, msg) in enumerate(messages[topic]):
            assert set(msg) == set(fields), topic
            for field, column in fields.items():
                value = log[column][k]
                assert msg[field] == (value if np.isfinite(value) else None), (topic, field, k)
    assert np.ptp(log["k_y"]) > 0  # the gains channel carries moving gains
    # The channels carry columns that differ: measured from true, applied from commanded.
    assert np.nanmax(np.abs(log["x_m"] - log["x"])) > 1e-3
    assert np.max(np.abs(log["tau_r_applied"] - log["tau_r"])) > 1e-3

    doc = json.loads(metadata["backstep"]["metrics_json"])
    assert metadata["backstep"]["controller"] == "adaptive-exact" and doc["metrics"] == run.metrics
    assert metadata["backstep"]["rows"] == str(rows)


def test_float_run(tmp_path):
    r = backstep.simulate({"name": "f", "duration": 0.5, "trajectory": {"type": "linear"}}, scalar="float")
    r.to_mcap(tmp_path / "f.mcap")
    messages, _, _, counts = read_mcap(tmp_path / "f.mcap")
    assert counts["/torque"] == r.log.rows == 50
    assert [m["tau_r"] for _, m in messages["/torque"]] == r.log["tau_r"].tolist()


def test_cli_writes_mcap(scenarios, tmp_path, capsys):
    from backstep.cli import main

    out = tmp_path / "lin.mcap"
    assert main(["run", str(scenarios / "linear.yaml"), "--set", "duration=1", "--mcap", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    messages, _, metadata, counts = read_mcap(out)
    assert counts["/tf"] == 100 and metadata["backstep"]["scenario"] == "linear"
    r = backstep.simulate(scenarios / "linear.yaml", "fixed", {"duration": 1})
    assert [m["tau_l"] for _, m in messages["/torque"]] == r.log["tau_l"].tolist()


def test_cli_run_needs_an_output(scenarios, capsys):
    from backstep.cli import main

    with pytest.raises(SystemExit) as e:
        main(["run", str(scenarios / "linear.yaml")])
    assert e.value.code == 2 and "--out DIR, --mcap FILE.mcap" in capsys.readouterr().err


def test_cli_set_errors_name_set(scenarios, tmp_path, capsys):
    from backstep.cli import main

    assert main(["run", str(scenarios / "linear.yaml"), "--set", "controller.gains.k_yy=1", "--mcap",
                 str(tmp_path / "x.mcap")]) == 2
    assert "backstep: error: --set: controller.gains.k_yy: unknown key" in capsys.readouterr().err
    assert not (tmp_path / "x.mcap").exists()
