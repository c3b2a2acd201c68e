// Floor 5: a scenario as data (what a YAML file describes) and the
// builders that turn it into a trajectory, a plant, a controller and a
// simulation. No file or YAML access here: src/ loads and validates the
// file into this struct. Building allocates; it is configure-time code.
#pragma once

#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "backstep/adaptive_controller.hpp"
#include "backstep/computed_torque.hpp"
#include "backstep/controller.hpp"
#include "backstep/direct_model.hpp"
#include "backstep/external_command.hpp"
#include "backstep/identification.hpp"
#include "backstep/latency_compensation.hpp"
#include "backstep/nmpc_settings.hpp"
#include "backstep/pose_filter.hpp"
#include "backstep/pretrained_models.hpp"
#include "backstep/pure_pursuit.hpp"
#include "backstep/sigmoid_net_text.hpp"
#include "backstep/simulation.hpp"
#include "backstep/trajectory.hpp"
#include "backstep/watchdog.hpp"

namespace backstep {

/// A list of 2-D points (the polygon's corners) in Eigen's aligned allocator.
using Vec2List = std::vector<Vec2<double>, Eigen::aligned_allocator<Vec2<double>>>;

/// The reference of a scenario: its shape and the parameters of that shape (the `trajectory.*` keys).
struct TrajectoryConfig {
  /// The trajectory's shape.
  enum class Type { linear, sinusoidal, rectangular, circular, waypoints };
  /// which shape, and so which of the fields below apply
  Type type = Type::linear;
  // linear
  Vec2<double> start = Vec2<double>::Zero();  ///< [m] start point (linear, sinusoidal)
  double heading = EIGEN_PI / 4;              ///< [rad]
  double speed = 0.5;                         ///< [m/s] (linear, rectangular, circular)
  // sinusoidal: x = x0 + u t, y = y0 + A sin(ω t)
  double forward_speed = 0.5;      ///< u [m/s]
  double amplitude = 1.0;          ///< A [m]
  double angular_frequency = 0.5;  ///< ω [rad/s]
  // rectangular (any polygon), visited in order at `speed`
  /// [m], visited in order at speed (rectangular: any polygon)
  Vec2List corners = {Vec2<double>(0, 0), Vec2<double>(4, 0), Vec2<double>(4, 3), Vec2<double>(0, 3)};
  bool closed = true;  ///< back to the first corner
  // circular
  Vec2<double> centre = Vec2<double>::Zero();  ///< [m]
  double radius = 1.5;                         ///< [m]
  double start_angle = -EIGEN_PI / 2;          ///< [rad] polar angle of the start point
  int direction = 1;                           ///< +1 counter-clockwise, −1 clockwise
  // waypoints (inline, or read from a CSV by the loader)
  /// timed points (waypoints), inline or read from trajectory.csv by the loader
  std::vector<Waypoint<double>> waypoints;
  /// how the waypoints are joined
  WaypointTrajectory<double>::Interpolation interpolation = WaypointTrajectory<double>::Interpolation::cubic;
  Motion motion = Motion::forward;  ///< waypoints: forward, reverse or autodetect (backwards between cusps)
};

/// The controller's configuration. `type` is one of controller_types().
struct ControllerConfig {
  /// one of controller_types()
  std::string type = "fixed";
  BacksteppingParams<double> backstepping;  ///< gains, limits, wheel PD (geometry from the nominal robot)
  GainTunerParams<double> adaptive;          ///< the gain tuner of the adaptive controllers
  DirectModelParams<double> direct_model;    ///< the network of adaptive-nn
  /// adaptive-nn's learning rates; its G is the plant's true one-period
  /// response, much smaller than the perfect-tracking G of adaptive-exact.
  Vec3<double> nn_learning_rate = Vec3<double>(0, 1000, 100);
  /// Start weights in SigmoidNet's text format (src/ reads them from the
  /// file named by controller.direct_model.weights). Empty: pre-train.
  std::string direct_model_weights_text;
  bool pretrain = true;                      ///< identify on the plant at construction when no weights are given
  ExcitationParams<double> excitation;       ///< the identification run
  ComputedTorqueLoop<double> computed_torque;       ///< K₄ and nominal friction of computed-torque
  NnComputedTorqueLoop<double> nn_computed_torque;  ///< network, tuning law and K_w of nn-computed-torque
  LatencyCompensation<double> latency_compensation;  ///< predict the pose over the measurement delay (any type)
  PurePursuitParams<double> pure_pursuit;           ///< the law of pure-pursuit (limits and wheel PD: backstepping's)
  NmpcSettings nmpc;                                ///< horizon, weights and solver of the Python NMPC
  PoseFilterParams<double> pose_filter;              ///< complementary filter of the measured pose (any type)
  double watchdog_timeout = std::numeric_limits<double>::infinity();  ///< [s] brake after this long without a valid measurement
};

/// The controller names the library knows, for help texts and errors.
inline const std::vector<std::string>& controller_types() {
  static const std::vector<std::string> names = {"fixed", "adaptive-exact", "adaptive-nn", "computed-torque",
                                                 "nn-computed-torque", "pure-pursuit"};
  return names;
}

/// Controllers whose kinematic command comes from outside the C++ step:
/// make_controller builds their wheel loop (ExternalCommandController), a
/// driver sets the command every period. "nmpc" is driven by the Python
/// package (backstep.simulate(..., "nmpc")); the CLI cannot run it.
inline const std::vector<std::string>& external_command_types() {
  static const std::vector<std::string> names = {"nmpc"};
  return names;
}

/// What only a physics engine has (backstep.mujoco, the `mujoco:` section).
/// Plain data: the core's planar plant ignores it.
struct MujocoConfig {
  double floor_friction = 1.0;  ///< μ, sliding friction between the wheels and the floor [-]
  double timestep = 0;          ///< the engine's step [s], a divisor of the control period; 0: ≤ 1 ms (auto)
  double payload_mass = 0;      ///< [kg] a point mass fixed to the chassis; 0 = none
  Vec3<double> payload_offset = Vec3<double>::Zero();  ///< [m] its position from A: forward, left, up

  /// The step the engine takes: `timestep`, or the longest divisor of the
  /// control period not above 1 ms.
  double engine_timestep(double control_period) const noexcept {
    return timestep > 0 ? timestep : control_period / std::ceil(control_period / 1e-3 - 1e-9);
  }

  /// The first out-of-range value, named by its key (none: ok).
  ParamError validate(double control_period) const noexcept {
    ParamError e;
    if (!(e = check_positive("mujoco.floor_friction", floor_friction)).ok()) return e;
    if (!(e = check_nonnegative("mujoco.timestep", timestep)).ok()) return e;
    if (timestep > 0) {
      const double steps = std::round(control_period / timestep);
      if (steps < 1 || std::abs(steps * timestep - control_period) > 1e-9 * control_period)
        return {"mujoco.timestep", timestep,
                "a divisor of simulation.control_period (a whole number of engine steps per control period)"};
    }
    if (!(e = check_nonnegative("mujoco.payload.mass", payload_mass)).ok()) return e;
    for (int i = 0; i < 3; ++i)
      if (!(e = check_finite("mujoco.payload.offset", payload_offset[i])).ok()) return e;
    return {};
  }
};

/// A whole scenario file: the run, the reference, the nominal and the simulated robot, the controller,
/// the sensors. The loader (src/backstep_io) fills it; a key left out keeps the default here.
struct ScenarioConfig {
  /// the scenario's name (defaults to the file's stem)
  std::string name = "scenario";
  double duration = 20;                              ///< [s]
  Vec3<double> initial_pose = Vec3<double>::Zero();  ///< [m, m, rad]
  Vec2<double> initial_velocity = Vec2<double>::Zero();  ///< [m/s, rad/s]
  double control_period = 0.01;  ///< T [s]
  int substeps = 10;             ///< RK4 steps per period
  /// the reference
  TrajectoryConfig trajectory;
  RobotParams<double> robot;  ///< the controller's nominal model
  PlantParams<double> plant;  ///< the simulated robot (its own parameters: model uncertainty)
  /// which controller and its settings
  ControllerConfig controller;
  SensorParams<double> sensors;  ///< what the controller sees (odometry_geometry: filled from `robot`)
  MujocoConfig mujoco;  ///< only for backstep.mujoco

  /// The simulation's parameters in Scalar: period, substeps, duration, initial state and sensors.
  template <class Scalar>
  SimulationParams<Scalar> simulation_params() const {
    SimulationParams<Scalar> p;
    p.control_period = Scalar(control_period);
    p.substeps = substeps;
    p.duration = Scalar(duration);
    p.initial_state << Scalar(initial_pose[0]), Scalar(initial_pose[1]), Scalar(initial_pose[2]),
        Scalar(initial_velocity[0]), Scalar(initial_velocity[1]);
    SensorParams<Scalar>& m = p.sensors;
    m.feedback = sensors.feedback;
    m.encoder_ticks_per_rev = sensors.encoder_ticks_per_rev;
    m.pose_noise = sensors.pose_noise.cast<Scalar>();
    m.velocity_noise = sensors.velocity_noise.cast<Scalar>();
    m.delay = Scalar(sensors.delay);
    m.dropout = Scalar(sensors.dropout);
    m.blackout = sensors.blackout.cast<Scalar>();
    m.seed = sensors.seed;
    m.odometry_geometry = {Scalar(robot.wheel_radius), Scalar(robot.half_track)};  // the robot's own R, L
    return p;
  }
};

namespace detail {
template <class Scalar>
Vec2<Scalar> cast2(const Vec2<double>& v) {
  return v.cast<Scalar>();
}
template <class Scalar>
RobotParams<Scalar> cast_robot(const RobotParams<double>& r) {
  return {Scalar(r.chassis_mass),       Scalar(r.chassis_inertia),        Scalar(r.wheel_mass),
          Scalar(r.wheel_spin_inertia), Scalar(r.wheel_diameter_inertia), Scalar(r.wheel_radius),
          Scalar(r.half_track),         Scalar(r.com_offset),             Scalar(r.com_height),
          Scalar(r.caster_offset),      Scalar(r.friction_coefficient)};
}
}  // namespace detail

/// The trajectory c describes (throws InvalidParameter for an invalid shape).
template <class Scalar>
std::unique_ptr<Trajectory<Scalar>> make_trajectory(const TrajectoryConfig& c) {
  using T = TrajectoryConfig::Type;
  switch (c.type) {
    case T::linear:
      return std::make_unique<LinearTrajectory<Scalar>>(detail::cast2<Scalar>(c.start), Scalar(c.heading),
                                                        Scalar(c.speed));
    case T::sinusoidal:
      return std::make_unique<SinusoidalTrajectory<Scalar>>(Scalar(c.forward_speed), Scalar(c.amplitude),
                                                            Scalar(c.angular_frequency), detail::cast2<Scalar>(c.start));
    case T::circular:
      return std::make_unique<CircularTrajectory<Scalar>>(detail::cast2<Scalar>(c.centre), Scalar(c.radius),
                                                          Scalar(c.speed), Scalar(c.start_angle), c.direction);
    case T::rectangular: {  // a negative speed: the polygon driven backwards
      std::vector<Vec2<Scalar>, Eigen::aligned_allocator<Vec2<Scalar>>> corners;
      for (const auto& p : c.corners) corners.push_back(p.cast<Scalar>());
      return std::make_unique<WaypointTrajectory<Scalar>>(
          polygon_waypoints<Scalar>(corners, Scalar(std::abs(c.speed)), c.closed),
          WaypointTrajectory<Scalar>::Interpolation::linear, c.speed < 0 ? Motion::reverse : Motion::forward);
    }
    case T::waypoints: {
      std::vector<Waypoint<Scalar>> w;
      for (const auto& p : c.waypoints) w.push_back({Scalar(p.t), Scalar(p.x), Scalar(p.y)});
      const auto interp = c.interpolation == WaypointTrajectory<double>::Interpolation::linear
                              ? WaypointTrajectory<Scalar>::Interpolation::linear
                              : WaypointTrajectory<Scalar>::Interpolation::cubic;
      return std::make_unique<WaypointTrajectory<Scalar>>(std::move(w), interp, c.motion);
    }
  }
  return nullptr;
}

/// The simulated robot of s in Scalar: the plant's robot, friction, disturbance and motors.
template <class Scalar>
PlantParams<Scalar> plant_params(const ScenarioConfig& s) {
  PlantParams<Scalar> p;
  p.robot = detail::cast_robot<Scalar>(s.plant.robot);
  p.friction.viscous = Scalar(s.plant.friction.viscous);
  p.disturbance.bias = detail::cast2<Scalar>(s.plant.disturbance.bias);
  p.disturbance.amplitude = detail::cast2<Scalar>(s.plant.disturbance.amplitude);
  p.disturbance.frequency = Scalar(s.plant.disturbance.frequency);
  p.disturbance.phase = detail::cast2<Scalar>(s.plant.disturbance.phase);
  p.disturbance.noise = detail::cast2<Scalar>(s.plant.disturbance.noise);
  p.disturbance.noise_seed = s.plant.disturbance.noise_seed;
  p.disturbance.step_time = Scalar(s.plant.disturbance.step_time);
  p.disturbance.step_duration = Scalar(s.plant.disturbance.step_duration);
  p.disturbance.step_torque = detail::cast2<Scalar>(s.plant.disturbance.step_torque);
  p.actuator = {Scalar(s.plant.actuator.time_constant), Scalar(s.plant.actuator.stall_torque),
                Scalar(s.plant.actuator.no_load_speed)};
  return p;
}

/// The back-stepping loop of s in Scalar, its geometry from the nominal robot.
template <class Scalar>
BacksteppingParams<Scalar> backstepping_params(const ScenarioConfig& s) {
  const BacksteppingParams<double>& b = s.controller.backstepping;
  BacksteppingParams<Scalar> p;
  p.gains = {Scalar(b.gains.k_x), Scalar(b.gains.k_y), Scalar(b.gains.k_theta)};
  p.limits = {Scalar(b.limits.v_max),     Scalar(b.limits.omega_max), Scalar(b.limits.accel_max),
              Scalar(b.limits.alpha_max), Scalar(b.limits.jerk_max),  Scalar(b.limits.angular_jerk_max)};
  p.posture = {Scalar(b.posture.k_rho), Scalar(b.posture.k_alpha), Scalar(b.posture.k_psi),
               Scalar(b.posture.position_tolerance), Scalar(b.posture.heading_tolerance)};
  p.wheel_pd.kp = detail::cast2<Scalar>(b.wheel_pd.kp);
  p.wheel_pd.kd = detail::cast2<Scalar>(b.wheel_pd.kd);
  p.wheel_pd.ki = detail::cast2<Scalar>(b.wheel_pd.ki);
  p.wheel_pd.derivative_filter = Scalar(b.wheel_pd.derivative_filter);
  p.wheel_pd.torque_max = Scalar(b.wheel_pd.torque_max);
  p.wheel_pd.curvature_keeping = b.wheel_pd.curvature_keeping;
  p.geometry = {Scalar(s.robot.wheel_radius), Scalar(s.robot.half_track)};
  p.physical.enabled = b.physical.enabled;
  p.physical.robot = detail::cast_robot<Scalar>(s.robot);
  return p;
}

/// The gain tuner of s in Scalar.
template <class Scalar>
GainTunerParams<Scalar> tuner_params(const ScenarioConfig& s) {
  const GainTunerParams<double>& a = s.controller.adaptive;
  GainTunerParams<Scalar> p;
  p.cost_weights = a.cost_weights.cast<Scalar>();
  p.learning_rate = a.learning_rate.cast<Scalar>();
  p.adapt = a.adapt;
  p.k_min = a.k_min.cast<Scalar>();
  p.k_max = a.k_max.cast<Scalar>();
  p.gradient = a.gradient;
  p.gradient_scale = Scalar(a.gradient_scale);
  p.leakage = Scalar(a.leakage);
  p.min_damping = Scalar(a.min_damping);
  p.dead_zone = a.dead_zone.cast<Scalar>();
  p.limited_command = a.limited_command;
  p.normalisation = a.normalisation;
  p.normalisation_scale = Scalar(a.normalisation_scale);
  return p;
}

/// adaptive-nn's direct model of s in Scalar.
template <class Scalar>
DirectModelParams<Scalar> direct_model_params(const ScenarioConfig& s) {
  const DirectModelParams<double>& d = s.controller.direct_model;
  DirectModelParams<Scalar> p;
  p.seed = d.seed;
  p.init_scale = Scalar(d.init_scale);
  p.training = {Scalar(d.training.learning_rate), Scalar(d.training.momentum), Scalar(d.training.weight_decay),
                Scalar(d.training.gradient_clip)};
  p.speed_scale = Scalar(d.speed_scale);
  p.turn_scale = Scalar(d.turn_scale);
  p.online = d.online;
  p.warmup_periods = d.warmup_periods;
  p.dead_zone = d.dead_zone.cast<Scalar>();
  return p;
}

/// adaptive-nn's identification run of s in Scalar.
template <class Scalar>
ExcitationParams<Scalar> excitation_params(const ScenarioConfig& s) {
  const ExcitationParams<double>& e = s.controller.excitation;
  return {Scalar(e.duration), Scalar(e.speed_amplitude), Scalar(e.turn_amplitude), Scalar(e.hold_min),
          Scalar(e.hold_max), e.seed, e.epochs, Scalar(e.learning_rate)};
}

namespace detail {
template <class T>
void put_bytes(std::string& key, const T& value) {
  static_assert(std::is_trivially_copyable_v<T>, "a key holds plain values");
  key.append(reinterpret_cast<const char*>(&value), sizeof value);
}
template <class Derived>
void put_matrix_bytes(std::string& key, const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i) put_bytes(key, m.derived().coeff(i));
}
}  // namespace detail

/// Everything a pre-training (train_direct_model() with pretrain on and no
/// weights given) reads from s, as bytes: equal keys, equal models (what
/// the pre-trained models are kept under).
inline std::string pretraining_key(const ScenarioConfig& s) {
  using detail::put_bytes;
  using detail::put_matrix_bytes;
  std::string key;
  const DirectModelParams<double>& d = s.controller.direct_model;
  put_bytes(key, d.seed);
  for (double v : {d.init_scale, d.training.learning_rate, d.training.momentum, d.training.weight_decay,
                   d.training.gradient_clip, d.speed_scale, d.turn_scale})
    put_bytes(key, v);
  put_bytes(key, d.online);
  put_bytes(key, d.warmup_periods);
  put_matrix_bytes(key, d.dead_zone);
  // The identification run: the plant, the wheel loop, the period, the excitation.
  const RobotParams<double>& r = s.plant.robot;
  for (double v : {r.chassis_mass, r.chassis_inertia, r.wheel_mass, r.wheel_spin_inertia, r.wheel_diameter_inertia,
                   r.wheel_radius, r.half_track, r.com_offset, r.com_height, r.caster_offset, r.friction_coefficient})
    put_bytes(key, v);
  put_bytes(key, s.plant.friction.viscous);
  const TorqueDisturbance<double>& td = s.plant.disturbance;
  put_matrix_bytes(key, td.bias);
  put_matrix_bytes(key, td.amplitude);
  put_bytes(key, td.frequency);
  put_matrix_bytes(key, td.phase);
  put_matrix_bytes(key, td.noise);
  put_bytes(key, td.noise_seed);
  put_bytes(key, td.step_time);
  put_bytes(key, td.step_duration);
  put_matrix_bytes(key, td.step_torque);
  const ActuatorParams<double>& act = s.plant.actuator;
  for (double v : {act.time_constant, act.stall_torque, act.no_load_speed}) put_bytes(key, v);
  const WheelPdParams<double>& pd = s.controller.backstepping.wheel_pd;
  put_matrix_bytes(key, pd.kp);
  put_matrix_bytes(key, pd.kd);
  put_matrix_bytes(key, pd.ki);
  put_bytes(key, pd.derivative_filter);
  put_bytes(key, pd.torque_max);
  put_bytes(key, pd.curvature_keeping);
  put_bytes(key, s.robot.wheel_radius);  // the wheel loop's geometry
  put_bytes(key, s.robot.half_track);
  put_bytes(key, s.control_period);
  put_bytes(key, s.substeps);
  const ExcitationParams<double>& e = s.controller.excitation;
  for (double v : {e.duration, e.speed_amplitude, e.turn_amplitude, e.hold_min, e.hold_max, e.learning_rate})
    put_bytes(key, v);
  put_bytes(key, e.seed);
  put_bytes(key, e.epochs);
  return key;
}

/// The direct model of a scenario, made now: from the given weights, else
/// trained on an identification run of the scenario's plant (the robot it
/// will drive), else (pretrain off) from its random initial weights.
template <class Scalar>
DirectModel<Scalar> train_direct_model(const ScenarioConfig& s, IdentificationReport* report = nullptr) {
  DirectModel<Scalar> model(direct_model_params<Scalar>(s));
  if (!s.controller.direct_model_weights_text.empty()) {
    typename DirectModel<Scalar>::Net net = model.net();
    std::string error;
    if (!from_text(net, s.controller.direct_model_weights_text, &error))
      throw std::invalid_argument("controller.direct_model.weights: " + error);
    model.set_initial_weights(net);
  } else if (s.controller.pretrain) {
    const Plant<Scalar> plant(plant_params<Scalar>(s));
    const BacksteppingParams<Scalar> b = backstepping_params<Scalar>(s);
    const IdentificationReport r = identify(plant, b.wheel_pd, b.geometry, Scalar(s.control_period), s.substeps, model,
                                            excitation_params<Scalar>(s));
    if (report) *report = r;
  }
  return model;
}

/// train_direct_model(s), a pre-training done once for each distinct
/// pretraining_key(s) in the process and kept (pretrained_models<Scalar>()).
template <class Scalar>
DirectModel<Scalar> make_direct_model(const ScenarioConfig& s, IdentificationReport* report = nullptr) {
  if (!s.controller.direct_model_weights_text.empty() || !s.controller.pretrain)
    return train_direct_model<Scalar>(s, report);  // nothing to keep: no training
  const typename PretrainedModelCache<Scalar>::Entry kept = pretrained_models<Scalar>().get(
      pretraining_key(s), [&s] {
        IdentificationReport r;
        DirectModel<Scalar> m = train_direct_model<Scalar>(s, &r);
        return PretrainedModel<Scalar>{std::move(m), r};
      });
  if (report) *report = kept->report;
  return kept->model;
}

/// adaptive-nn: the gain tuner with the direct model's learnt sensitivity.
template <class Scalar>
using AdaptiveNnController = AdaptiveBacksteppingController<Scalar, DirectModel<Scalar>>;

namespace detail {
template <class Scalar>
std::unique_ptr<Controller<Scalar>> make_bare_controller(const ScenarioConfig& s, const std::string& t);
}  // namespace detail

/// make_controller without the watchdog: the controller `type` names, with
/// its pose filter and latency compensation when configured.
template <class Scalar>
std::unique_ptr<Controller<Scalar>> make_compensated_controller(const ScenarioConfig& s, const std::string& type);

/// The controller `type` names, built for this scenario (`type` overrides
/// the scenario's own when not empty), wrapped, when configured, in a
/// LatencyCompensatedController (controller.latency_compensation.delay),
/// around that a PoseFilteredController (controller.pose_filter): the
/// measurement is filtered, then predicted over the delay, and outermost a
/// WatchdogController (controller.watchdog.timeout), which brakes when the
/// measurements stop. Throws std::invalid_argument for an unknown name.
template <class Scalar>
std::unique_ptr<Controller<Scalar>> make_controller(const ScenarioConfig& s, const std::string& type = "") {
  std::unique_ptr<Controller<Scalar>> c = make_compensated_controller<Scalar>(s, type);
  if (!(s.controller.watchdog_timeout < std::numeric_limits<double>::infinity())) return c;
  WatchdogParams<Scalar> w;
  w.timeout = Scalar(s.controller.watchdog_timeout);
  w.deceleration << Scalar(s.controller.backstepping.limits.accel_max), Scalar(s.controller.backstepping.limits.alpha_max);
  w.model = detail::cast_robot<Scalar>(s.robot);
  w.torque_max = Scalar(s.controller.backstepping.wheel_pd.torque_max);
  w.physical.enabled = s.controller.backstepping.physical.enabled;
  w.physical.robot = w.model;
  return std::make_unique<WatchdogController<Scalar>>(std::move(c), w);
}

template <class Scalar>
std::unique_ptr<Controller<Scalar>> make_compensated_controller(const ScenarioConfig& s, const std::string& type) {
  std::unique_ptr<Controller<Scalar>> c = detail::make_bare_controller<Scalar>(s, type.empty() ? s.controller.type : type);
  const LatencyCompensation<double>& lc = s.controller.latency_compensation;
  if (lc.delay > 0) {
    if (lc.delay > 256 * s.control_period * (1 + 1e-9))
      throw_if_invalid({"controller.latency_compensation.delay", lc.delay,
                        "at most 256 control periods (the command history's capacity)"});
    c = std::make_unique<LatencyCompensatedController<Scalar>>(
        std::move(c), LatencyCompensation<Scalar>{Scalar(lc.delay), lc.predictor, Scalar(lc.correction_time_constant),
                                                  detail::cast_robot<Scalar>(s.robot)});
  }
  if (s.controller.pose_filter.time_constant > 0)
    c = std::make_unique<PoseFilteredController<Scalar>>(
        std::move(c), PoseFilterParams<Scalar>{Scalar(s.controller.pose_filter.time_constant)});
  return c;
}

namespace detail {
template <class Scalar>
std::unique_ptr<Controller<Scalar>> make_bare_controller(const ScenarioConfig& s, const std::string& t) {
  if (t == "fixed") return std::make_unique<FixedGainController<Scalar>>(backstepping_params<Scalar>(s));
  if (t == "adaptive-exact") {
    const AdaptiveParams<Scalar> p{backstepping_params<Scalar>(s), tuner_params<Scalar>(s)};
    return std::make_unique<AdaptiveExactController<Scalar>>(p, KinematicSensitivity<Scalar>{}, "adaptive-exact");
  }
  if (t == "adaptive-nn") {
    AdaptiveParams<Scalar> p{backstepping_params<Scalar>(s), tuner_params<Scalar>(s)};
    p.tuner.learning_rate = s.controller.nn_learning_rate.cast<Scalar>();
    return std::make_unique<AdaptiveNnController<Scalar>>(p, make_direct_model<Scalar>(s), "adaptive-nn");
  }
  if (t == "computed-torque")
    return std::make_unique<ComputedTorqueController<Scalar>>(ComputedTorqueParams<Scalar>::from(
        backstepping_params<Scalar>(s), detail::cast_robot<Scalar>(s.robot),
        s.controller.computed_torque.template cast<Scalar>()));
  if (t == "nn-computed-torque")
    return std::make_unique<NnComputedTorqueController<Scalar>>(NnComputedTorqueParams<Scalar>::from(
        backstepping_params<Scalar>(s), s.controller.nn_computed_torque.template cast<Scalar>()));
  if (t == "pure-pursuit")
    return std::make_unique<PurePursuitController<Scalar>>(
        s.controller.pure_pursuit.template cast<Scalar>(), backstepping_params<Scalar>(s),
        std::shared_ptr<const Trajectory<Scalar>>(make_trajectory<Scalar>(s.trajectory)));
  if (t == "nmpc") return std::make_unique<ExternalCommandController<Scalar>>(backstepping_params<Scalar>(s), "nmpc");
  std::string known;
  for (const auto& n : controller_types()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("controller.type = " + t + ": expected one of " + known);
}
}  // namespace detail

/// The ExternalCommandController in `c` (itself, or inside any wrapper:
/// the pose filter, the latency compensation); nullptr if there is none.
template <class Scalar>
ExternalCommandController<Scalar>* external_command_of(Controller<Scalar>& c) noexcept {
  if (auto* e = dynamic_cast<ExternalCommandController<Scalar>*>(&c)) return e;
  if (auto* w = dynamic_cast<ControllerWrapper<Scalar>*>(&c)) return external_command_of(w->inner());
  return nullptr;
}

/// The paper's four scenarios with the library's defaults ("linear",
/// "sinusoidal", "rectangular", "circular"), plant = nominal model, and
/// "circular_mismatch". The YAML files in config/scenarios/ describe the
/// same (a test checks it).
inline ScenarioConfig paper_scenario(const std::string& name) {
  ScenarioConfig s;
  s.name = name;
  using T = TrajectoryConfig::Type;
  if (name == "linear") {
    s.trajectory.type = T::linear;
    s.duration = 20;
    s.initial_pose << 0, 1, 0;
  } else if (name == "sinusoidal") {
    s.trajectory.type = T::sinusoidal;
    s.duration = 30;
  } else if (name == "rectangular") {
    s.trajectory.type = T::rectangular;
    s.duration = 28;
    s.initial_pose << 0, 1, 0;
    s.controller.backstepping.gains.k_y = 65;
  } else if (name == "circular") {
    s.trajectory.type = T::circular;
    s.duration = 40;
  } else if (name == "circular_mismatch") {
    // The circle on a robot the controller does not know: viscous wheel
    // friction, a bounded torque disturbance, mass and inertias 30 % above
    // the nominal model.
    s = paper_scenario("circular");
    s.name = name;
    s.plant.friction.viscous = 0.05;
    s.plant.disturbance.bias << 0.3, -0.2;
    s.plant.disturbance.amplitude << 0.5, 0.5;
    s.plant.disturbance.frequency = 0.5;
    s.plant.disturbance.phase << 0, 1.57;
    RobotParams<double>& r = s.plant.robot;
    r.chassis_mass *= 1.3;
    r.wheel_mass *= 1.3;
    r.chassis_inertia *= 1.3;
    r.wheel_spin_inertia *= 1.3;
    r.wheel_diameter_inertia *= 1.3;
  } else {
    throw std::invalid_argument("paper scenario = " + name +
                                ": expected one of linear, sinusoidal, rectangular, circular, circular_mismatch");
  }
  return s;
}

/// The paper's four scenarios: linear, sinusoidal, rectangular, circular.
inline const std::vector<std::string>& paper_scenario_names() {
  static const std::vector<std::string> names = {"linear", "sinusoidal", "rectangular", "circular"};
  return names;
}

/// A scenario built and ready to run: owns every piece the loop references.
template <class Scalar>
class ScenarioRun {
 public:
  /// Builds the trajectory, the plant and the controller of s (controller_type overrides
  /// s.controller.type when not empty); throws InvalidParameter.
  explicit ScenarioRun(const ScenarioConfig& s, const std::string& controller_type = "")
      : trajectory_(make_trajectory<Scalar>(s.trajectory)),
        plant_(plant_params<Scalar>(s)),
        controller_(make_controller<Scalar>(s, controller_type)),
        simulation_(*trajectory_, plant_, *controller_, s.simulation_params<Scalar>()) {}

  /// The simulation to step or run.
  Simulation<Scalar>& simulation() noexcept { return simulation_; }
  /// The simulation (its log, state and faults).
  const Simulation<Scalar>& simulation() const noexcept { return simulation_; }
  /// The controller in the loop.
  Controller<Scalar>& controller() noexcept { return *controller_; }
  /// The simulated robot.
  const Plant<Scalar>& plant() const noexcept { return plant_; }
  /// The reference.
  const Trajectory<Scalar>& trajectory() const noexcept { return *trajectory_; }

 private:
  std::unique_ptr<Trajectory<Scalar>> trajectory_;
  Plant<Scalar> plant_;
  std::unique_ptr<Controller<Scalar>> controller_;
  Simulation<Scalar> simulation_;
};

}  // namespace backstep
