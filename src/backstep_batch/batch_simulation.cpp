// The batch driver: builds every run as the scalar core would (which also
// validates it), sends the runs the kernel supports to it in blocks of
// lanes, feeds the kernel's log rows to the core's MetricsAccumulator, and
// runs everything else with the scalar Simulation.
#include "batch_simulation.hpp"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>
#include <tuple>

#include "kernel_api.hpp"

#if defined(__aarch64__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

namespace backstep::batch {
namespace {

// ------------------------------------------------------------ dispatch

const KernelOps& select_kernel(const std::string& requested) {
  std::string name = requested;
  if (name.empty())
    if (const char* env = std::getenv("BACKSTEP_BATCH_ISA")) name = env;
#if defined(__x86_64__) || defined(__i386__)
  const bool avx512 = __builtin_cpu_supports("avx512f") != 0;
  const bool avx2 = __builtin_cpu_supports("avx2") != 0;
  if (name.empty()) name = avx512 ? "avx512" : avx2 ? "avx2" : "sse2";
  if (name == "avx512" && avx512) return kernel_avx512();
  if (name == "avx2" && avx2) return kernel_avx2();
  if (name == "sse2") return kernel_sse2();
  throw std::invalid_argument("batch kernel isa = " + name + ": expected sse2, avx2 or avx512, one this CPU runs (" +
                              std::string(avx512 ? "all three" : avx2 ? "sse2, avx2" : "sse2") + ")");
#elif defined(__aarch64__)
  const bool neon = (getauxval(AT_HWCAP) & HWCAP_ASIMD) != 0;
  if (name.empty()) name = neon ? "neon" : "baseline";
  if (name == "neon" && neon) return kernel_neon();
  if (name == "baseline") return kernel_baseline();
  throw std::invalid_argument("batch kernel isa = " + name + ": expected baseline or neon, one this CPU runs (" +
                              std::string(neon ? "both" : "baseline") + ")");
#else
  if (name.empty() || name == "baseline") return kernel_sse2();  // built without -m flags elsewhere
  throw std::invalid_argument("batch kernel isa = " + name + ": expected baseline on this processor");
#endif
}

// ------------------------------------------------------------ the runs

/// The scalar core's run: ScenarioRun's pieces, as simulate() runs them.
BatchRun run_scalar(const ScenarioConfig& s, const std::string& type, bool logs) {
  const std::unique_ptr<Trajectory<double>> trajectory = make_trajectory<double>(s.trajectory);
  const Plant<double> plant(plant_params<double>(s));
  const std::unique_ptr<Controller<double>> controller = make_controller<double>(s, type);
  Simulation<double> simulation(*trajectory, plant, *controller, s.simulation_params<double>());
  simulation.run();
  BatchRun r;
  r.controller = controller->name();
  r.metrics = simulation.metrics();
  r.faults = simulation.faults();
  if (logs) r.log = simulation.log();
  return r;
}

const char* unsupported(const ScenarioConfig& s, const std::string& type) {
  if (type == "computed-torque" || type == "nn-computed-torque")
    return "the computed-torque controllers run in the scalar core";
  if (type != "fixed" && type != "adaptive-exact" && type != "adaptive-nn") return "unknown controller";
  // The real loop's imperfections (issue 12) run in the scalar core: the kernel is the ideal loop.
  if (!s.simulation_params<double>().sensors.ideal()) return "sensor models (sensors.*) run in the scalar core";
  const TorqueDisturbance<double>& d = plant_params<double>(s).disturbance;
  if (d.noisy() || d.stepped()) return "torque noise and torque steps run in the scalar core";
  if (plant_params<double>(s).actuator.active()) return "motor models (plant.actuator.*) run in the scalar core";
  if (s.controller.backstepping.wheel_pd.integrating())
    return "the wheel loop's integral action (controller.wheel_pd.ki) runs in the scalar core";
  if (s.controller.backstepping.physical.enabled)
    return "the traction and tipping limits (controller.limits.physical) run in the scalar core";
  if (s.controller.latency_compensation.delay > 0 || s.controller.pose_filter.time_constant > 0)
    return "latency compensation and the pose filter run in the scalar core";
  if (type == "fixed") return nullptr;
  const GainTunerParams<double> t = tuner_params<double>(s);
  if ((t.dead_zone.array() > 0).any() || t.limited_command != LimitedCommandSensitivity::zero)
    return "the tuner's dead zone and secant sensitivity run in the scalar core";
  if (t.normalisation != StepNormalisation::none)
    return "the tuner's step normalisation (controller.adaptive.normalisation) runs in the scalar core";
  if (type == "adaptive-nn") {
    const DirectModelParams<double>& m = s.controller.direct_model;
    if (m.training.momentum != 0 || m.training.weight_decay != 0 || m.training.gradient_clip != 0)
      return "the direct model's momentum, weight decay and gradient clipping run in the scalar core";
    if ((m.dead_zone.array() > 0).any()) return "the direct model's dead zone runs in the scalar core";
  }
  return nullptr;
}

KernelController kernel_controller(const std::string& type) {
  return type == "fixed" ? KernelController::fixed
         : type == "adaptive-exact" ? KernelController::adaptive_exact
                                    : KernelController::adaptive_nn;
}

template <class Derived>
void row_major(const Eigen::MatrixBase<Derived>& m, double* out) {
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) *out++ = m(i, j);
}

/// A run as the kernel's numbers, taken from the same objects the scalar core builds.
LaneParams lane_params(const ScenarioConfig& s, const std::string& type) {
  LaneParams p{};
  const SimulationParams<double> sim = s.simulation_params<double>();
  p.period = sim.control_period;
  const MetricsAccumulator<double> metrics(sim.control_period, sim.control_period * double(sim.periods()));
  p.steady_from = metrics.steady_from();  // Simulation::metrics()'s accumulator
  p.reach_threshold = metrics.sums().metrics.reach_threshold;
  for (int i = 0; i < 5; ++i) p.initial_state[i] = sim.initial_state[i];
  const Plant<double> plant(plant_params<double>(s));
  const ReducedDynamics<double>& dyn = plant.dynamics();
  // ReducedDynamics folds M̄⁻¹ in with these very products.
  row_major(Mat2<double>(dyn.mass_matrix_inverse() * dyn.input_matrix()), p.input_acc);
  row_major(Mat2<double>(dyn.mass_matrix_inverse() * dyn.coriolis_factor()), p.coriolis_acc);
  row_major(Mat2<double>(dyn.mass_matrix_inverse() * dyn.friction_matrix()), p.friction_acc);
  const TorqueDisturbance<double>& d = plant.params().disturbance;
  p.disturbed = d.active();
  p.dist_step_cos = 1;
  if (p.disturbed) {
    for (int i = 0; i < 2; ++i) {
      p.dist_bias[i] = d.bias[i];
      p.dist_amplitude[i] = d.amplitude[i];
      p.dist_phase[i] = d.phase[i];
    }
    p.dist_omega = double(2 * EIGEN_PI) * d.frequency;
    // Plant::step's Sequence(disturbance, t, h / 2)
    const double h = sim.control_period / double(sim.substeps), half = h / double(2);
    sin_cos(double(2 * EIGEN_PI) * d.frequency * half, p.dist_step_sin, p.dist_step_cos);
  }
  const BacksteppingParams<double> b = backstepping_params<double>(s);
  p.gains[0] = b.gains.k_x;
  p.gains[1] = b.gains.k_y;
  p.gains[2] = b.gains.k_theta;
  p.v_max = b.limits.v_max;
  p.omega_max = b.limits.omega_max;
  p.accel_max = b.limits.accel_max;
  p.alpha_max = b.limits.alpha_max;
  for (int i = 0; i < 2; ++i) {
    p.kp[i] = b.wheel_pd.kp[i];
    p.kd[i] = b.wheel_pd.kd[i];
  }
  p.derivative_filter = b.wheel_pd.derivative_filter;
  p.torque_max = b.wheel_pd.torque_max;
  p.curvature_keeping = b.wheel_pd.curvature_keeping;
  p.wheel_radius = b.geometry.wheel_radius;
  p.half_track = b.geometry.half_track;
  GainTunerParams<double> t = tuner_params<double>(s);
  if (type == "adaptive-nn") t.learning_rate = s.controller.nn_learning_rate;
  for (int i = 0; i < 3; ++i) {
    p.cost_weights[i] = t.cost_weights[i];
    p.learning_rate[i] = t.learning_rate[i];
    p.k_min[i] = t.k_min[i];
    p.k_max[i] = t.k_max[i];
    p.adapt[i] = t.adapt[i];
  }
  p.full_gradient = t.gradient == GradientForm::full;
  p.gradient_scale = t.gradient_scale;
  p.leakage = t.leakage;
  p.min_damping = t.min_damping;
  if (type == "adaptive-nn") {
    DirectModel<double> m = make_direct_model<double>(s);  // pre-trained once a robot (pretrained_models.hpp)
    m.reset();  // what Simulation::reset() does to the controller's copy
    row_major(m.net().V(), p.net_V);
    row_major(m.net().W(), p.net_W);
    const DirectModelParams<double>& mp = m.params();
    p.speed_scale = mp.speed_scale;
    p.turn_scale = mp.turn_scale;
    p.net_learning_rate = mp.training.learning_rate;
    p.online = mp.online;
    p.trained_periods = m.trained_periods();
    p.warmup_periods = mp.warmup_periods;
  } else {
    p.speed_scale = p.turn_scale = 1;
  }
  return p;
}

/// The trajectory and period as bytes: runs with equal keys share one
/// reference table. A field added to TrajectoryConfig must be added here.
std::string trajectory_key(const ScenarioConfig& s) {
  const TrajectoryConfig& t = s.trajectory;
  static_assert(sizeof(TrajectoryConfig) == 192, "TrajectoryConfig changed: add its new field to trajectory_key()");
  using backstep::detail::put_bytes;
  using backstep::detail::put_matrix_bytes;
  std::string key;
  put_bytes(key, t.type);
  put_matrix_bytes(key, t.start);
  for (double v : {t.heading, t.speed, t.forward_speed, t.amplitude, t.angular_frequency, t.radius, t.start_angle})
    put_bytes(key, v);
  put_bytes(key, t.corners.size());
  for (const auto& c : t.corners) put_matrix_bytes(key, c);
  put_bytes(key, t.closed);
  put_matrix_bytes(key, t.centre);
  put_bytes(key, t.direction);
  put_bytes(key, t.waypoints.size());
  for (const auto& w : t.waypoints)
    for (double v : {w.t, w.x, w.y}) put_bytes(key, v);
  put_bytes(key, t.interpolation);
  put_bytes(key, s.control_period);
  return key;
}

struct Prepared {
  std::string controller;  // the type name
  bool batched = false;
  LaneParams lane{};
  long periods = 0;
  int substeps = 0;
  int trajectory = -1;  // index into the distinct trajectories
};

constexpr int kChunk = 32;  // periods per kernel call

/// A lane's sums as MetricsAccumulator's (the accumulator `acc` gives what the lane does not sum).
MetricsAccumulator<double>::Sums accumulator_sums(const MetricsAccumulator<double>& acc, const LaneMetrics& l) {
  MetricsAccumulator<double>::Sums s = acc.sums();
  Metrics& m = s.metrics;
  m.position_iae = l.position_iae, m.position_ise = l.position_ise, m.position_max = l.position_max;
  m.position_steady_max = l.position_steady_max;
  m.heading_iae = l.heading_iae, m.heading_ise = l.heading_ise, m.heading_max = l.heading_max;
  m.angular_accel_integral = l.angular_accel_integral, m.linear_accel_integral = l.linear_accel_integral;
  m.omega_command_variation = l.omega_command_variation, m.effort = l.effort, m.torque_max = l.torque_max;
  m.samples = long(l.samples);
  s.steady_pos = l.steady_pos, s.steady_head = l.steady_head;
  s.steady_n = long(l.steady_n), s.saturated = long(l.saturated);
  s.above = l.above;
  s.last_above_t = l.last_above_t, s.first_t = l.first_t, s.last_t = l.last_t;
  s.last_omega = l.last_omega, s.last_v = l.last_v, s.last_omega_c = l.last_omega_c;
  return s;
}

/// One group's runs (same controller, substeps and periods) in blocks of lanes.
void run_group(const KernelOps& ops, const std::vector<std::size_t>& runs, const std::vector<Prepared>& prepared,
               const std::vector<const Trajectory<double>*>& trajectories, const BatchOptions& options,
               std::vector<BatchRun>& results, std::vector<bool>& exotic_runs) {
  const int W = ops.lanes;
  const std::size_t w = std::size_t(W);
  const Prepared& first = prepared[runs.front()];
  const long periods = first.periods;
  std::vector<double> out(std::size_t(kChunk) * kKernelColumns * w);
  for (std::size_t start = 0; start < runs.size(); start += std::size_t(W)) {
    const int used = int(std::min<std::size_t>(std::size_t(W), runs.size() - start));
    // Lanes past the last run repeat it (their results are dropped).
    std::vector<const LaneParams*> lanes(w);
    std::vector<std::size_t> run_of(w);
    for (int i = 0; i < W; ++i) {
      run_of[std::size_t(i)] = runs[start + std::size_t(std::min(i, used - 1))];
      lanes[std::size_t(i)] = &prepared[run_of[std::size_t(i)]].lane;
    }
    // One reference table per distinct trajectory of the block.
    std::vector<int> table_of(w);
    std::vector<int> table_trajectory;
    std::vector<double> table_period;  // the trajectory key holds the period
    for (int i = 0; i < W; ++i) {
      const int tr = prepared[run_of[std::size_t(i)]].trajectory;
      auto it = std::find(table_trajectory.begin(), table_trajectory.end(), tr);
      table_of[std::size_t(i)] = int(it - table_trajectory.begin());
      if (it == table_trajectory.end()) {
        table_trajectory.push_back(tr);
        table_period.push_back(lanes[std::size_t(i)]->period);
      }
    }
    std::vector<std::vector<double>> tables(table_trajectory.size(), std::vector<double>(5 * kChunk));
    std::vector<const double*> reference(w);
    for (int i = 0; i < W; ++i) reference[std::size_t(i)] = tables[std::size_t(table_of[std::size_t(i)])].data();

    std::vector<MetricsAccumulator<double>> metrics;
    std::vector<double> period_of(static_cast<std::size_t>(used));
    for (int i = 0; i < used; ++i) {
      const double T = lanes[std::size_t(i)]->period;
      period_of[std::size_t(i)] = T;
      metrics.emplace_back(T, T * double(periods));  // Simulation::metrics()
      if (options.logs) results[run_of[std::size_t(i)]].log.reserve(std::size_t(periods));
    }
    bool exotic[256] = {};
    std::unique_ptr<void, void (*)(void*)> block(ops.create(kernel_controller(first.controller), first.substeps,
                                                            lanes.data()),
                                                 ops.destroy);
    for (long k0 = 0; k0 < periods; k0 += kChunk) {
      const int n = int(std::min<long>(kChunk, periods - k0));
      for (std::size_t j = 0; j < tables.size(); ++j) {
        const Trajectory<double>& traj = *trajectories[std::size_t(table_trajectory[j])];
        const double T = table_period[j];
        for (int k = 0; k < n; ++k) {
          const ReferenceSample<double> r = traj.sample(double(double(k0 + k) * double(T)));
          double* row = tables[j].data() + 5 * k;
          row[0] = r.pose[0], row[1] = r.pose[1], row[2] = r.pose[2], row[3] = r.v, row[4] = r.omega;
        }
      }
      ChunkIO io{k0, n, reference.data(), tables.size() == 1, out.data()};
      ops.advance(block.get(), io, exotic);
      if (!options.logs) continue;
      for (int i = 0; i < used; ++i) {
        if (exotic[i]) continue;
        const double T = period_of[std::size_t(i)];
        std::vector<LogRow<double>>& log = results[run_of[std::size_t(i)]].log;
        for (int k = 0; k < n; ++k) {
          const double* o = out.data() + std::size_t(k) * kKernelColumns * std::size_t(W) + std::size_t(i);
          const auto col = [&](int c) { return o[std::size_t(c) * std::size_t(W)]; };
          LogRow<double> row;
          double* dst = &row.t;
          dst[0] = double(double(k0 + k) * double(T));
          for (int c = 0; c < kKernelColumns; ++c) dst[c + 1] = col(c);
          // Ideal sensors and motors: measured = true state, applied = commanded torque.
          row.x_m = col(0), row.y_m = col(1), row.theta_m = col(2), row.v_m = col(11), row.omega_m = col(12);
          row.tau_r_applied = col(15), row.tau_l_applied = col(16);
          log.push_back(row);
        }
      }
    }
    // The kernel's sums are MetricsAccumulator::add()'s, lane by lane: result() finishes them.
    LaneMetrics sums[256];
    ops.metrics(block.get(), sums);
    for (int i = 0; i < used; ++i) metrics[std::size_t(i)].restore(accumulator_sums(metrics[std::size_t(i)], sums[i]));
    for (int i = 0; i < used; ++i) {
      BatchRun& r = results[run_of[std::size_t(i)]];
      if (exotic[i]) {
        exotic_runs[run_of[std::size_t(i)]] = true;
        r.log.clear();
        continue;
      }
      r.metrics = metrics[std::size_t(i)].result();
      r.faults = 0;
      r.batched = true;
      r.controller = first.controller;
    }
  }
}

}  // namespace

const char* scalar_reason(const ScenarioConfig& scenario, const std::string& controller) {
  return unsupported(scenario, controller.empty() ? scenario.controller.type : controller);
}

std::string kernel_name(const std::string& isa) { return select_kernel(isa).name; }
int kernel_lanes(const std::string& isa) { return select_kernel(isa).lanes; }

void clear_pretraining_cache() { pretrained_models<double>().clear(); }
long pretraining_count() { return pretrained_models<double>().trainings(); }

std::vector<BatchRun> simulate_batch(const std::vector<ScenarioConfig>& scenarios, const BatchOptions& options) {
  const KernelOps& ops = select_kernel(options.isa);
  if (ops.lanes > 256) throw std::logic_error("batch kernel: more than 256 lanes a block");
  std::vector<Prepared> prepared(scenarios.size());
  std::map<std::string, int> trajectory_ids;
  std::vector<std::unique_ptr<Trajectory<double>>> trajectories;
  // Build (and so validate) every run first, as the scalar core would.
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const ScenarioConfig& s = scenarios[i];
    Prepared& p = prepared[i];
    p.controller = options.controller.empty() ? s.controller.type : options.controller;
    const SimulationParams<double> sim = s.simulation_params<double>();
    throw_if_invalid(sim.validate());
    (void)make_trajectory<double>(s.trajectory);
    (void)Plant<double>(plant_params<double>(s));
    (void)make_controller<double>(s, p.controller);
    p.batched = unsupported(s, p.controller) == nullptr;
    if (!p.batched) continue;
    p.lane = lane_params(s, p.controller);
    p.periods = sim.periods();
    p.substeps = sim.substeps;
    const auto [it, inserted] = trajectory_ids.emplace(trajectory_key(s), int(trajectories.size()));
    if (inserted) trajectories.push_back(make_trajectory<double>(s.trajectory));
    p.trajectory = it->second;
  }
  std::vector<const Trajectory<double>*> trajectory_ptrs;
  for (const auto& t : trajectories) trajectory_ptrs.push_back(t.get());

  // Groups of runs the kernel can advance together, trajectories adjacent.
  std::map<std::tuple<int, int, long>, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < prepared.size(); ++i)
    if (prepared[i].batched)
      groups[{int(kernel_controller(prepared[i].controller)), prepared[i].substeps, prepared[i].periods}].push_back(i);
  std::vector<BatchRun> results(scenarios.size());
  std::vector<bool> scalar(scenarios.size(), false);
  for (auto& [key, runs] : groups) {
    std::stable_sort(runs.begin(), runs.end(),
                     [&](std::size_t a, std::size_t b) { return prepared[a].trajectory < prepared[b].trajectory; });
    run_group(ops, runs, prepared, trajectory_ptrs, options, results, scalar);
  }
  for (std::size_t i = 0; i < prepared.size(); ++i)
    if (!prepared[i].batched || scalar[i])
      results[i] = run_scalar(scenarios[i], prepared[i].controller, options.logs);
  return results;
}

}  // namespace backstep::batch
