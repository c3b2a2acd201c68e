"""ROS 2 bags in and out, without ROS: a run as a rosbag2 a ROS 2 user can ``ros2 bag play``,
and such a bag back as a recorded run the core's metrics and figures accept.

Needs the ``bags`` extra (``pip install '.[bags]'``: rosbags, which reads and writes rosbag2 in
sqlite3 and MCAP storage with its own CDR, no ROS install; ``make bags-deps`` puts it in .venv).

- :func:`export`: a run directory (``log.csv`` + ``metrics.json`` as ``backstep run`` /
  ``python -m backstep run`` write them) or a :class:`backstep.SimulationResult` as a bag:
  ``/odom`` (nav_msgs/msg/Odometry, ``odom`` -> ``base_link``, REP-105), ``/cmd_vel``
  (geometry_msgs/msg/TwistStamped, the commanded v_c, omega_c), ``/joint_states``
  (sensor_msgs/msg/JointState: both wheels' angle, speed and applied torque), ``/tf``
  (tf2_msgs/msg/TFMessage, odom -> base_link), ``/plan`` (nav_msgs/msg/Path: the whole
  reference, once, at the first stamp) and ``/reference/twist`` (geometry_msgs/msg/TwistStamped:
  v_r, omega_r). One message per control period, stamped ``start_ns + round(t * 1e9)``.
- :func:`read`: a bag back as a :class:`backstep.SimulationResult` (a ``RecordedRun``): one row
  per ``/odom`` message; the other topics held at their last message at or before each row's
  stamp. Topic names are configurable (``topics={"odom": "/robot/odom"}``). What a bag does not
  carry is filled and said in ``result.warnings``: the pose the controller measured is the
  odometry, the gains are the scenario's, ``status`` is 0.

Errors are :class:`BagError` (a ValueError), one line naming the bag, the topic and what was
expected: a missing topic, a type that does not fit, stamps that are not increasing or repeat.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from .simulate import ScenarioLike, SimulationResult, scenario_config

__all__ = ["BagError", "DEFAULT_TOPICS", "TOPIC_TYPES", "DEFAULT_JOINTS", "export", "read", "read_run_dir"]

PathLike = Union[str, "os.PathLike[str]"]

#: What each topic of a backstep bag is called by default (keys: the names of ``topics=``).
DEFAULT_TOPICS: Dict[str, str] = {"odom": "/odom", "cmd_vel": "/cmd_vel", "joint_states": "/joint_states",
                                  "tf": "/tf", "path": "/plan", "reference_twist": "/reference/twist"}
#: The message type each topic must have.
TOPIC_TYPES: Dict[str, str] = {"odom": "nav_msgs/msg/Odometry", "cmd_vel": "geometry_msgs/msg/TwistStamped",
                               "joint_states": "sensor_msgs/msg/JointState", "tf": "tf2_msgs/msg/TFMessage",
                               "path": "nav_msgs/msg/Path", "reference_twist": "geometry_msgs/msg/TwistStamped"}
#: The wheel joints' names in /joint_states: [right, left].
DEFAULT_JOINTS: Tuple[str, str] = ("wheel_right_joint", "wheel_left_joint")
#: Topics a bag must have for :func:`read` (the others are optional unless named in ``topics=``).
REQUIRED = ("odom", "cmd_vel", "path")
STORAGES = ("sqlite3", "mcap")


class BagError(ValueError):
    """A bag that cannot be read as a run, or a run that cannot be written as a bag."""


def _rosbags():
    try:
        from rosbags.rosbag2 import Reader, StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ImportError("backstep.bag needs rosbags: pip install '.[bags]' from the repository (or pip install "
                          "rosbags); `make bags-deps` installs it into .venv", name="rosbags") from None
    return Reader, Writer, StoragePlugin, get_typestore(Stores.ROS2_HUMBLE)


def _topics(topics: Optional[Mapping[str, str]]) -> Dict[str, str]:
    out = dict(DEFAULT_TOPICS)
    for key, name in (topics or {}).items():
        if key not in DEFAULT_TOPICS:
            raise BagError(f"topics: {key!r}: unknown; expected some of {', '.join(DEFAULT_TOPICS)}")
        if not isinstance(name, str) or not name.startswith("/"):
            raise BagError(f"topics: {key} = {name!r}: expected a topic name starting with /")
        out[key] = name
    return out


# --------------------------------------------------------------------------------------------- export


def read_run_dir(run_dir: PathLike) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
    """A run directory's log.csv (column name -> array) and metrics.json (the document)."""
    d = Path(run_dir)
    log_path, metrics_path = d / "log.csv", d / "metrics.json"
    for p in (log_path, metrics_path):
        if not p.is_file():
            raise BagError(f"{d}: no {p.name} (expected a run directory as `backstep run --out DIR` writes it)")
    with open(log_path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(log_path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise BagError(f"{log_path}: {data.shape[1]} values a row, {len(header)} names in the header")
    missing = [c for c in ("t", "x", "y", "theta", "v", "omega", "x_r", "y_r", "theta_r") if c not in header]
    if missing:
        raise BagError(f"{log_path}: no column {', '.join(missing)} (expected the columns of log_column_names)")
    with open(metrics_path, encoding="utf-8") as f:
        doc = json.load(f)
    return {name: data[:, i] for i, name in enumerate(header)}, doc


def _stamp(ts, ns: int):
    return ts.types["builtin_interfaces/msg/Time"](sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def _header(ts, ns: int, frame: str):
    return ts.types["std_msgs/msg/Header"](stamp=_stamp(ts, ns), frame_id=frame)


def _quaternion(ts, theta: float):
    return ts.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))


def _pose(ts, x: float, y: float, theta: float):
    t = ts.types
    return t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0),
                                       orientation=_quaternion(ts, float(theta)))


def _twist(ts, v: float, omega: float):
    t = ts.types
    return t["geometry_msgs/msg/Twist"](linear=t["geometry_msgs/msg/Vector3"](x=float(v), y=0.0, z=0.0),
                                        angular=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=float(omega)))


def export(run: Union[PathLike, SimulationResult], out: PathLike, *, storage: str = "sqlite3",
           topics: Optional[Mapping[str, str]] = None, scenario: Optional[ScenarioLike] = None,
           joints: Sequence[str] = DEFAULT_JOINTS, odom_frame: str = "odom", base_frame: str = "base_link",
           start_ns: int = 0) -> Path:
    """Write a run as a rosbag2 directory `out` (which must not exist); returns its path.

    run: a run directory (log.csv + metrics.json) or a SimulationResult. storage: "sqlite3"
    (default) or "mcap". topics: other names for some topics (keys of DEFAULT_TOPICS).
    scenario: the run's scenario, for the wheels' radius and half-track of /joint_states
    (default: a SimulationResult's own config; for a run directory the default robot,
    config/robot.yaml's numbers). joints: the wheel joints' names [right, left]. Stamps are
    start_ns + round(t * 1e9) [ns]; payloads are float64, so they read back exactly.
    """
    Reader, Writer, StoragePlugin, ts = _rosbags()
    if storage not in STORAGES:
        raise BagError(f"storage = {storage!r}: expected one of {', '.join(STORAGES)}")
    if len(joints) != 2:
        raise BagError(f"joints: expected the two wheel joints' names [right, left], got {list(joints)}")
    names = _topics(topics)
    if isinstance(run, SimulationResult):
        log = {name: np.asarray(run.log[name]) for name in run.log}
        robot = run.config.robot if scenario is None else scenario_config(scenario).robot
    else:
        log, _ = read_run_dir(run)
        robot = scenario_config(scenario).robot if scenario is not None else _core.RobotParams()
    out = Path(out)
    if out.exists():
        raise BagError(f"{out}: already exists (rosbag2 writes a new directory)")
    t = log["t"]
    if len(t) == 0:
        raise BagError(f"{run}: the run has no rows")
    stamps = [int(start_ns) + int(round(float(s) * 1e9)) for s in t]
    if any(b <= a for a, b in zip(stamps, stamps[1:])):
        raise BagError(f"{run}: times not strictly increasing at the nanosecond")
    R, L = float(robot.wheel_radius), float(robot.half_track)
    # The wheels' speeds of the true body velocity, their angles integrated over each period (rectangle rule).
    speed_r, speed_l = (log["v"] + L * log["omega"]) / R, (log["v"] - L * log["omega"]) / R
    dt = np.diff(t, prepend=t[0])
    angle_r, angle_l = np.cumsum(np.concatenate([[0.0], speed_r[:-1]]) * dt), \
        np.cumsum(np.concatenate([[0.0], speed_l[:-1]]) * dt)
    effort_r = log.get("tau_r_applied", log.get("tau_r"))
    effort_l = log.get("tau_l_applied", log.get("tau_l"))
    T = ts.types
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    zero36 = np.zeros(36)
    with Writer(out, version=8, storage_plugin=plugin) as w:
        conn = {key: w.add_connection(names[key], TOPIC_TYPES[key], typestore=ts) for key in DEFAULT_TOPICS}

        def put(key: str, ns: int, msg: Any) -> None:
            w.write(conn[key], ns, ts.serialize_cdr(msg, TOPIC_TYPES[key]))

        poses = [T["geometry_msgs/msg/PoseStamped"](header=_header(ts, ns, odom_frame),
                                                    pose=_pose(ts, xr, yr, thr))
                 for ns, xr, yr, thr in zip(stamps, log["x_r"], log["y_r"], log["theta_r"])]
        put("path", stamps[0], T["nav_msgs/msg/Path"](header=_header(ts, stamps[0], odom_frame), poses=poses))
        for k, ns in enumerate(stamps):
            pose = _pose(ts, log["x"][k], log["y"][k], log["theta"][k])
            put("odom", ns, T["nav_msgs/msg/Odometry"](
                header=_header(ts, ns, odom_frame), child_frame_id=base_frame,
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=zero36),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=_twist(ts, log["v"][k], log["omega"][k]),
                                                                 covariance=zero36)))
            tf = T["geometry_msgs/msg/TransformStamped"](
                header=_header(ts, ns, odom_frame), child_frame_id=base_frame,
                transform=T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](x=float(log["x"][k]), y=float(log["y"][k]), z=0.0),
                    rotation=_quaternion(ts, float(log["theta"][k]))))
            put("tf", ns, T["tf2_msgs/msg/TFMessage"](transforms=[tf]))
            if "v_c" in log:
                put("cmd_vel", ns, T["geometry_msgs/msg/TwistStamped"](header=_header(ts, ns, base_frame),
                                                                       twist=_twist(ts, log["v_c"][k],
                                                                                    log["omega_c"][k])))
            put("reference_twist", ns, T["geometry_msgs/msg/TwistStamped"](
                header=_header(ts, ns, odom_frame), twist=_twist(ts, log["v_r"][k], log["omega_r"][k])))
            put("joint_states", ns, T["sensor_msgs/msg/JointState"](
                header=_header(ts, ns, base_frame), name=list(joints),
                position=np.array([angle_r[k], angle_l[k]]), velocity=np.array([speed_r[k], speed_l[k]]),
                effort=np.array([0.0 if effort_r is None else effort_r[k], 0.0 if effort_l is None else effort_l[k]])))
    return out


# ----------------------------------------------------------------------------------------------- read


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _check_stamps(bag: Path, topic: str, ns: np.ndarray, what: str = "header stamps") -> None:
    d = np.diff(ns)
    if np.any(d == 0):
        k = int(np.argmax(d == 0)) + 1
        raise BagError(f"{bag}: {topic}: duplicated {what[:-1]} {ns[k]} ns at message {k} (the same as message "
                       f"{k - 1}): expected strictly increasing stamps")
    if np.any(d < 0):
        k = int(np.argmax(d < 0)) + 1
        raise BagError(f"{bag}: {topic}: {what} not sorted: message {k} has {ns[k]} ns, before message {k - 1}'s "
                       f"{ns[k - 1]} ns: expected strictly increasing stamps")


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _held(src_ns: np.ndarray, values: np.ndarray, at_ns: np.ndarray, before: Any) -> np.ndarray:
    """values[i] of the last src stamp <= each at stamp (`before` ahead of the first)."""
    idx = np.searchsorted(src_ns, at_ns, side="right") - 1
    out = np.where((idx >= 0)[:, None] if values.ndim == 2 else idx >= 0, values[np.maximum(idx, 0)], before)
    return out


def read(bag: PathLike, topics: Optional[Mapping[str, str]] = None, *, scenario: Optional[ScenarioLike] = None,
         joints: Sequence[str] = DEFAULT_JOINTS, controller: Optional[str] = None) -> SimulationResult:
    """A bag (sqlite3 or MCAP; as :func:`export` writes it, or a robot's) as a recorded run.

    topics: other names for some topics (keys of DEFAULT_TOPICS); odom, cmd_vel and path must be
    in the bag, joint_states and reference_twist may be absent unless named here (then the
    torques are 0 and the reference's v_r, omega_r come from the path's differences; the
    result's warnings say so). scenario: the config the run is held with (its gains fill k_x,
    k_y, k_theta; its duration must cover the bag); default: one built from the bag (control
    period the median odometry interval, the path as linear waypoints). Row k: t = its /odom
    stamp less the first [s]; the pose and velocity (and the measured ones) the odometry's,
    theta unwrapped; the reference the last path pose at or before it; e the tracking error
    in the robot's frame. Raises BagError.
    """
    Reader, _, _, ts = _rosbags()
    bag = Path(bag)
    names = _topics(topics)
    explicit = set((topics or {}).keys())
    if not bag.exists():
        raise BagError(f"{bag}: no such bag (a rosbag2 directory, or its .mcap / .db3 file)")
    try:
        reader = Reader(bag)
        reader.open()
    except Exception as e:  # rosbags' ReaderError and friends: one line
        raise BagError(f"{bag}: not a readable rosbag2 ({type(e).__name__}: {e})") from None
    warnings: List[str] = []
    try:
        by_topic = {c.topic: c for c in reader.connections}
        conns = {}
        for key, topic in names.items():
            if key == "tf":
                continue
            c = by_topic.get(topic)
            if c is None:
                if key in REQUIRED or key in explicit:
                    have = ", ".join(f"{c.topic} ({c.msgtype})" for c in reader.connections) or "none"
                    raise BagError(f"{bag}: {topic}: no such topic (expected {TOPIC_TYPES[key]} for {key}); "
                                   f"the bag has {have}")
                continue
            if c.msgtype != TOPIC_TYPES[key]:
                raise BagError(f"{bag}: {topic}: type {c.msgtype}, expected {TOPIC_TYPES[key]}")
            conns[key] = c
        msgs: Dict[str, List[Any]] = {key: [] for key in conns}
        key_of = {c.id: key for key, c in conns.items()}
        for c, _, raw in reader.messages(connections=list(conns.values())):
            msgs[key_of[c.id]].append(ts.deserialize_cdr(raw, c.msgtype))
    finally:
        reader.close()
    odom = msgs["odom"]
    if not odom:
        raise BagError(f"{bag}: {names['odom']}: no messages (expected {TOPIC_TYPES['odom']}, one per row)")
    o_ns = np.array([_ns(m.header.stamp) for m in odom], dtype=np.int64)
    _check_stamps(bag, names["odom"], o_ns)
    n = len(odom)
    t = (o_ns - o_ns[0]) / 1e9
    x = np.array([m.pose.pose.position.x for m in odom])
    y = np.array([m.pose.pose.position.y for m in odom])
    theta = np.unwrap(np.array([_yaw(m.pose.pose.orientation) for m in odom]))
    v = np.array([m.twist.twist.linear.x for m in odom])
    omega = np.array([m.twist.twist.angular.z for m in odom])

    cmd = msgs["cmd_vel"]
    if not cmd:
        raise BagError(f"{bag}: {names['cmd_vel']}: no messages (expected {TOPIC_TYPES['cmd_vel']})")
    c_ns = np.array([_ns(m.header.stamp) for m in cmd], dtype=np.int64)
    _check_stamps(bag, names["cmd_vel"], c_ns)
    c_val = np.array([[m.twist.linear.x, m.twist.angular.z] for m in cmd])
    vc, wc = _held(c_ns, c_val, o_ns, 0.0).T

    paths = msgs["path"]
    if not paths or not paths[-1].poses:
        raise BagError(f"{bag}: {names['path']}: no path poses (expected {TOPIC_TYPES['path']} with the reference)")
    poses = paths[-1].poses
    p_ns = np.array([_ns(p.header.stamp) for p in poses], dtype=np.int64)
    _check_stamps(bag, names["path"], p_ns, "pose stamps")
    ref = np.array([[p.pose.position.x, p.pose.position.y, _yaw(p.pose.orientation)] for p in poses])
    ref[:, 2] = np.unwrap(ref[:, 2])
    xr, yr, thr = _held(p_ns, ref, o_ns, ref[0]).T

    if "reference_twist" in msgs and msgs["reference_twist"]:
        rt = msgs["reference_twist"]
        r_ns = np.array([_ns(m.header.stamp) for m in rt], dtype=np.int64)
        _check_stamps(bag, names["reference_twist"], r_ns)
        vr, wr = _held(r_ns, np.array([[m.twist.linear.x, m.twist.angular.z] for m in rt]), o_ns, 0.0).T
    else:
        dt_ref = np.gradient(t) if n > 1 else np.ones(1)
        vr = np.hypot(np.gradient(xr), np.gradient(yr)) / dt_ref if n > 1 else np.zeros(1)
        wr = np.gradient(thr) / dt_ref if n > 1 else np.zeros(1)
        warnings.append(f"{names['reference_twist']}: not in the bag: v_r, omega_r are the path's differences")

    tau = np.zeros((n, 2))
    if "joint_states" in msgs and msgs["joint_states"]:
        js = msgs["joint_states"]
        j_ns = np.array([_ns(m.header.stamp) for m in js], dtype=np.int64)
        _check_stamps(bag, names["joint_states"], j_ns)
        efforts = np.empty((len(js), 2))
        for i, m in enumerate(js):
            try:
                idx = [list(m.name).index(j) for j in joints]
            except ValueError:
                raise BagError(f"{bag}: {names['joint_states']}: message {i} names joints {list(m.name)}, expected "
                               f"{list(joints)} (joints=[right, left])") from None
            if len(m.effort) <= max(idx):
                raise BagError(f"{bag}: {names['joint_states']}: message {i} has {len(m.effort)} efforts for "
                               f"{len(m.name)} joints: expected the wheels' torques")
            efforts[i] = [m.effort[idx[0]], m.effort[idx[1]]]
        tau = _held(j_ns, efforts, o_ns, 0.0)
    else:
        warnings.append(f"{names['joint_states']}: not in the bag: the wheel torques are 0")

    if n > 1:
        period = float(np.median(np.diff(t)))
    else:
        period = 0.01
    if scenario is None:
        step = max(1, len(ref) // 2000)
        pts = [[float((p_ns[i] - o_ns[0]) / 1e9), float(ref[i, 0]), float(ref[i, 1])] for i in range(0, len(ref), step)]
        pts = [p for i, p in enumerate(pts) if i == 0 or p[0] > pts[i - 1][0]]
        if len(pts) < 2:
            pts = [[0.0, float(ref[0, 0]), float(ref[0, 1])], [max(period, float(t[-1])), float(ref[-1, 0]),
                                                                 float(ref[-1, 1])]]
        cfg = scenario_config({"name": bag.stem or bag.name, "duration": max(period, n * period),
                               "simulation": {"control_period": period},
                               "trajectory": {"type": "waypoints", "interpolation": "linear", "points": pts}})
    else:
        cfg = scenario_config(scenario)
    gains = cfg.controller.backstepping.gains
    dx, dy = xr - x, yr - y
    ex = np.cos(theta) * dx + np.sin(theta) * dy
    ey = -np.sin(theta) * dx + np.cos(theta) * dy
    eth = np.arctan2(np.sin(thr - theta), np.cos(thr - theta))
    value = {"t": t, "x": x, "y": y, "theta": theta, "x_r": xr, "y_r": yr, "theta_r": thr, "v_r": vr,
             "omega_r": wr, "e_x": ex, "e_y": ey, "e_theta": eth, "v": v, "omega": omega, "v_c": vc,
             "omega_c": wc, "tau_r": tau[:, 0], "tau_l": tau[:, 1], "k_x": np.full(n, gains.k_x),
             "k_y": np.full(n, gains.k_y), "k_theta": np.full(n, gains.k_theta), "e_v": vc - v,
             "e_omega": wc - omega, "status": np.zeros(n), "x_m": x, "y_m": y, "theta_m": theta, "v_m": v,
             "omega_m": omega, "tau_r_applied": tau[:, 0], "tau_l_applied": tau[:, 1]}
    log = np.column_stack([value[name] for name in _core.log_column_names])
    if n > cfg.periods():
        raise BagError(f"{bag}: {names['odom']}: {n} messages, more than the scenario's {cfg.periods()} control "
                       f"periods (its duration {cfg.duration:g} s at {cfg.control_period:g} s)")
    warnings.append("the measured pose is the odometry, the gains are the scenario's, status is 0")
    run = _core.RecordedRun(cfg, controller or "recorded", log, 0, engine=f"rosbag2 {bag.name}")
    result = SimulationResult(run)
    result.warnings = warnings
    return result


def main(args: Any) -> int:
    """``python -m backstep bag export|import`` (see cli.py)."""
    topics = {}
    for item in args.topic:
        key, sep, name = item.partition("=")
        if not sep:
            raise BagError(f"--topic {item}: expected KEY=NAME, e.g. odom=/robot/odom")
        topics[key] = name
    if args.bag_command == "export":
        out = export(args.run, args.out, storage=args.storage, topics=topics, scenario=args.scenario)
        print(f"bag export: {args.run} -> {out} ({args.storage})")
        return 0
    r = read(args.bag, topics, scenario=args.scenario)
    os.makedirs(args.out, exist_ok=True)
    r.write_log_csv(os.path.join(args.out, "log.csv"))
    r.write_metrics_json(os.path.join(args.out, "metrics.json"))
    m = r.metrics
    print(f"bag import: {args.bag} -> {args.out}: {r.log.rows} rows, position IAE {m['position_iae_m_s']:.4g} m s")
    return 0
