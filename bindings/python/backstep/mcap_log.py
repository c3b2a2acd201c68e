"""A run as an MCAP file that replays in Foxglove.

    backstep.simulate("config/scenarios/circular.yaml", "adaptive-nn").to_mcap("circular.mcap")
    python -m backstep run config/scenarios/circular.yaml --mcap circular.mcap

One message per control period on each per-period channel, stamped with the
period's time t (simulated time from 0, in ns: Foxglove shows it as seconds
after 1970-01-01). Every value is a column of the C++ log, unchanged.

Foxglove's well-known schemas (the ``foxglove-schemas-protobuf`` package,
protobuf-encoded) where one exists, so the 3D panel draws the run:

==================  ========================  =====================================================
topic               schema                    what
==================  ========================  =====================================================
/tf                 foxglove.FrameTransforms  world -> robot (x, y, theta) and world -> reference
/robot/pose         foxglove.PoseInFrame      the robot's pose in the world frame
/reference/pose     foxglove.PoseInFrame      the reference pose
/robot/measured     foxglove.PoseInFrame      the pose the controller measured (sensors: noise,
                                              delay, odometry); no message where it was lost
/reference/path     foxglove.SceneUpdate      once, at t = 0: the whole reference path as a line,
                                              and the robot's outline, which follows frame robot
==================  ========================  =====================================================

and JSON messages with a JSON Schema each for the signals Foxglove plots
(``/torque.tau_r`` in a Plot panel), named ``backstep.<Name>``:

==================  ================================  =========================================
/command            backstep.Command                  v_c, omega_c: the velocity command
/velocity           backstep.Velocity                 v, omega, v_r, omega_r, e_v, e_omega
/error              backstep.TrackingError            e_x, e_y, e_theta (robot frame)
/measurement        backstep.Measurement              x_m, y_m, theta_m, v_m, omega_m: what the
                                                      controller measured (null where it was lost)
/torque             backstep.WheelTorques             tau_r, tau_l (commanded), tau_r_applied,
                                                      tau_l_applied (by the motors, after their lag)
/gains              backstep.Gains                    k_x, k_y, k_theta
/status             backstep.Status                   the controller's Status bits
==================  ================================  =========================================

The file's metadata record ``backstep`` holds the scenario, the controller,
the scalar type and the metrics (as metrics.json). Needs ``mcap``,
``mcap-protobuf-support`` and ``foxglove-schemas-protobuf``
(``pip install 'backstep[mcap]'``).
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, List, Sequence, Tuple, Union

__all__ = ["write_mcap", "JSON_CHANNELS", "FOXGLOVE_CHANNELS", "WORLD_FRAME", "ROBOT_FRAME", "REFERENCE_FRAME"]

WORLD_FRAME = "world"
ROBOT_FRAME = "robot"
REFERENCE_FRAME = "reference"

#: topic -> (schema name, [(message field, log column), ...]) of the JSON channels.
JSON_CHANNELS: Dict[str, Tuple[str, List[Tuple[str, str]]]] = {
    "/command": ("backstep.Command", [("v_c", "v_c"), ("omega_c", "omega_c")]),
    "/velocity": ("backstep.Velocity", [("v", "v"), ("omega", "omega"), ("v_r", "v_r"), ("omega_r", "omega_r"),
                                        ("e_v", "e_v"), ("e_omega", "e_omega")]),
    "/error": ("backstep.TrackingError", [("e_x", "e_x"), ("e_y", "e_y"), ("e_theta", "e_theta")]),
    "/measurement": ("backstep.Measurement", [("x_m", "x_m"), ("y_m", "y_m"), ("theta_m", "theta_m"),
                                              ("v_m", "v_m"), ("omega_m", "omega_m")]),
    "/torque": ("backstep.WheelTorques", [("tau_r", "tau_r"), ("tau_l", "tau_l"),
                                          ("tau_r_applied", "tau_r_applied"), ("tau_l_applied", "tau_l_applied")]),
    "/gains": ("backstep.Gains", [("k_x", "k_x"), ("k_y", "k_y"), ("k_theta", "k_theta")]),
    "/status": ("backstep.Status", [("status", "status")]),
}

#: topic -> Foxglove schema name of the protobuf channels (one message per period but /reference/path,
#: and /robot/measured only where the measurement was not lost).
FOXGLOVE_CHANNELS: Dict[str, str] = {
    "/tf": "foxglove.FrameTransforms",
    "/robot/pose": "foxglove.PoseInFrame",
    "/reference/pose": "foxglove.PoseInFrame",
    "/robot/measured": "foxglove.PoseInFrame",
    "/reference/path": "foxglove.SceneUpdate",
}


def _missing(e: ImportError) -> ImportError:
    return ImportError(f"writing MCAP needs the packages mcap, mcap-protobuf-support and foxglove-schemas-protobuf "
                       f"({e.name or e} is not installed): pip install 'backstep[mcap]'", name=e.name)


def _finite(v: float) -> Any:
    # JSON has no NaN or infinity; a state that is not finite (a faulted run) becomes null.
    return v if math.isfinite(v) else None


def _json_schema(name: str, fields: Sequence[Tuple[str, str]], units: Dict[str, str]) -> bytes:
    props: Dict[str, Any] = {}
    for field, column in fields:
        if field == "status":
            props[field] = {"type": "integer", "minimum": 0,
                            "description": "the controller step's Status bits (0: ok; see backstep.Status)"}
        else:
            unit = units.get(column, "")
            props[field] = {"type": ["number", "null"],
                            "description": f"log column {column}" + (f" [{unit}]" if unit else "") +
                                           " (null where it is not finite)"}
    schema = {"title": name, "type": "object", "properties": props, "required": [f for f, _ in fields],
              "additionalProperties": False}
    return json.dumps(schema, ensure_ascii=False).encode("utf-8")


def write_mcap(result: Any, path: Union[str, "os.PathLike[str]"]) -> None:
    """Write one SimulationResult as MCAP (see the module's docstring for the channels)."""
    try:
        from foxglove_schemas_protobuf.Color_pb2 import Color
        from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
        from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
        from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
        from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
        from foxglove_schemas_protobuf.Point3_pb2 import Point3
        from foxglove_schemas_protobuf.Pose_pb2 import Pose
        from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
        from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
        from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
        from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
        from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
        from google.protobuf.timestamp_pb2 import Timestamp
        from mcap.well_known import MessageEncoding, SchemaEncoding
        from mcap.writer import Writer
        from mcap_protobuf.schema import register_schema
    except ImportError as e:
        raise _missing(e) from None

    log = result.log
    columns = {name: log[name].tolist() for name in log}  # Python floats: exact, and fast to read
    times = [round(t * 1e9) for t in columns["t"]]

    def stamp(ns: int) -> Timestamp:
        return Timestamp(seconds=ns // 1_000_000_000, nanos=ns % 1_000_000_000)

    def pose(x: float, y: float, theta: float) -> Pose:
        # A rotation by theta about z: q = (0, 0, sin(theta/2), cos(theta/2)).
        return Pose(position=Vector3(x=x, y=y, z=0.0),
                    orientation=Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta)))

    with open(os.fspath(path), "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="backstep")
        channels: Dict[str, int] = {}
        for topic, schema_name in FOXGLOVE_CHANNELS.items():
            cls = {"foxglove.FrameTransforms": FrameTransforms, "foxglove.PoseInFrame": PoseInFrame,
                   "foxglove.SceneUpdate": SceneUpdate}[schema_name]
            channels[topic] = writer.register_channel(topic, MessageEncoding.Protobuf, register_schema(writer, cls))
        units = dict(result.units)
        for topic, (schema_name, fields) in JSON_CHANNELS.items():
            schema = writer.register_schema(schema_name, SchemaEncoding.JSONSchema, _json_schema(schema_name, fields,
                                                                                                 units))
            channels[topic] = writer.register_channel(topic, MessageEncoding.JSON, schema)

        def add(topic: str, ns: int, data: bytes) -> None:
            writer.add_message(channels[topic], log_time=ns, data=data, publish_time=ns)

        # The scene, once: the reference path (a line in the world) and the robot's outline
        # (a box 2b wide in frame robot, which /tf moves).
        t0 = times[0] if times else 0
        robot = result.config.plant.robot
        width = 2.0 * float(robot.half_track)
        path_line = LinePrimitive(type=LinePrimitive.LINE_STRIP, pose=pose(0.0, 0.0, 0.0), thickness=0.02,
                                  scale_invariant=False, color=Color(r=0.1, g=0.1, b=0.1, a=1.0),
                                  points=[Point3(x=x, y=y, z=0.0) for x, y in zip(columns["x_r"], columns["y_r"])])
        body = CubePrimitive(pose=pose(0.0, 0.0, 0.0), size=Vector3(x=width, y=width, z=0.1),
                             color=Color(r=0.12, g=0.47, b=0.71, a=0.8))
        scene = SceneUpdate(entities=[
            SceneEntity(timestamp=stamp(t0), frame_id=WORLD_FRAME, id="reference_path", lines=[path_line]),
            SceneEntity(timestamp=stamp(t0), frame_id=ROBOT_FRAME, id="robot", frame_locked=True, cubes=[body]),
        ])
        add("/reference/path", t0, scene.SerializeToString())

        for k, ns in enumerate(times):
            ts = stamp(ns)
            robot_pose = pose(columns["x"][k], columns["y"][k], columns["theta"][k])
            ref_pose = pose(columns["x_r"][k], columns["y_r"][k], columns["theta_r"][k])
            tf = FrameTransforms(transforms=[
                FrameTransform(timestamp=ts, parent_frame_id=WORLD_FRAME, child_frame_id=ROBOT_FRAME,
                               translation=robot_pose.position, rotation=robot_pose.orientation),
                FrameTransform(timestamp=ts, parent_frame_id=WORLD_FRAME, child_frame_id=REFERENCE_FRAME,
                               translation=ref_pose.position, rotation=ref_pose.orientation),
            ])
            add("/tf", ns, tf.SerializeToString())
            add("/robot/pose", ns, PoseInFrame(timestamp=ts, frame_id=WORLD_FRAME, pose=robot_pose).SerializeToString())
            add("/reference/pose", ns,
                PoseInFrame(timestamp=ts, frame_id=WORLD_FRAME, pose=ref_pose).SerializeToString())
            measured = (columns["x_m"][k], columns["y_m"][k], columns["theta_m"][k])
            if all(math.isfinite(v) for v in measured):  # a lost measurement draws nothing
                add("/robot/measured", ns,
                    PoseInFrame(timestamp=ts, frame_id=WORLD_FRAME, pose=pose(*measured)).SerializeToString())
            for topic, (_, fields) in JSON_CHANNELS.items():
                msg = {f: (int(columns[c][k]) if f == "status" else _finite(columns[c][k])) for f, c in fields}
                add(topic, ns, json.dumps(msg, allow_nan=False).encode("utf-8"))

        writer.add_metadata("backstep", {
            "scenario": result.scenario,
            "controller": result.controller,
            "rows": str(log.rows),
            "metrics_json": json.dumps(result.metrics_document),
        })
        writer.finish()
