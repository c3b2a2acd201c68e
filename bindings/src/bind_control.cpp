// Trajectories, Kanayama's controller, the wheel PD loop, the gain tuner,
// the Controller interface and the metrics.
#include <cmath>
#include <memory>

#include "backstep/controller.hpp"
#include "backstep/gain_tuner.hpp"
#include "backstep/kanayama.hpp"
#include "backstep/metrics.hpp"
#include "backstep/trajectory.hpp"
#include "backstep/wheel_pd.hpp"
#include "common.hpp"

namespace backstep::python {
namespace {

using S = double;
using V2 = Vec2<S>;
using V3 = Vec3<S>;
using V5 = Vec5<S>;

/// What a step returns to Python: the core's output and its status together.
template <class Out>
struct StepResult {
  Out out;
  Status status = Status::ok;
};

void bind_trajectories(py::module_& m) {
  using RS = ReferenceSample<S>;
  py::class_<RS>(m, "ReferenceSample", "One sample of a reference: pose q_r, v_r, omega_r and their rates.")
      .def(py::init([](const V3& pose, S v, S omega, S v_dot, S omega_dot, bool at_rest) {
             return RS{pose, v, omega, v_dot, omega_dot, at_rest};
           }),
           py::arg_v("pose", V3::Zero().eval(), "[0.0, 0.0, 0.0]"), py::arg("v") = 0.0, py::arg("omega") = 0.0, py::arg("v_dot") = 0.0,
           py::arg("omega_dot") = 0.0, py::arg("at_rest") = false)
      .def_readwrite("pose", &RS::pose, "q_r = [x_r, y_r, theta_r] [m, m, rad]")
      .def_readwrite("v", &RS::v, "v_r [m/s]")
      .def_readwrite("omega", &RS::omega, "omega_r [rad/s]")
      .def_readwrite("v_dot", &RS::v_dot, "dv_r/dt [m/s^2]")
      .def_readwrite("omega_dot", &RS::omega_dot, "domega_r/dt [rad/s^2]")
      .def_readwrite("at_rest", &RS::at_rest,
                     "the reference holds this pose (end of a path, a stop): the posture law runs")
      .def(
          "to_dict",
          [](const RS& r) {
            py::dict d;
            d["pose"] = r.pose;
            d["v"] = r.v;
            d["omega"] = r.omega;
            d["v_dot"] = r.v_dot;
            d["omega_dot"] = r.omega_dot;
            d["at_rest"] = r.at_rest;
            return d;
          },
          "{'pose': array, 'v': ..., 'omega': ..., 'v_dot': ..., 'omega_dot': ..., 'at_rest': ...}")
      .def("__repr__", [](const RS& r) {
        return "ReferenceSample(pose=[" + repr_number(r.pose[0]) + ", " + repr_number(r.pose[1]) + ", " +
               repr_number(r.pose[2]) + "], v=" + repr_number(r.v) + ", omega=" + repr_number(r.omega) +
               ", v_dot=" + repr_number(r.v_dot) + ", omega_dot=" + repr_number(r.omega_dot) +
               (r.at_rest ? ", at_rest=True)" : ")");
      });

  py::class_<Trajectory<S>>(m, "Trajectory", "A reference trajectory: sample(t) -> ReferenceSample.")
      .def("sample", &Trajectory<S>::sample, py::arg("t"), "The reference at time t [s].");

  py::class_<LinearTrajectory<S>, Trajectory<S>>(m, "LinearTrajectory",
                                                 "Straight line at constant speed (negative: backwards, facing heading).")
      .def(py::init<V2, S, S>(), py::arg_v("start", V2::Zero().eval(), "[0.0, 0.0]"), py::arg("heading") = S(EIGEN_PI / 4),
           py::arg("speed") = 0.5);
  py::class_<SinusoidalTrajectory<S>, Trajectory<S>>(m, "SinusoidalTrajectory",
                                                     "x_r = x0 + u t, y_r = y0 + A sin(w t).")
      .def(py::init<S, S, S, V2>(), py::arg("forward_speed") = 0.5, py::arg("amplitude") = 1.0,
           py::arg("angular_frequency") = 0.5, py::arg_v("start", V2::Zero().eval(), "[0.0, 0.0]"));
  py::class_<CircularTrajectory<S>, Trajectory<S>>(m, "CircularTrajectory",
                                                   "Circle about a centre at constant speed (direction +1: CCW; "
                                                   "negative speed: driven backwards).")
      .def(py::init<V2, S, S, S, int>(), py::arg_v("centre", V2::Zero().eval(), "[0.0, 0.0]"), py::arg("radius") = 1.5,
           py::arg("speed") = 0.5, py::arg("start_angle") = S(-EIGEN_PI / 2), py::arg("direction") = 1);

  using WT = WaypointTrajectory<S>;
  using Points = Eigen::Matrix<S, Eigen::Dynamic, 3, Eigen::RowMajor>;
  const auto to_waypoints = [](const Points& p) {
    std::vector<Waypoint<S>> w;
    w.reserve(std::size_t(p.rows()));
    for (Eigen::Index i = 0; i < p.rows(); ++i) w.push_back({p(i, 0), p(i, 1), p(i, 2)});
    return w;
  };
  const auto to_points = [](const std::vector<Waypoint<S>>& w) {
    Points p(Eigen::Index(w.size()), 3);
    for (std::size_t i = 0; i < w.size(); ++i) p.row(Eigen::Index(i)) << w[i].t, w[i].x, w[i].y;
    return p;
  };
  py::class_<WT, Trajectory<S>> wt(m, "WaypointTrajectory",
                                   "Through timed waypoints [t, x, y]: piecewise linear (heading jumps at corners) "
                                   "or a C1 cubic Hermite spline.");
  bind_enum<WT::Interpolation>(wt, "Interpolation", false, "How waypoints are joined.",
                               {{"linear", WT::Interpolation::linear}, {"cubic", WT::Interpolation::cubic}});
  bind_enum<Motion>(m, "Motion", false,
                    "Which way the robot faces along waypoints: forward, reverse, or autodetect (backwards between "
                    "cusps; trajectory.motion: auto).",
                    {{"forward", Motion::forward}, {"reverse", Motion::reverse}, {"autodetect", Motion::autodetect}});
  wt.def(py::init([to_waypoints](const Points& points, WT::Interpolation interpolation, Motion motion) {
           return std::make_unique<WT>(to_waypoints(points), interpolation, motion);
         }),
         py::arg("points"), py::arg_v("interpolation", WT::Interpolation::cubic, "WaypointTrajectory.Interpolation.cubic"),
         py::arg_v("motion", Motion::forward, "Motion.forward"),
         "points: an N x 3 array of [t, x, y] rows, t strictly increasing.")
      .def_property_readonly("motion", &WT::motion, "Motion: which way the robot faces")
      .def("reversed", &WT::reversed, py::arg("segment"), "Whether segment i (waypoint i to i + 1) is driven backwards.")
      .def_static(
          "polygon",
          [](const Eigen::Matrix<S, Eigen::Dynamic, 2, Eigen::RowMajor>& corners, S speed, bool closed) {
            std::vector<V2, Eigen::aligned_allocator<V2>> c;
            for (Eigen::Index i = 0; i < corners.rows(); ++i) c.emplace_back(corners(i, 0), corners(i, 1));
            return std::make_unique<WT>(polygon_waypoints<S>(c, speed, closed), WT::Interpolation::linear);
          },
          py::arg("corners"), py::arg("speed") = 0.5, py::arg("closed") = true,
          "The paper's rectangle (any polygon): corners visited in order at constant speed from t = 0.")
      .def_property_readonly("start_time", &WT::start_time, "The first waypoint's time [s].")
      .def_property_readonly("end_time", &WT::end_time, "The last waypoint's time [s].")
      .def_property_readonly(
          "points", [to_points](const WT& w) { return to_points(w.waypoints()); }, "The N x 3 [t, x, y] rows.");
  m.def(
      "polygon_waypoints",
      [to_points](const Eigen::Matrix<S, Eigen::Dynamic, 2, Eigen::RowMajor>& corners, S speed, bool closed) {
        std::vector<V2, Eigen::aligned_allocator<V2>> c;
        for (Eigen::Index i = 0; i < corners.rows(); ++i) c.emplace_back(corners(i, 0), corners(i, 1));
        return to_points(polygon_waypoints<S>(c, speed, closed));
      },
      py::arg("corners"), py::arg("speed") = 0.5, py::arg("closed") = true,
      "Timed waypoints [t, x, y] visiting the corners at constant speed.");
}

void bind_kanayama(py::module_& m) {
  using G = KanayamaGains<S>;
  const G dg{};
  py::class_<G>(m, "KanayamaGains", "Kanayama's gains K_x [1/s], K_y [1/m^2], K_theta [1/m].")
      .def(py::init([](S k_x, S k_y, S k_theta) {
             G g{k_x, k_y, k_theta};
             check(g.validate());
             return g;
           }),
           py::arg("k_x") = dg.k_x, py::arg("k_y") = dg.k_y, py::arg("k_theta") = dg.k_theta)
      .def_readwrite("k_x", &G::k_x, "K_x [1/s]")
      .def_readwrite("k_y", &G::k_y, "K_y [1/m^2]")
      .def_readwrite("k_theta", &G::k_theta, "K_theta [1/m]")
      .def("vector", &G::vector, "[K_x, K_y, K_theta]")
      .def_static("from_vector", &G::from_vector, py::arg("k"), "The gains from [K_x, K_y, K_theta].")
      .def("validate", [](const G& g) { check(g.validate()); }, kValidateDoc)
      .def("__repr__", [](const G& g) {
        return "KanayamaGains(k_x=" + repr_number(g.k_x) + ", k_y=" + repr_number(g.k_y) +
               ", k_theta=" + repr_number(g.k_theta) + ")";
      });

  using L = VelocityLimits<S>;
  const L dl{};
  py::class_<L>(m, "VelocityLimits", "Limits on the commanded body velocity (math.inf disables one).")
      .def(py::init([](S v_max, S omega_max, S accel_max, S alpha_max, S jerk_max, S angular_jerk_max) {
             L l{v_max, omega_max, accel_max, alpha_max, jerk_max, angular_jerk_max};
             check(l.validate());
             return l;
           }),
           py::arg("v_max") = dl.v_max, py::arg("omega_max") = dl.omega_max, py::arg("accel_max") = dl.accel_max,
           py::arg("alpha_max") = dl.alpha_max, py::arg("jerk_max") = dl.jerk_max,
           py::arg("angular_jerk_max") = dl.angular_jerk_max)
      .def_readwrite("v_max", &L::v_max, "|v_c| [m/s]")
      .def_readwrite("omega_max", &L::omega_max, "|omega_c| [rad/s]")
      .def_readwrite("accel_max", &L::accel_max, "|dv_c/dt| [m/s^2]")
      .def_readwrite("alpha_max", &L::alpha_max, "|domega_c/dt| [rad/s^2]")
      .def_readwrite("jerk_max", &L::jerk_max, "|d2v_c/dt2| [m/s^3] (math.inf: none)")
      .def_readwrite("angular_jerk_max", &L::angular_jerk_max, "|d2omega_c/dt2| [rad/s^3] (math.inf: none)")
      .def("validate", [](const L& l) { check(l.validate()); }, kValidateDoc);

  using PG = PostureGains<S>;
  const PG dpg{};
  py::class_<PG>(m, "PostureGains",
                 "The posture law while the reference is at rest (Aicardi et al. 1995; controller.posture).")
      .def(py::init([](S k_rho, S k_alpha, S k_psi, S position_tolerance, S heading_tolerance) {
             PG g{k_rho, k_alpha, k_psi, position_tolerance, heading_tolerance};
             check(g.validate());
             return g;
           }),
           py::arg("k_rho") = dpg.k_rho, py::arg("k_alpha") = dpg.k_alpha, py::arg("k_psi") = dpg.k_psi,
           py::arg("position_tolerance") = dpg.position_tolerance, py::arg("heading_tolerance") = dpg.heading_tolerance)
      .def_readwrite("k_rho", &PG::k_rho, "[1/s]: v_c = k_rho rho cos alpha")
      .def_readwrite("k_alpha", &PG::k_alpha, "[1/s]")
      .def_readwrite("k_psi", &PG::k_psi, "h [-], weight of the approach direction psi")
      .def_readwrite("position_tolerance", &PG::position_tolerance, "[m]")
      .def_readwrite("heading_tolerance", &PG::heading_tolerance, "[rad]")
      .def("validate", [](const PG& g) { check(g.validate()); }, kValidateDoc);
  m.def("posture_law", &posture_law<S>, py::arg("error"), py::arg("direction"), py::arg("gains"),
        "The posture law: [v_c, omega_c] towards the pose e_p describes (direction +1 forwards, -1 backwards).");

  m.def("kanayama_law", &kanayama_law<S>, py::arg("error"), py::arg("v_r"), py::arg("omega_r"), py::arg("gains"),
        "Kanayama's law without limits: [v_c, omega_c].");
  m.def("kanayama_lyapunov", &kanayama_lyapunov<S>, py::arg("error"), py::arg("k_y"),
        "V = (e_x^2 + e_y^2)/2 + (1 - cos e_theta)/K_y.");

  using KS = StepResult<KanayamaOutput<S>>;
  py::class_<KS>(m, "KanayamaOutput", "One step of KanayamaController.")
      .def_property_readonly("error", [](const KS& s) { return s.out.error; }, "e_p = [e_x, e_y, e_theta]")
      .def_property_readonly("command", [](const KS& s) { return s.out.command; }, "[v_c, omega_c] after limits")
      .def_property_readonly("unlimited", [](const KS& s) { return s.out.unlimited; }, "[v_c, omega_c] before limits")
      .def_property_readonly("command_rate", [](const KS& s) { return s.out.command_rate; }, "[dv_c/dt, domega_c/dt]")
      .def_readonly("status", &KS::status, "Status of the step (bit flags; is_fault(status) for the safe fallback)");

  using K = KanayamaController<S>;
  py::class_<K>(m, "KanayamaController", "Kanayama's back-stepping kinematic controller with velocity limits.")
      .def(py::init<const L&, const PG&>(), py::arg_v("limits", L{}, "VelocityLimits()"),
           py::arg_v("posture", PG{}, "PostureGains()"))
      .def(
          "reset", [](K& k, const V2& last) { k.reset(last); }, py::arg_v("last_command", V2::Zero().eval(), "[0.0, 0.0]"),
           "Start the rate limiter from a known command (e.g. the measured velocity).")
      .def(
          "step",
          [](K& k, const ReferenceSample<S>& ref, const V3& pose, const G& gains, S dt) {
            KS r;
            r.status = k.step(ref, pose, gains, dt, r.out);
            return r;
          },
          py::arg("ref"), py::arg("pose"), py::arg("gains"), py::arg("dt"), "One control period.")
      .def_property_readonly("limits", &K::limits, "The VelocityLimits it was built with.")
      .def_property_readonly("last_command", &K::last_command, "The last command [v_c, omega_c], from which the acceleration limit works.");
}

void bind_wheel_pd(py::module_& m) {
  using P = WheelPdParams<S>;
  const P dp{};
  py::class_<P>(m, "WheelPdParams",
                "The wheel-speed loop: tau = K_P e_c + K_D de_c/dt (+ K_I int e_c dt, conditional anti-windup), saturated.")
      .def(py::init([](const V2& kp, const V2& kd, S derivative_filter, S torque_max, bool curvature_keeping,
                       const V2& ki) {
             P p{kp, kd, derivative_filter, torque_max, curvature_keeping, ki};
             check(p.validate());
             return p;
           }),
           py::arg_v("kp", dp.kp, describe_vector(dp.kp)), py::arg_v("kd", dp.kd, describe_vector(dp.kd)), py::arg("derivative_filter") = dp.derivative_filter,
           py::arg("torque_max") = dp.torque_max, py::arg("curvature_keeping") = dp.curvature_keeping,
           py::arg_v("ki", dp.ki, describe_vector(dp.ki)))
      .def_readwrite("kp", &P::kp, "K_P [N m s/rad], right, left")
      .def_readwrite("kd", &P::kd, "K_D [N m s^2/rad], right, left")
      .def_readwrite("ki", &P::ki, "K_I [N m/rad], right, left (0: the PD loop)")
      .def_readwrite("derivative_filter", &P::derivative_filter, "T_f [s]")
      .def_readwrite("torque_max", &P::torque_max, "per-wheel |tau| limit [N m]")
      .def_readwrite("curvature_keeping", &P::curvature_keeping, "scale both torques together when one saturates")
      .def("validate", [](const P& p) { check(p.validate()); }, kValidateDoc);

  using WS = StepResult<WheelPdOutput<S>>;
  py::class_<WS>(m, "WheelPdOutput", "One step of WheelPd.")
      .def_property_readonly("torque", [](const WS& s) { return s.out.torque; }, "[tau_R, tau_L] [N m]")
      .def_property_readonly("error", [](const WS& s) { return s.out.error; }, "e_c [rad/s]")
      .def_property_readonly("error_rate", [](const WS& s) { return s.out.error_rate; }, "filtered de_c/dt")
      .def_readonly("status", &WS::status, "Status of the step (bit flags; is_fault(status) for the safe fallback)");

  py::class_<WheelPd<S>>(m, "WheelPd", "The PD wheel-velocity loop in wheel space.")
      .def(py::init<const P&>(), py::arg_v("params", P{}, "WheelPdParams()"))
      .def("reset", &WheelPd<S>::reset, "Forget the derivative history (the next step's de_c/dt is zero).")
      .def(
          "step",
          [](WheelPd<S>& pd, const V2& command, const V2& speed, S dt) {
            WS r;
            r.status = pd.step(command, speed, dt, r.out);
            return r;
          },
          py::arg("wheel_speed_command"), py::arg("wheel_speed"), py::arg("dt"),
          "One period: the torques for the wheel-speed command and the measured wheel speeds [rad/s].")
      .def_property_readonly("params", &WheelPd<S>::params, "The WheelPdParams it was built with.");

  m.def(
      "saturate_torque",
      [](const V2& tau, S limit, bool keep_ratio) {
        bool saturated = false;
        const V2 out = saturate_torque(tau, limit, keep_ratio, &saturated);
        return py::make_tuple(out, saturated);
      },
      py::arg("torque"), py::arg("limit"), py::arg("keep_ratio") = true,
      "Saturate a torque pair at +-limit: (torque, saturated).");
}

void bind_gain_tuner(py::module_& m) {
  bind_enum<GradientForm>(m, "GradientForm", false, "Which gradient the gain tuner follows.",
                          {{"paper", GradientForm::paper}, {"full", GradientForm::full}});
  bind_enum<LimitedCommandSensitivity>(m, "LimitedCommandSensitivity", false,
                                       "dv_c/dgains of a command a limit clipped: zero or the secant's share.",
                                       {{"zero", LimitedCommandSensitivity::zero},
                                        {"secant", LimitedCommandSensitivity::secant}});
  bind_enum<StepNormalisation>(m, "StepNormalisation", false,
                               "How the gain tuner scales its step: none (the paper's) or cost.",
                               {{"none", StepNormalisation::none}, {"cost", StepNormalisation::cost}});
  using P = GainTunerParams<S>;
  py::class_<P>(m, "GainTunerParams", "Online gradient-descent tuning of Kanayama's gains (controller.adaptive).")
      .def(py::init<>())
      .def_readwrite("cost_weights", &P::cost_weights, "[gamma_x, gamma_y, gamma_theta]")
      .def_readwrite("learning_rate", &P::learning_rate, "eta per gain [k_x, k_y, k_theta]")
      .def_readwrite("adapt", &P::adapt, "which gains adapt [k_x, k_y, k_theta] (bool)")
      .def_readwrite("k_min", &P::k_min, "lower bounds of the projection (> 0)")
      .def_readwrite("k_max", &P::k_max, "upper bounds of the projection")
      .def_readwrite("gradient", &P::gradient, "GradientForm: paper or full (with the dT_e/dtheta term; the default)")
      .def_readwrite("limited_command", &P::limited_command, "LimitedCommandSensitivity of a clipped command")
      .def_readwrite("gradient_scale", &P::gradient_scale, "g0: gradients much larger are scaled towards a step of eta g0; 0 = off")
      .def_readwrite("normalisation", &P::normalisation, "StepNormalisation of the gradient step")
      .def_readwrite("normalisation_scale", &P::normalisation_scale, "eps [m] of the cost normalisation")
      .def_readwrite("leakage", &P::leakage, "sigma [1/s]")
      .def_readwrite("min_damping", &P::min_damping, "zeta_min")
      .def_readwrite("dead_zone", &P::dead_zone, "[delta_pos m, delta_theta rad] of the dead zone against noise (0: off)")
      .def("validate", [](const P& p) { check(p.validate()); }, kValidateDoc);

  using T = GainTuner<S>;
  py::class_<T>(m, "GainTuner", "Gradient descent on J = e^T Gamma e / 2 over [K_x, K_y, K_theta], projected.")
      .def(py::init<const P&, const KanayamaGains<S>&>(), py::arg_v("params", P{}, "GainTunerParams()"),
           py::arg_v("initial", KanayamaGains<S>{}, "KanayamaGains()"))
      .def("reset", [](T& t, const KanayamaGains<S>& g) { t.reset(g); }, py::arg("initial"),
           "Back to the given gains, the gradient zero.")
      .def(
          "step",
          [](T& t, const V3& e, const Mat32<S>& G, const Mat23<S>& D, S dt) { return t.step(e, G, D, dt); },
          py::arg("error"), py::arg("sensitivity"), py::arg("command_gain_sensitivity"), py::arg("dt"),
          "One adaptation step; returns the Status.")
      .def_property_readonly("gains", &T::gains, "The current KanayamaGains.")
      .def_property_readonly("gain_vector", &T::gain_vector, "The current gains as [K_x, K_y, K_theta].")
      .def_property_readonly("last_gradient", &T::last_gradient, "dJ/d(gains) of the last valid step (before normalisation).")
      .def_property_readonly("params", &T::params, "The GainTunerParams it was built with.");

  m.def("kinematic_sensitivity", [](S period) { return kinematic_sensitivity<S>(period); }, py::arg("period"),
        "G = T_e dq/dv_c under perfect velocity tracking over one period (3x2).");
  m.def("command_gain_sensitivity", &command_gain_sensitivity<S>, py::arg("error"), py::arg("v_r"),
        "dv_c/dalpha of Kanayama's law (2x3).");
  m.def("cost_gradient", &cost_gradient<S>, py::arg("error"), py::arg("sensitivity"),
        py::arg("command_gain_sensitivity"), py::arg("cost_weights"), py::arg_v("form", GradientForm::full, "GradientForm.full"),
        "dJ/dalpha.");
}

void bind_controllers(py::module_& m) {
  using PL = PhysicalLimits<S>;
  py::class_<PL>(m, "PhysicalLimits",
                 "controller.limits.physical: clip the summed torque and dv_c/dt to the traction and tipping limits "
                 "of `robot` (its com_height, caster_offset, friction_coefficient).")
      .def(py::init([](bool enabled, const RobotParams<S>& robot) { return PL{enabled, robot}; }),
           py::arg("enabled") = false, py::arg_v("robot", RobotParams<S>{}, "RobotParams()"))
      .def_readwrite("enabled", &PL::enabled, "whether the limits apply (off by default)")
      .def_readwrite("robot", &PL::robot, "the nominal robot the limits are computed for")
      .def("validate", [](const PL& p) { check(p.validate()); }, kValidateDoc);
  using TL = TractionLimits<S>;
  py::class_<TorqueSumRange<S>>(m, "TorqueSumRange", "An interval [lo, hi] of tau_R + tau_L [N m].")
      .def_readonly("lo", &TorqueSumRange<S>::lo, "the lowest tau_R + tau_L [N m]")
      .def_readonly("hi", &TorqueSumRange<S>::hi, "the highest tau_R + tau_L [N m]")
      .def("__repr__", [](const TorqueSumRange<S>& r) {
        return "TorqueSumRange(lo=" + repr_number(r.lo) + ", hi=" + repr_number(r.hi) + ")";
      });
  py::class_<TL>(m, "TractionLimits",
                 "The summed wheel torque that keeps the caster and the wheels on the floor and the wheels from "
                 "slipping (traction_limits.hpp). Raises ValueError for a robot that cannot stand on its supports.")
      .def(py::init<const RobotParams<S>&>(), py::arg("robot"))
      .def("range", &TL::range, py::arg("omega") = 0.0, "The admissible tau_R + tau_L at turn rate omega.")
      .def(
          "forces",
          [](const TL& t, S torque_sum, S omega, S v_dot) {
            const SupportForces<S> f = t.forces(torque_sum, omega, v_dot);
            py::dict d;
            d["caster_normal"] = f.caster_normal;
            d["wheel_normal"] = f.wheel_normal;
            d["traction"] = f.traction;
            return d;
          },
          py::arg("torque_sum"), py::arg("omega"), py::arg("v_dot"),
          "Support forces [N] (caster_normal, wheel_normal, traction) for the summed torque, omega and dv/dt.")
      .def("forward_acceleration", &TL::forward_acceleration, py::arg("torque_sum"), py::arg("omega") = 0.0,
           "dv/dt of the nominal dynamics for the summed torque at omega.");

  using BP = BacksteppingParams<S>;
  py::class_<BP>(m, "BacksteppingParams", "Gains, limits, wheel PD and nominal geometry of a back-stepping controller.")
      .def(py::init([](const KanayamaGains<S>& gains, const VelocityLimits<S>& limits, const WheelPdParams<S>& pd,
                       const WheelGeometry<S>& geometry, const PL& physical, const PostureGains<S>& posture) {
             BP p{gains, limits, pd, geometry, physical, posture};
             check(p.validate());
             return p;
           }),
           py::arg_v("gains", KanayamaGains<S>{}, "KanayamaGains()"), py::arg_v("limits", VelocityLimits<S>{}, "VelocityLimits()"),
           py::arg_v("wheel_pd", WheelPdParams<S>{}, "WheelPdParams()"), py::arg_v("geometry", WheelGeometry<S>{}, "WheelGeometry()"),
           py::arg_v("physical", PL{}, "PhysicalLimits()"), py::arg_v("posture", PostureGains<S>{}, "PostureGains()"))
      .def_readwrite("gains", &BP::gains, "KanayamaGains")
      .def_readwrite("limits", &BP::limits, "VelocityLimits of the command")
      .def_readwrite("wheel_pd", &BP::wheel_pd, "WheelPdParams of the wheel-velocity loop")
      .def_readwrite("geometry", &BP::geometry, "the controller's nominal WheelGeometry (R, L) for inverse kinematics")
      .def_readwrite("physical", &BP::physical, "PhysicalLimits: the traction and tipping limits, when enabled")
      .def_readwrite("posture", &BP::posture, "PostureGains: the law while the reference is at rest")
      .def("validate", [](const BP& p) { check(p.validate()); }, kValidateDoc);

  using CS = StepResult<ControlOutput<S>>;
  py::class_<CS>(m, "ControlOutput", "What a controller reports each period, and its status.")
      .def_property_readonly("torque", [](const CS& s) { return s.out.torque; }, "[tau_R, tau_L] [N m]")
      .def_property_readonly("command", [](const CS& s) { return s.out.command; }, "[v_c, omega_c]")
      .def_property_readonly("error", [](const CS& s) { return s.out.error; }, "[e_x, e_y, e_theta]")
      .def_property_readonly("gains", [](const CS& s) { return s.out.gains; }, "[K_x, K_y, K_theta] used")
      .def_property_readonly("velocity_error", [](const CS& s) { return s.out.velocity_error; },
                             "[v_c - v, omega_c - omega]")
      .def_readonly("status", &CS::status, "Status of the step (bit flags; is_fault(status) for the safe fallback)")
      .def("__repr__", [](const CS& s) {
        return "ControlOutput(torque=[" + repr_number(s.out.torque[0]) + ", " + repr_number(s.out.torque[1]) +
               "], status=" + std::to_string(unsigned(s.status)) + ")";
      });

  using C = Controller<S>;
  py::class_<C>(m, "Controller",
                "The one controller interface: step(ref, measured_state, dt) -> ControlOutput. Build one with "
                "make_controller(scenario, type).")
      .def(
          "step",
          [](C& c, const ReferenceSample<S>& ref, const V5& measured, S dt) {
            CS r;
            r.status = c.step(ref, measured, dt, r.out);
            return r;
          },
          py::arg("ref"), py::arg("measured_state"), py::arg("dt"),
          "One control period: the reference sample, the measured [x, y, theta, v, omega] and dt [s] in.")
      .def("reset", &C::reset, py::arg("measured_state"), "Back to the configured initial condition.")
      .def_property_readonly("name", [](const C& c) { return std::string(c.name()); }, "The controller type (\"fixed\", \"adaptive-exact\", ...).")
      .def("__repr__", [](const C& c) { return std::string("<Controller '") + c.name() + "'>"; });

  py::class_<FixedGainController<S>, C>(m, "FixedGainController", "Back-stepping with constant gains (\"fixed\").")
      .def(py::init<const BP&>(), py::arg_v("params", BP{}, "BacksteppingParams()"));
}

void bind_metrics(py::module_& m) {
  py::class_<Metrics> mc(m, "Metrics", "The metrics of one run (docs/theory.md section 12); NaN reach time: never settled.");
  mc.def(py::init<>());
#define BACKSTEP_METRIC(field, doc) mc.def_readonly(#field, &Metrics::field, doc)
  BACKSTEP_METRIC(duration, "[s]");
  BACKSTEP_METRIC(position_iae, "[m s]");
  BACKSTEP_METRIC(position_ise, "[m^2 s]");
  BACKSTEP_METRIC(position_rms, "[m]");
  BACKSTEP_METRIC(position_max, "[m]");
  BACKSTEP_METRIC(position_steady_rms, "RMS over the last 20 % [m]");
  BACKSTEP_METRIC(position_steady_max, "max over the last 20 % [m]");
  BACKSTEP_METRIC(heading_iae, "[rad s]");
  BACKSTEP_METRIC(heading_ise, "[rad^2 s]");
  BACKSTEP_METRIC(heading_rms, "[rad]");
  BACKSTEP_METRIC(heading_max, "[rad]");
  BACKSTEP_METRIC(heading_steady_rms, "[rad]");
  BACKSTEP_METRIC(reach_time, "[s], NaN if never");
  BACKSTEP_METRIC(reach_threshold, "[m]");
  BACKSTEP_METRIC(angular_accel_integral, "int omega_dot^2 dt [rad^2/s^3]");
  BACKSTEP_METRIC(linear_accel_integral, "int v_dot^2 dt [m^2/s^3]");
  BACKSTEP_METRIC(omega_command_variation, "sum |delta omega_c| [rad/s]");
  BACKSTEP_METRIC(effort, "int (tau_R^2 + tau_L^2) dt [N^2 m^2 s]");
  BACKSTEP_METRIC(torque_max, "max |tau| [N m]");
  BACKSTEP_METRIC(saturated_fraction, "of periods with a saturated wheel");
  BACKSTEP_METRIC(samples, "control periods");
#undef BACKSTEP_METRIC

  using A = MetricsAccumulator<S>;
  py::class_<A>(m, "MetricsAccumulator", "The metrics, accumulated one control period at a time (for custom loops).")
      .def(py::init<double, double, double>(), py::arg("period"), py::arg("duration"),
           py::arg("reach_threshold") = 0.05)
      .def(
          "add",
          [](A& a, S t, const V3& error, const V2& velocity, S omega_c, const V2& torque, bool saturated) {
            a.add({t, error[0], error[1], error[2], velocity[0], velocity[1], omega_c, torque[0], torque[1], saturated});
          },
          py::arg("t"), py::arg("error"), py::arg("velocity"), py::arg("omega_c"), py::arg("torque"),
          py::arg("saturated") = false,
          "Add one period: t [s], the error [e_x, e_y, e_theta], the measured [v, omega], omega_c, the torques "
          "[tau_R, tau_L] and whether a torque saturated.")
      .def("result", &A::result, "The Metrics of the periods added so far.");
}

}  // namespace

void bind_control(py::module_& m) {
  bind_trajectories(m);
  bind_kanayama(m);
  bind_wheel_pd(m);
  bind_gain_tuner(m);
  bind_controllers(m);
  bind_metrics(m);
}

}  // namespace backstep::python
