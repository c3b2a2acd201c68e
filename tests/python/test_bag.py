"""backstep.bag: a run as a ROS 2 bag (rosbags, no ROS) and back.

The round trip is exact within the bag's precision (stamps in ns, float64 payloads) in both
storages; the bag read with rosbags' own Reader has the topics, types, frames and stamps a
ROS 2 user expects (REP-105: odom -> base_link); each malformed bag gives one message naming
the bag, the topic and what was expected; the CLI does the same from the command line.
"""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import optional

rosbags = optional("rosbags", "bags")

import backstep  # noqa: E402
from backstep import bag  # noqa: E402
from backstep.cli import main as cli_main  # noqa: E402

#: Columns a bag carries exactly (the others: status is 0, the gains the scenario's).
CARRIED = ("x", "y", "v", "omega", "x_r", "y_r", "v_r", "omega_r", "v_c", "omega_c", "e_x", "e_y", "e_theta",
           "e_v", "e_omega", "tau_r_applied", "tau_l_applied", "x_m", "y_m", "v_m", "omega_m")


@pytest.fixture(scope="module")
def run(scenarios: Path):
    return backstep.simulate(scenarios / "circular.yaml", "adaptive-exact", {"duration": 4.0})


@pytest.fixture(scope="module")
def run_dir(run, tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("run")
    run.write_log_csv(d / "log.csv")
    run.write_metrics_json(d / "metrics.json")
    return d


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_round_trip_equals_the_run(run, tmp_path: Path, storage: str) -> None:
    path = bag.export(run, tmp_path / "b", storage=storage)
    back = bag.read(path)
    assert back.log.rows == run.log.rows
    np.testing.assert_allclose(back.log["t"], run.log["t"], rtol=0, atol=1e-9)  # stamps in ns
    for c in CARRIED:
        np.testing.assert_allclose(back.log[c], run.log[c], rtol=1e-12, atol=1e-12, err_msg=c)
    # theta through a quaternion and back, unwrapped: the circle turns past pi
    assert np.ptp(run.log["theta"]) > 0.5
    np.testing.assert_allclose(back.log["theta"], run.log["theta"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.log["theta_r"], run.log["theta_r"], rtol=0, atol=1e-12)
    for key in ("position_iae_m_s", "position_steady_state_rms_m", "heading_iae_rad_s", "torque_max_n_m",
                "control_effort_n2m2_s", "linear_acceleration_integral_m2_s3"):
        assert back.metrics[key] == pytest.approx(run.metrics[key], rel=1e-9, abs=1e-12), key
    assert back.engine.startswith("rosbag2")
    assert any("status is 0" in w for w in back.warnings)


def test_export_from_a_run_directory_equals_the_result(run, run_dir: Path, tmp_path: Path) -> None:
    from_dir = bag.read(bag.export(run_dir, tmp_path / "d", scenario=run.config))
    from_result = bag.read(bag.export(run, tmp_path / "r"))
    for c in ("t", *CARRIED):
        np.testing.assert_array_equal(from_dir.log[c], from_result.log[c], err_msg=c)


def test_rosbags_reader_sees_ros_types_frames_and_stamps(run, tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    path = bag.export(run, tmp_path / "b", storage="mcap", start_ns=1_700_000_000_000_000_000)
    ts = _typestore()
    with Reader(path) as r:
        types = {c.topic: c.msgtype for c in r.connections}
        assert types == {"/odom": "nav_msgs/msg/Odometry", "/cmd_vel": "geometry_msgs/msg/TwistStamped",
                         "/joint_states": "sensor_msgs/msg/JointState", "/tf": "tf2_msgs/msg/TFMessage",
                         "/plan": "nav_msgs/msg/Path", "/reference/twist": "geometry_msgs/msg/TwistStamped"}
        counts = {c.topic: c.msgcount for c in r.connections}
        n = run.log.rows
        assert counts == {"/odom": n, "/cmd_vel": n, "/joint_states": n, "/tf": n, "/plan": 1, "/reference/twist": n}
        seen = {}
        for c, stamp, raw in r.messages():
            msg = ts.deserialize_cdr(raw, c.msgtype)
            seen.setdefault(c.topic, []).append((stamp, msg))
    odom = seen["/odom"]
    k = 150
    stamp, m = odom[k]
    assert stamp == 1_700_000_000_000_000_000 + int(round(run.log["t"][k] * 1e9))
    assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == stamp  # log time = header stamp
    assert (m.header.frame_id, m.child_frame_id) == ("odom", "base_link")  # REP-105
    assert m.pose.pose.position.x == run.log["x"][k]
    assert math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w) * 2 == pytest.approx(
        math.remainder(run.log["theta"][k], 2 * math.pi), abs=1e-12)
    tf = seen["/tf"][k][1].transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("odom", "base_link")
    assert tf.transform.translation.y == run.log["y"][k]
    cmd = seen["/cmd_vel"][k][1]
    assert cmd.header.frame_id == "base_link" and cmd.twist.linear.x == run.log["v_c"][k]
    js = seen["/joint_states"][k][1]
    assert list(js.name) == list(bag.DEFAULT_JOINTS)
    R, L = run.config.robot.wheel_radius, run.config.robot.half_track
    assert js.velocity[0] == pytest.approx((run.log["v"][k] + L * run.log["omega"][k]) / R, rel=1e-12)
    assert list(js.effort) == [run.log["tau_r_applied"][k], run.log["tau_l_applied"][k]]
    path_msg = seen["/plan"][0][1]
    assert path_msg.header.frame_id == "odom" and len(path_msg.poses) == n
    assert path_msg.poses[k].pose.position.x == run.log["x_r"][k]


def test_topic_names_are_configurable(run, tmp_path: Path) -> None:
    names = {"odom": "/robot/odom", "cmd_vel": "/robot/cmd_vel"}
    path = bag.export(run, tmp_path / "b", topics=names)
    back = bag.read(path, topics=names)
    np.testing.assert_array_equal(back.log["x"], run.log["x"])
    with pytest.raises(bag.BagError, match=r"/odom: no such topic"):
        bag.read(path)
    with pytest.raises(bag.BagError, match=r"topics: 'odometry': unknown"):
        bag.read(path, topics={"odometry": "/odom"})


def test_a_bag_without_the_optional_topics_still_reads(run, tmp_path: Path) -> None:
    """A robot's bag may have no reference twist nor joint states: v_r, omega_r from the path, torques 0, said."""
    path = bag.export(run, tmp_path / "full")
    lean = _rewrite(path, tmp_path / "lean", drop={"/reference/twist", "/joint_states"})
    back = bag.read(lean)
    assert any("/reference/twist: not in the bag" in w for w in back.warnings)
    assert any("/joint_states: not in the bag" in w for w in back.warnings)
    assert np.all(back.log["tau_r"] == 0)
    inner = slice(5, -5)
    np.testing.assert_allclose(back.log["v_r"][inner], run.log["v_r"][inner], rtol=1e-3)
    with pytest.raises(bag.BagError, match=r"/joint_states: no such topic"):
        bag.read(lean, topics={"joint_states": "/joint_states"})  # named: required


def _rewrite(src: Path, dst: Path, *, drop=(), retype=None, stamps=None):
    """A copy of bag src with topics dropped, one retyped, or /odom's header stamps replaced."""
    from rosbags.rosbag2 import Reader, Writer

    ts = _typestore()
    with Reader(src) as r, Writer(dst, version=8) as w:
        out = {}
        for c in r.connections:
            if c.topic in drop:
                continue
            msgtype = (retype or {}).get(c.topic, c.msgtype)
            out[c.id] = (w.add_connection(c.topic, msgtype, typestore=ts), c.msgtype, msgtype)
        k = 0
        for c, stamp, raw in r.messages():
            if c.id not in out:
                continue
            conn, old, new = out[c.id]
            if new != old:
                msg = ts.types[new](header=ts.deserialize_cdr(raw, old).header, twist=ts.types[
                    "geometry_msgs/msg/Twist"](linear=ts.types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                                               angular=ts.types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)))
                raw = ts.serialize_cdr(msg, new)
            elif stamps is not None and c.topic == "/odom":
                msg = ts.deserialize_cdr(raw, old)
                ns = stamps(k, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
                msg.header.stamp = ts.types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
                raw = ts.serialize_cdr(msg, old)
                k += 1
            w.write(conn, stamp, raw)
    return dst


@pytest.fixture(scope="module")
def short_bag(scenarios: Path, tmp_path_factory) -> Path:
    r = backstep.simulate(scenarios / "linear.yaml", "fixed", {"duration": 0.5})
    return bag.export(r, tmp_path_factory.mktemp("short") / "b")


def _one_line(e: pytest.ExceptionInfo, path: Path, topic: str, expected: str) -> None:
    text = str(e.value)
    assert "\n" not in text and str(path) in text and topic in text and re.search(expected, text), text


def test_missing_topic_names_the_bag_topic_and_type(short_bag: Path, tmp_path: Path) -> None:
    p = _rewrite(short_bag, tmp_path / "no_odom", drop={"/odom"})
    with pytest.raises(bag.BagError) as e:
        bag.read(p)
    _one_line(e, p, "/odom", r"no such topic \(expected nav_msgs/msg/Odometry")


def test_wrong_type_names_what_was_expected(short_bag: Path, tmp_path: Path) -> None:
    p = _rewrite(short_bag, tmp_path / "retyped", retype={"/cmd_vel": "geometry_msgs/msg/TwistStamped",
                                                          "/odom": "geometry_msgs/msg/TwistStamped"})
    with pytest.raises(bag.BagError) as e:
        bag.read(p)
    _one_line(e, p, "/odom", r"type geometry_msgs/msg/TwistStamped, expected nav_msgs/msg/Odometry")


def test_unsorted_stamps(short_bag: Path, tmp_path: Path) -> None:
    p = _rewrite(short_bag, tmp_path / "unsorted", stamps=lambda k, ns: ns - 25_000_000 if k == 20 else ns)
    with pytest.raises(bag.BagError) as e:
        bag.read(p)
    _one_line(e, p, "/odom", r"not sorted: message 20 .*expected strictly increasing stamps")


def test_duplicated_stamps(short_bag: Path, tmp_path: Path) -> None:
    p = _rewrite(short_bag, tmp_path / "dup", stamps=lambda k, ns: ns - 10_000_000 if k == 7 else ns)
    with pytest.raises(bag.BagError) as e:
        bag.read(p)
    _one_line(e, p, "/odom", r"duplicated header stamp .* at message 7 .*expected strictly increasing stamps")


def test_not_a_bag(tmp_path: Path) -> None:
    (tmp_path / "junk").mkdir()
    with pytest.raises(bag.BagError, match=r"junk: not a readable rosbag2"):
        bag.read(tmp_path / "junk")
    with pytest.raises(bag.BagError, match=r"nowhere: no such bag"):
        bag.read(tmp_path / "nowhere")


def test_cli_export_and_import(run, run_dir: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "cli.bag"
    assert cli_main(["bag", "export", str(run_dir), "--out", str(out), "--storage", "mcap"]) == 0
    assert cli_main(["bag", "import", str(out), "--out", str(tmp_path / "back")]) == 0
    back = bag.read_run_dir(tmp_path / "back")[0]
    np.testing.assert_allclose(back["x"], run.log["x"], rtol=0, atol=0)
    assert cli_main(["bag", "import", str(out), "--out", str(tmp_path / "x"), "--topic", "odom=/nothing"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("backstep: error: ") and "/nothing: no such topic" in err and err.count("\n") == 1
    shutil.rmtree(tmp_path / "back")
