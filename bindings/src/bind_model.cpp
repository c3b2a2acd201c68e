// Status, kinematics, robot parameters, both dynamics forms and the plant.
#include <cstdio>
#include <deque>
#include <string>

#include "backstep/dynamics.hpp"
#include "backstep/kinematics.hpp"
#include "backstep/plant.hpp"
#include "common.hpp"

namespace backstep::python {

std::string repr_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

const char* describe_vector(const Vec2<double>& v) {
  static std::deque<std::string> texts;  // stable addresses
  texts.push_back("[" + repr_number(v[0]) + ", " + repr_number(v[1]) + "]");
  return texts.back().c_str();
}

namespace {

using S = double;
using V2 = Vec2<S>;
using V3 = Vec3<S>;
using V5 = Vec5<S>;

void bind_status(py::module_& m) {
  bind_enum<Status>(m, "Status", true,
                    "What a real-time step reports, as bit flags (several may be set). With fault_invalid_input or "
                    "fault_invalid_dt set, the output is the safe fallback (zero torque), not a command. The "
                    "log's `status` column holds these bits as a number: Status(int(x)).",
                    {{"ok", Status::ok},
                     {"command_limited", Status::command_limited},
                     {"torque_saturated", Status::torque_saturated},
                     {"gains_clipped", Status::gains_clipped},
                     {"traction_limited", Status::traction_limited},
                     {"watchdog_braking", Status::watchdog_braking},
                     {"watchdog_holding", Status::watchdog_holding},
                     {"posture", Status::posture},
                     {"command_held", Status::command_held},
                     {"fault_invalid_input", Status::fault_invalid_input},
                     {"fault_invalid_dt", Status::fault_invalid_dt}});
  m.def("is_fault", [](Status s) { return is_fault(s); }, py::arg("status"),
        "True when the step produced its safe fallback instead of a command.");
  m.def("wrap_angle", &wrap_angle<S>, py::arg("angle"), "Wrap an angle to (-pi, pi].");
}

void bind_kinematics(py::module_& m) {
  py::class_<WheelGeometry<S>>(m, "WheelGeometry", "Wheel radius R and half-track L, what the kinematics needs.")
      .def(py::init([](S wheel_radius, S half_track) {
             WheelGeometry<S> g{wheel_radius, half_track};
             check(g.validate());
             return g;
           }),
           py::arg("wheel_radius") = 0.095, py::arg("half_track") = 0.24)
      .def_readwrite("wheel_radius", &WheelGeometry<S>::wheel_radius, "R [m]")
      .def_readwrite("half_track", &WheelGeometry<S>::half_track, "L [m], wheel-to-centre distance")
      .def("validate", [](const WheelGeometry<S>& g) { check(g.validate()); },
           "Raise ValueError if a value is out of range.")
      .def("__repr__", [](const WheelGeometry<S>& g) {
        return "WheelGeometry(wheel_radius=" + repr_number(g.wheel_radius) +
               ", half_track=" + repr_number(g.half_track) + ")";
      });

  m.def("wheel_to_body", &wheel_to_body<S>, py::arg("geometry"), py::arg("wheel_speed"),
        "Forward kinematics: wheel speeds [phi_dot_R, phi_dot_L] (rad/s) -> body velocity [v, omega].");
  m.def("body_to_wheel", &body_to_wheel<S>, py::arg("geometry"), py::arg("body_velocity"),
        "Inverse kinematics: body velocity [v, omega] -> wheel speeds [phi_dot_R, phi_dot_L] (rad/s).");
  m.def("velocity_map", &velocity_map<S>, py::arg("theta"), "S(theta), 3x2: q_dot = S(theta) [v, omega].");
  m.def("pose_rate", &pose_rate<S>, py::arg("pose"), py::arg("body_velocity"),
        "World-frame pose rate q_dot = S(theta) [v, omega].");
  m.def("world_to_robot", &world_to_robot<S>, py::arg("theta"),
        "T_e(theta), 3x3: rotates a world-frame vector into the robot frame.");
  m.def("integrate_arc", &integrate_arc<S>, py::arg("pose"), py::arg("body_velocity"), py::arg("dt"),
        "Exact-arc odometry: the pose [x, y, theta] after moving with constant [v, omega] for dt seconds.");
  m.def("tracking_error", py::overload_cast<const Vec3<S>&, const Vec3<S>&>(&tracking_error<S>), py::arg("reference"),
        py::arg("pose"),
        "e_p = T_e(theta) (q_r - q), heading wrapped: [e_x, e_y, e_theta].");
}

void bind_robot(py::module_& m) {
  using R = RobotParams<S>;
  py::class_<R>(m, "RobotParams", "Physical parameters of the robot (the default robot of config/robot.yaml), SI units.")
      .def(py::init([](py::kwargs kw) {
        R r;
        py::object self = py::cast(r);
        for (auto item : kw) self.attr(item.first) = item.second;
        R out = self.cast<R>();
        check(out.validate());
        return out;
      }),
           "RobotParams(**fields): the defaults with the given fields replaced, validated.")
      .def_readwrite("chassis_mass", &R::chassis_mass, "m_c [kg]")
      .def_readwrite("chassis_inertia", &R::chassis_inertia, "I_c [kg m^2], yaw, about the chassis CoM")
      .def_readwrite("wheel_mass", &R::wheel_mass, "m_w [kg], each wheel")
      .def_readwrite("wheel_spin_inertia", &R::wheel_spin_inertia, "I_w [kg m^2], about the axle")
      .def_readwrite("wheel_diameter_inertia", &R::wheel_diameter_inertia, "I_m [kg m^2], about a diameter")
      .def_readwrite("wheel_radius", &R::wheel_radius, "R [m]")
      .def_readwrite("half_track", &R::half_track, "L [m], wheel-to-centre distance")
      .def_readwrite("com_offset", &R::com_offset, "d [m], centre of mass ahead of the axle midpoint A")
      .def_readwrite("com_height", &R::com_height, "h [m], chassis centre of mass above the wheel axle")
      .def_readwrite("caster_offset", &R::caster_offset, "c [m], caster contact ahead (+) or behind (-) the axle")
      .def_readwrite("friction_coefficient", &R::friction_coefficient, "mu [-], wheel-floor friction coefficient")
      .def("geometry", &R::geometry, "The WheelGeometry (R, L) of this robot.")
      .def("total_mass", &R::total_mass, "m = m_c + 2 m_w [kg]")
      .def("yaw_inertia", &R::yaw_inertia, "I = I_c + m_c d^2 + 2 m_w L^2 + 2 I_m [kg m^2], about A")
      .def("validate", [](const R& r) { check(r.validate()); },
           "Raise ValueError when no rigid body could have these parameters.")
      .def("__repr__", [](const R& r) {
        return "RobotParams(chassis_mass=" + repr_number(r.chassis_mass) +
               ", chassis_inertia=" + repr_number(r.chassis_inertia) + ", wheel_mass=" + repr_number(r.wheel_mass) +
               ", wheel_spin_inertia=" + repr_number(r.wheel_spin_inertia) +
               ", wheel_diameter_inertia=" + repr_number(r.wheel_diameter_inertia) +
               ", wheel_radius=" + repr_number(r.wheel_radius) + ", half_track=" + repr_number(r.half_track) +
               ", com_offset=" + repr_number(r.com_offset) + ", com_height=" + repr_number(r.com_height) +
               ", caster_offset=" + repr_number(r.caster_offset) +
               ", friction_coefficient=" + repr_number(r.friction_coefficient) + ")";
      });
  // The kinematics accept a robot wherever they want a geometry.
  py::reinterpret_borrow<py::class_<WheelGeometry<S>>>(m.attr("WheelGeometry"))
      .def(py::init([](const R& r) { return r.geometry(); }), py::arg("robot"), "The geometry of a robot.");
  py::implicitly_convertible<R, WheelGeometry<S>>();

  py::class_<WheelFriction<S>>(m, "WheelFriction", "Viscous friction against each wheel's spin.")
      .def(py::init([](S viscous) {
             WheelFriction<S> f{viscous};
             check(f.validate());
             return f;
           }),
           py::arg("viscous") = 0.0)
      .def_readwrite("viscous", &WheelFriction<S>::viscous, "b_w [N m s/rad]")
      .def("validate", [](const WheelFriction<S>& f) { check(f.validate()); }, kValidateDoc)
      .def("__repr__",
           [](const WheelFriction<S>& f) { return "WheelFriction(viscous=" + repr_number(f.viscous) + ")"; });
}


void bind_dynamics(py::module_& m) {
  m.def(
      "lagrange_acceleration",
      [](const RobotParams<S>& p, const V2& eta, const V2& torque, S theta, const WheelFriction<S>& f) {
        check(p.validate());
        check(f.validate());
        return lagrange::acceleration(p, f, theta, eta, torque);
      },
      py::arg("robot"), py::arg("body_velocity"), py::arg("wheel_torque"), py::arg("theta") = 0.0,
      py::arg_v("friction", WheelFriction<S>{}, "WheelFriction()"),
      "[v_dot, omega_dot] from the general constrained Lagrange form M q'' + V q' = B tau + A^T lambda, "
      "reduced by the null-space matrix S(q).");
  m.def(
      "lagrange_constraint_forces",
      [](const RobotParams<S>& p, const V2& eta, const V2& torque, S theta, const WheelFriction<S>& f) {
        check(p.validate());
        check(f.validate());
        return lagrange::constraint_multipliers(p, f, theta, eta, torque);
      },
      py::arg("robot"), py::arg("body_velocity"), py::arg("wheel_torque"), py::arg("theta") = 0.0,
      py::arg_v("friction", WheelFriction<S>{}, "WheelFriction()"),
      "The Lagrange multipliers: lateral force at A, then the two wheels' rolling forces [N].");
  m.def(
      "newton_euler_acceleration",
      [](const RobotParams<S>& p, const V2& eta, const V2& torque, const WheelFriction<S>& f) {
        check(p.validate());
        check(f.validate());
        return newton_euler::acceleration(p, f, eta, torque);
      },
      py::arg("robot"), py::arg("body_velocity"), py::arg("wheel_torque"), py::arg_v("friction", WheelFriction<S>{}, "WheelFriction()"),
      "[v_dot, omega_dot] from the free-body (Newton-Euler) equations of chassis and wheels.");
  m.def(
      "newton_euler_solve",
      [](const RobotParams<S>& p, const V2& eta, const V2& torque, const WheelFriction<S>& f) {
        check(p.validate());
        check(f.validate());
        const auto s = newton_euler::solve(p, f, eta, torque);
        py::dict d;
        d["acceleration"] = s.acceleration;
        d["traction_force"] = s.traction_force;
        d["lateral_force"] = s.lateral_force;
        return d;
      },
      py::arg("robot"), py::arg("body_velocity"), py::arg("wheel_torque"), py::arg_v("friction", WheelFriction<S>{}, "WheelFriction()"),
      "Newton-Euler with its forces: {'acceleration': [v_dot, omega_dot], 'traction_force': [F_R, F_L] (N), "
      "'lateral_force': N}.");
  m.def(
      "kinetic_energy",
      [](const RobotParams<S>& p, const V2& eta) {
        check(p.validate());
        return kinetic_energy(p, eta);
      },
      py::arg("robot"), py::arg("body_velocity"), "Kinetic energy of the moving robot [J].");

  using D = ReducedDynamics<S>;
  py::class_<D>(m, "ReducedDynamics",
                "The reduced model M_bar eta_dot + omega N eta = B_bar tau - F_bar eta, evaluated once from the "
                "Lagrange matrices (the form the plant integrates).")
      .def(py::init<const RobotParams<S>&, const WheelFriction<S>&>(), py::arg_v("robot", RobotParams<S>{}, "RobotParams()"),
           py::arg_v("friction", WheelFriction<S>{}, "WheelFriction()"))
      .def(
          "acceleration", [](const D& d, const V2& eta, const V2& torque) { return d.acceleration(eta, torque); },
          py::arg("body_velocity"), py::arg("wheel_torque"),
           "[v_dot, omega_dot] for body velocity [v, omega] and net wheel torque [tau_R, tau_L].")
      .def_property_readonly("robot", &D::params, "The RobotParams it was built for.")
      .def_property_readonly("friction", &D::friction, "The WheelFriction it was built with.")
      .def("mass_matrix", &D::mass_matrix, "M_bar = S^T M S (diagonal: M_v, M_omega).")
      .def("mass_matrix_inverse", &D::mass_matrix_inverse, "The inverse of the reduced mass matrix M-bar.")
      .def("coriolis_factor", &D::coriolis_factor, "N: the velocity term is omega N eta.")
      .def("input_matrix", &D::input_matrix, "B_bar = S^T B.")
      .def("friction_matrix", &D::friction_matrix, "F_bar.");
}

void bind_plant(py::module_& m) {
  using Dist = TorqueDisturbance<S>;
  py::class_<Dist>(m, "TorqueDisturbance",
                   "Bounded additive torque per wheel: bias + amplitude sin(2 pi f t + phase), [right, left].")
      .def(py::init([](const V2& bias, const V2& amplitude, S frequency, const V2& phase) {
             Dist d{bias, amplitude, frequency, phase};
             check(d.validate());
             return d;
           }),
           py::arg_v("bias", V2::Zero().eval(), "[0.0, 0.0]"), py::arg_v("amplitude", V2::Zero().eval(), "[0.0, 0.0]"), py::arg("frequency") = 0.0,
           py::arg_v("phase", V2::Zero().eval(), "[0.0, 0.0]"))
      .def_readwrite("bias", &Dist::bias, "[N m] right, left")
      .def_readwrite("amplitude", &Dist::amplitude, "[N m]")
      .def_readwrite("frequency", &Dist::frequency, "f [Hz]")
      .def_readwrite("phase", &Dist::phase, "[rad]")
      .def_readwrite("noise", &Dist::noise, "sigma [N m] of Gaussian torque noise per wheel, a sample per control period")
      .def_readwrite("noise_seed", &Dist::noise_seed, "seed of the torque noise")
      .def_readwrite("step_time", &Dist::step_time, "[s] start of the torque step")
      .def_readwrite("step_duration", &Dist::step_duration, "[s] length of the torque step (0: none)")
      .def_readwrite("step_torque", &Dist::step_torque, "[N m] torque of the step per wheel")
      .def(
          "at", [](const Dist& d, S t) { return d.at(t); }, py::arg("t"),
          "Bias, sinusoid and step [tau_R, tau_L] at time t [N m] (the noise is per period: noise_at).")
      .def(
          "noise_at", [](const Dist& d, std::uint64_t k) { return d.noise_at(k); }, py::arg("period"),
          "The torque noise held over control period k [N m].")
      .def("validate", [](const Dist& d) { check(d.validate()); }, kValidateDoc);

  using Act = ActuatorParams<S>;
  py::class_<Act>(m, "ActuatorParams",
                  "The motors between commanded and applied torque: a first-order lag and a DC motor's torque-speed "
                  "limit (both off by default).")
      .def(py::init([](S time_constant, S stall_torque, S no_load_speed) {
             Act a{time_constant, stall_torque, no_load_speed};
             check(a.validate());
             return a;
           }),
           py::arg("time_constant") = 0.0, py::arg_v("stall_torque", Act{}.stall_torque, "inf"),
           py::arg_v("no_load_speed", Act{}.no_load_speed, "inf"))
      .def_readwrite("time_constant", &Act::time_constant, "T_a [s] of the lag (0: none)")
      .def_readwrite("stall_torque", &Act::stall_torque, "tau_stall [N m] (inf: no limit)")
      .def_readwrite("no_load_speed", &Act::no_load_speed, "wheel speed [rad/s] at which the driving torque is 0")
      .def("limit", &Act::limit, py::arg("torque"), py::arg("wheel_speed"),
           "The torque a motor turning at wheel_speed delivers when asked for torque [N m].")
      .def("active", &Act::active, "True when the lag or the torque-speed limit is on.")
      .def("validate", [](const Act& a) { check(a.validate()); }, kValidateDoc);

  using PP = PlantParams<S>;
  py::class_<PP>(m, "PlantParams", "Everything that defines the simulated robot.")
      .def(py::init([](const RobotParams<S>& robot, const WheelFriction<S>& friction, const Dist& disturbance,
                       const Act& actuator) {
             PP p{robot, friction, disturbance, actuator};
             check(p.validate());
             return p;
           }),
           py::arg_v("robot", RobotParams<S>{}, "RobotParams()"), py::arg_v("friction", WheelFriction<S>{}, "WheelFriction()"),
           py::arg_v("disturbance", Dist{}, "TorqueDisturbance()"), py::arg_v("actuator", Act{}, "ActuatorParams()"))
      .def_readwrite("robot", &PP::robot, "the physical RobotParams")
      .def_readwrite("friction", &PP::friction, "WheelFriction on the wheels")
      .def_readwrite("disturbance", &PP::disturbance, "TorqueDisturbance on the wheels")
      .def_readwrite("actuator", &PP::actuator, "the motors: ActuatorParams")
      .def("validate", [](const PP& p) { check(p.validate()); }, kValidateDoc);

  using P = Plant<S>;
  py::class_<P>(m, "Plant",
                "The simulated robot: reduced dynamics, friction and disturbance, fixed-step RK4. State [x, y, theta, "
                "v, omega].")
      .def(py::init<const PP&>(), py::arg_v("params", PP{}, "PlantParams()"))
      .def(
          "derivative", [](const P& p, S t, const V5& state, const V2& torque) { return p.derivative(t, state, torque); },
          py::arg("t"), py::arg("state"), py::arg("motor_torque"),
           "s_dot = [v cos theta, v sin theta, omega, v_dot, omega_dot] with the disturbance at time t.")
      .def(
          "step",
          [](const P& p, const V5& state, const V2& torque, S t, S dt, int substeps) {
            V5 next = state;
            const Status s = p.step(next, torque, t, dt, substeps);
            return py::make_tuple(next, s);
          },
          py::arg("state"), py::arg("motor_torque"), py::arg("t"), py::arg("dt"), py::arg("substeps") = 10,
          "Advance over [t, t + dt] with the torque held: returns (new_state, Status). On a fault the state is "
          "returned unchanged.")
      .def(
          "step_actuated",
          [](const P& p, const V5& state, const V2& lagged_torque, const V2& command, S t, S dt, int substeps) {
            V5 next = state;
            ActuatorState<S> a{lagged_torque};
            PlantStepInfo<S> info;
            const Status s = p.step(next, a, command, t, dt, substeps, &info);
            py::dict d;
            d["state"] = next;
            d["lagged_torque"] = a.torque;
            d["applied_torque"] = info.applied_torque;
            d["wheel_angle_change"] = info.wheel_angle_change;
            d["status"] = s;
            return d;
          },
          py::arg("state"), py::arg("lagged_torque"), py::arg("command"), py::arg("t"), py::arg("dt"),
          py::arg("substeps") = 10,
          "One period with the motors' lag state carried (ActuatorParams) and the torque noise of period "
          "round(t / dt): a dict of state, lagged_torque (at t + dt), applied_torque (at t), wheel_angle_change "
          "[rad] and status.")
      .def_property_readonly("params", &P::params, "The PlantParams it was built with.")
      .def_property_readonly("dynamics", &P::dynamics, py::return_value_policy::reference_internal,
                             "The ReducedDynamics it integrates.");
}

}  // namespace

void bind_model(py::module_& m) {
  bind_status(m);
  bind_kinematics(m);
  bind_robot(m);
  bind_dynamics(m);
  bind_plant(m);
}

}  // namespace backstep::python
