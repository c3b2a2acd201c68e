"""A differential-drive robot inside MuJoCo: which joints are its wheels, what
its planar state is, and what the planar model cannot see (slip, pitch, roll,
contact forces).

Any MJCF works, generated or hand-written: name its two wheel joints (or the
actuators that drive them) and its base body. Everything else is read from the
engine:

- A, the axle midpoint: the midpoint of the two wheel joints' anchors;
- the heading theta: the horizontal direction perpendicular to the axle
  (left anchor minus right anchor, turned by -90 degrees about z);
- v and omega: the base body's velocity at A along the heading, and its yaw rate;
- a wheel's sign: +1 when a positive joint speed drives the robot forward
  (the joint's axis is +left), -1 when the axis points the other way;
- pitch and roll (REP-103: pitch positive nose down, roll positive left side
  up): of the base body, from its orientation at rest after settling;
- slip: the speed at which a wheel's contact point slides over the floor
  (0 while the wheel is off the floor, which its normal force, 0 then, tells:
  no column is ever NaN); normal forces: of each wheel's contacts, and of
  every other contact of the robot (caster, chassis).
"""

from __future__ import annotations

import math
import os
from typing import List, Sequence, Tuple, Union

import mujoco
import numpy as np

from .model import BASE_BODY, LEFT_WHEEL, RIGHT_WHEEL, ModelError

__all__ = ["EngineRobot", "EXTRA_COLUMNS", "EXTRA_UNITS"]

#: What the engine adds to the core's log columns, in order, and their units.
EXTRA_COLUMNS = ("slip_r", "slip_l", "pitch", "roll", "normal_r", "normal_l", "normal_other")
EXTRA_UNITS = ("m/s", "m/s", "rad", "rad", "N", "N", "N")

_UP = np.array([0.0, 0.0, 1.0])


def _names(model: mujoco.MjModel, objtype: mujoco.mjtObj, count: int, keep=lambda i: True) -> str:
    names = [mujoco.mj_id2name(model, objtype, i) for i in range(count) if keep(i)]
    return ", ".join(n for n in names if n) or "(none named)"


class _Wheel:
    """One wheel: its joint, how a torque reaches it, and its body's geoms."""

    def __init__(self, model: mujoco.MjModel, name: str, side: str, source: str):
        hinge = int(mujoco.mjtJoint.mjJNT_HINGE)
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        actuator = -1
        if joint < 0:
            actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if actuator >= 0:
                if model.actuator_trntype[actuator] != mujoco.mjtTrn.mjTRN_JOINT:
                    raise ModelError(f"{source}: {side} wheel: actuator '{name}' does not drive a joint")
                joint = int(model.actuator_trnid[actuator, 0])
        if joint < 0:
            hinges = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt, lambda i: model.jnt_type[i] == hinge)
            actuators = _names(model, mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu)
            raise ModelError(f"{source}: {side} wheel '{name}': no joint or actuator of that name (hinge joints: "
                             f"{hinges}; actuators: {actuators})")
        if model.jnt_type[joint] != hinge:
            raise ModelError(f"{source}: {side} wheel '{name}': joint '{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint)}' "
                             f"is not a hinge")
        if actuator < 0:  # the first actuator on the joint, if any
            for a in range(model.nu):
                if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[a, 0] == joint:
                    actuator = a
                    break
        self.joint = joint
        self.dof = int(model.jnt_dofadr[joint])
        self.body = int(model.jnt_bodyid[joint])
        self.actuator = actuator
        self.torque_per_ctrl = 1.0
        self.ctrl_range = self.force_range = None  # a torque applied to the joint directly: no limit
        if actuator >= 0:
            a = actuator
            aname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
            if (model.actuator_gaintype[a] != mujoco.mjtGain.mjGAIN_FIXED
                    or model.actuator_biastype[a] != mujoco.mjtBias.mjBIAS_NONE
                    or model.actuator_dyntype[a] != mujoco.mjtDyn.mjDYN_NONE):
                raise ModelError(f"{source}: {side} wheel: actuator '{aname}' is not a torque motor (expected "
                                 f"<motor>: fixed gain, no bias, no dynamics); name the joint instead to apply "
                                 f"torques directly")
            self.torque_per_ctrl = float(model.actuator_gear[a, 0] * model.actuator_gainprm[a, 0])
            if self.torque_per_ctrl == 0:
                raise ModelError(f"{source}: {side} wheel: actuator '{aname}' has gear x gain = 0")
            self.ctrl = int(model.actuator_ctrladr[a]) if hasattr(model, "actuator_ctrladr") else a
            self.gear = float(model.actuator_gear[a, 0])
            self.ctrl_range = tuple(model.actuator_ctrlrange[a]) if model.actuator_ctrllimited[a] else None
            self.force_range = tuple(model.actuator_forcerange[a]) if model.actuator_forcelimited[a] else None
        self.geoms = {g for g in range(model.ngeom) if model.geom_bodyid[g] == self.body}
        self.sign = 1.0  # set from the geometry by EngineRobot

    def joint_torque(self, joint_torque: float) -> float:
        """The joint torque the engine applies for `joint_torque` asked: MuJoCo clamps the control to the
        actuator's ctrlrange and its force to forcerange (a motor: force = gain ctrl, torque = gear force)."""
        if self.actuator < 0:
            return joint_torque
        ctrl = joint_torque / self.torque_per_ctrl
        if self.ctrl_range is not None:
            ctrl = min(max(ctrl, self.ctrl_range[0]), self.ctrl_range[1])
        force = ctrl * self.torque_per_ctrl / self.gear
        if self.force_range is not None:
            force = min(max(force, self.force_range[0]), self.force_range[1])
        return force * self.gear

    def torque_limit(self) -> float:
        """The largest |torque| the actuator delivers in both directions [N m] (inf without limits)."""
        return min(abs(self.joint_torque(-math.inf)), abs(self.joint_torque(math.inf)))


class EngineRobot:
    """A MuJoCo model and data of a differential-drive robot, read and driven as the planar plant.

    ``EngineRobot(model, right_wheel=..., left_wheel=..., base=...)``; ``EngineRobot.from_xml(text)``,
    ``EngineRobot.from_file(path)``. Wheel names are joints or actuators. Raises ModelError with the
    names the model does have when one is missing.
    """

    def __init__(self, model: mujoco.MjModel, *, right_wheel: str = RIGHT_WHEEL, left_wheel: str = LEFT_WHEEL,
                 base: str = BASE_BODY, source: str = "<model>"):
        self.model, self.source = model, source
        self.data = mujoco.MjData(model)
        self.right = _Wheel(model, right_wheel, "right", source)
        self.left = _Wheel(model, left_wheel, "left", source)
        if self.right.joint == self.left.joint:
            raise ModelError(f"{source}: the right and left wheels name the same joint")
        self.base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base)
        if self.base < 0:
            raise ModelError(f"{source}: base body '{base}': no body of that name (bodies: "
                             f"{_names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody, lambda i: i > 0)})")
        if model.body_dofnum[self.base] == 0 and model.body_parentid[self.base] == 0:
            raise ModelError(f"{source}: base body '{base}' is fixed to the world (expected a free body)")
        self._free = self._free_joint()
        self._robot_bodies = self._subtree(self.base)
        self._forward_local = self._lateral_local = np.zeros(3)
        self._velocity = np.zeros(6)
        self._force = np.zeros(6)
        self._applied = np.zeros(2)
        self._calibrate()

    @classmethod
    def from_xml(cls, xml: str, **names) -> "EngineRobot":
        try:
            model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as e:
            raise ModelError(f"<generated model>: MuJoCo rejected it: {e}") from None
        return cls(model, source=names.pop("source", "<generated model>"), **names)

    @classmethod
    def from_file(cls, path: Union[str, "os.PathLike[str]"], **names) -> "EngineRobot":
        path = os.fspath(path)
        if not os.path.isfile(path):
            raise ModelError(f"{path}: no such MJCF file")
        try:
            model = mujoco.MjModel.from_xml_path(path)
        except ValueError as e:
            raise ModelError(f"{path}: MuJoCo cannot load it: {e}") from None
        return cls(model, source=path, **names)

    # ------------------------------------------------------------------ set-up
    def _free_joint(self) -> int:
        """The free joint that carries the base (on it or an ancestor)."""
        m = self.model
        body = self.base
        while body > 0:
            for j in range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body]):
                if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                    return j
            body = m.body_parentid[body]
        raise ModelError(f"{self.source}: base body '{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, self.base)}' "
                         f"has no free joint (a mobile robot moves freely on the floor)")

    def _subtree(self, root: int) -> set:
        m = self.model
        bodies = {root}
        for b in range(root + 1, m.nbody):
            if m.body_parentid[b] in bodies:
                bodies.add(b)
        return bodies

    def _calibrate(self) -> None:
        """Wheel signs and the body-fixed forward axis, from the model's reference pose."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        mujoco.mj_forward(m, d)
        fwd, lat = self._axes()
        rot = d.xmat[self.base].reshape(3, 3)
        self._forward_local, self._lateral_local = rot.T @ fwd, rot.T @ lat
        for w in (self.right, self.left):
            axis = d.xaxis[w.joint]
            # A positive speed about `axis` rolls the wheel centre along axis x up.
            w.sign = 1.0 if float(np.cross(axis, _UP) @ fwd) > 0 else -1.0
            if abs(float(axis @ lat)) < 0.9:
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, w.joint)
                raise ModelError(f"{self.source}: wheel joint '{name}': its axis {np.round(axis, 3).tolist()} is not "
                                 f"along the axle (the line between the two wheel joints)")
        self.half_track = float(np.linalg.norm(self._anchors()[1] - self._anchors()[0])) / 2

    def _anchors(self) -> Tuple[np.ndarray, np.ndarray]:
        return self.data.xanchor[self.right.joint], self.data.xanchor[self.left.joint]

    def _axes(self) -> Tuple[np.ndarray, np.ndarray]:
        """(forward, left) horizontal unit vectors from the axle."""
        right, left = self._anchors()
        lat = left - right
        lat = lat - (lat @ _UP) * _UP
        n = np.linalg.norm(lat)
        if n < 1e-9:
            raise ModelError(f"{self.source}: the two wheel joints are at the same place (no axle)")
        lat = lat / n
        return np.cross(lat, _UP), lat

    def reset(self, pose: Sequence[float] = (0.0, 0.0, 0.0), velocity: Sequence[float] = (0.0, 0.0),
              settle: float = 0.3) -> None:
        """Rest on the floor, then stand A at `pose` [x, y, theta] moving at `velocity` [v, omega]
        with the wheels rolling. `settle` [s]: the model falls onto its supports from its
        reference pose with the motors off, so that it starts at rest on its contacts."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.apply_torque((0.0, 0.0))
        for _ in range(int(round(settle / m.opt.timestep))):
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        # Turn and move the whole robot about the vertical through A (position and yaw only).
        x, y, theta = self.pose()
        qa = int(m.jnt_qposadr[self._free])
        a = (self._anchors()[0] + self._anchors()[1]) / 2
        turn = float(pose[2]) - theta
        c, s = math.cos(turn), math.sin(turn)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        origin = d.qpos[qa:qa + 3].copy()
        d.qpos[qa:qa + 3] = rot @ (origin - a) + np.array([pose[0], pose[1], a[2]])
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.flatten())
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, quat, d.qpos[qa + 3:qa + 7].copy())
        d.qpos[qa + 3:qa + 7] = q
        d.qvel[:] = 0.0
        d.qacc_warmstart[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._rest = d.xmat[self.base].reshape(3, 3).copy()
        self._forward_local = self._rest.T @ self._axes()[0]
        self._lateral_local = self._rest.T @ self._axes()[1]
        v, w = float(velocity[0]), float(velocity[1])
        if v or w:
            fwd = self._axes()[0]
            va, body = int(m.jnt_dofadr[self._free]), int(m.jnt_bodyid[self._free])
            # A free joint's velocity: its body origin's (world frame), then the angular one (body frame).
            d.qvel[va:va + 3] = v * fwd + np.cross(w * _UP, d.xpos[body] - a)
            d.qvel[va + 3:va + 6] = d.xmat[body].reshape(3, 3).T @ (w * _UP)
            radius = self.wheel_radius()
            d.qvel[self.right.dof] = self.right.sign * (v + self.half_track * w) / radius
            d.qvel[self.left.dof] = self.left.sign * (v - self.half_track * w) / radius
            mujoco.mj_forward(m, d)

    def wheel_radius(self) -> float:
        """Height of the wheel axle above the floor at rest [m] (the rolling radius)."""
        right, left = self._anchors()
        return float((right[2] + left[2]) / 2)

    # ---------------------------------------------------------------- reading
    def pose(self) -> Tuple[float, float, float]:
        """[x, y, theta] of A (the axle midpoint); needs the data's kinematics current."""
        right, left = self._anchors()
        a = (right + left) / 2
        fwd, _ = self._axes()
        return float(a[0]), float(a[1]), math.atan2(float(fwd[1]), float(fwd[0]))

    def state(self) -> np.ndarray:
        """[x, y, theta, v, omega], the planar plant's state, from the engine (mj_forward first)."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        x, y, theta = self.pose()
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, self.base, self._velocity, 0)
        w, lin = self._velocity[:3], self._velocity[3:]
        a = np.array([x, y, (self._anchors()[0][2] + self._anchors()[1][2]) / 2])
        v_a = lin + np.cross(w, a - d.xpos[self.base])
        fwd, _ = self._axes()
        return np.array([x, y, theta, float(v_a @ fwd), float(w[2])])

    def wheel_angles(self) -> np.ndarray:
        """[phi_R, phi_L] [rad], each positive rolling forward: what a wheel's encoder counts."""
        q = self.data.qpos
        return np.array([w.sign * q[self.model.jnt_qposadr[w.joint]] for w in (self.right, self.left)])

    def wheel_speeds(self) -> np.ndarray:
        """[phi_dot_R, phi_dot_L] [rad/s], each positive rolling forward."""
        return np.array([w.sign * self.data.qvel[w.dof] for w in (self.right, self.left)])

    def extras(self) -> np.ndarray:
        """The EXTRA_COLUMNS now (after state(), which brings the data up to date)."""
        m, d = self.model, self.data
        rot = d.xmat[self.base].reshape(3, 3)
        fwd, lat = rot @ self._forward_local, rot @ self._lateral_local
        pitch = -math.asin(max(-1.0, min(1.0, float(fwd[2]))))
        roll = math.asin(max(-1.0, min(1.0, float(lat[2]))))
        normal = [0.0, 0.0, 0.0]
        slip = [0.0, 0.0]
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            if b1 not in self._robot_bodies and b2 not in self._robot_bodies:
                continue
            mujoco.mj_contactForce(m, d, i, self._force)
            which = 2
            for k, wheel in enumerate((self.right, self.left)):
                if c.geom1 in wheel.geoms or c.geom2 in wheel.geoms:
                    which = k
                    other = b2 if c.geom1 in wheel.geoms else b1
                    s = self._sliding_speed(wheel.body, other, c.pos, c.frame[:3])
                    slip[k] = max(slip[k], s)
            normal[which] += float(self._force[0])
        return np.array([slip[0], slip[1], pitch, roll, *normal])

    def _point_velocity(self, body: int, point: np.ndarray) -> np.ndarray:
        if body == 0:
            return np.zeros(3)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, body, self._velocity, 0)
        return self._velocity[3:] + np.cross(self._velocity[:3], point - self.data.xpos[body])

    def _sliding_speed(self, wheel: int, other: int, point: np.ndarray, normal: np.ndarray) -> float:
        rel = self._point_velocity(wheel, point) - self._point_velocity(other, point)
        return float(np.linalg.norm(rel - (rel @ normal) * normal))

    # ---------------------------------------------------------------- driving
    def delivered(self, torque: Sequence[float]) -> np.ndarray:
        """The wheel torques [tau_R, tau_L] [N m] the engine applies when `torque` is asked (the
        actuators' ctrlrange and forcerange clamp it), what the log's tau_*_applied hold."""
        return np.array([w.sign * w.joint_torque(w.sign * float(tau)) for w, tau in zip((self.right, self.left), torque)])

    def torque_limit(self) -> float:
        """The largest wheel torque both actuators deliver both ways [N m] (inf for torques applied directly)."""
        return min(self.right.torque_limit(), self.left.torque_limit())

    def extra_supports(self) -> List[str]:
        """The robot's contacts with the world now that the planar model does not have: any besides the
        two wheels' that can carry a friction force (condim > 1 and friction > 0: a third wheel, a
        skid, the chassis on the floor); a frictionless one is a caster, which the model has. One
        description per body. Call it at rest on the floor (after reset())."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        wheels = self.right.geoms | self.left.geoms
        found: dict = {}
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            mine, other = (c.geom1, c.geom2) if b1 in self._robot_bodies else (c.geom2, c.geom1)
            if (b1 in self._robot_bodies) == (b2 in self._robot_bodies) or mine in wheels:
                continue
            if c.dim > 1 and c.friction[0] > 0:
                body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[mine]) or f"#{m.geom_bodyid[mine]}"
                geom = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, mine) or f"#{mine}"
                found.setdefault(body, f"body '{body}' (geom '{geom}', condim {int(c.dim)}, friction "
                                       f"{c.friction[0]:g}) rests on the floor with friction")
        return list(found.values())

    def apply_torque(self, torque: Sequence[float]) -> None:
        """Wheel torques [tau_R, tau_L] [N m] (positive drives forward), held until the next call."""
        d = self.data
        for wheel, tau in zip((self.right, self.left), torque):
            joint_torque = wheel.sign * float(tau)
            if wheel.actuator >= 0:
                d.ctrl[wheel.ctrl] = joint_torque / wheel.torque_per_ctrl
            else:
                d.qfrc_applied[wheel.dof] = joint_torque

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def __repr__(self) -> str:
        return f"<EngineRobot {self.source}: half-track {self.half_track:.4g} m>"
