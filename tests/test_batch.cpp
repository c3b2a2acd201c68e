// The batched simulator (src/backstep_batch/) against the scalar
// Simulation, run by run: every log column and every metric bit for bit,
// on runs that differ in their plant, initial pose, disturbance, gains and
// trajectory, for each controller the kernel runs and with each kernel
// (SSE2, AVX2, AVX-512, where this CPU has them). Runs the kernel does not
// run, or hands back (faults, angles beyond its exact range), must come out
// exactly as the scalar core's too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "backstep/scenario.hpp"
#include "backstep_batch/batch_simulation.hpp"

namespace backstep {
namespace {

using batch::BatchOptions;
using batch::BatchRun;

struct Rng {
  std::uint64_t state;
  /// Uniform in [lo, hi) (splitmix64: the same stream on every platform).
  double uniform(double lo, double hi) {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * (double(z >> 11) * 0x1.0p-53);
  }
};

/// A short identification run, so pre-training a network per robot stays cheap.
void quick_pretraining(ScenarioConfig& s) {
  s.controller.excitation.duration = 20;
  s.controller.excitation.epochs = 2;
}

/// `count` runs around the paper's scenarios: each with its own initial
/// pose, plant parameters, friction, disturbance, gains and PD gain. Robots
/// repeat every `robots` runs (adaptive-nn pre-trains once per robot).
std::vector<ScenarioConfig> perturbed_runs(int count, int robots, std::uint64_t seed, double duration = 6) {
  const char* names[] = {"circular", "circular_mismatch", "linear", "sinusoidal", "rectangular"};
  std::vector<ScenarioConfig> runs;
  for (int i = 0; i < count; ++i) {
    ScenarioConfig s = paper_scenario(names[i % 5]);
    s.duration = duration;
    quick_pretraining(s);
    Rng robot{seed + std::uint64_t(i % robots)}, run{seed * 7919 + std::uint64_t(i)};
    RobotParams<double>& r = s.plant.robot;
    r.chassis_mass *= robot.uniform(0.7, 1.3);
    r.chassis_inertia *= robot.uniform(0.7, 1.3);
    r.wheel_radius *= robot.uniform(0.95, 1.05);
    r.half_track *= robot.uniform(0.95, 1.05);
    r.com_offset *= robot.uniform(0.5, 1.5);
    s.plant.friction.viscous = robot.uniform(0, 0.08);
    if (i % 3 == 0) {
      s.plant.disturbance.bias << robot.uniform(-0.3, 0.3), robot.uniform(-0.3, 0.3);
      s.plant.disturbance.amplitude << robot.uniform(0, 0.6), robot.uniform(0, 0.6);
      s.plant.disturbance.frequency = robot.uniform(0.1, 2);
      s.plant.disturbance.phase << robot.uniform(-3, 3), robot.uniform(-3, 3);
    }
    // Start on a ring around the reference start, any heading (errors up to π).
    const double a = run.uniform(-EIGEN_PI, EIGEN_PI), rho = run.uniform(0, 1.5);
    s.initial_pose << s.initial_pose[0] + rho * std::cos(a), s.initial_pose[1] + rho * std::sin(a),
        run.uniform(-EIGEN_PI, EIGEN_PI);
    if (i % 4 == 1) s.initial_velocity << run.uniform(-0.5, 0.5), run.uniform(-1, 1);
    s.controller.backstepping.gains.k_y = run.uniform(5, 80);
    s.controller.backstepping.gains.k_theta = run.uniform(2, 20);
    s.controller.backstepping.wheel_pd.kp.setConstant(run.uniform(3, 8));
    if (i % 5 == 2) s.controller.backstepping.wheel_pd.curvature_keeping = false;
    if (i % 6 == 3) s.controller.adaptive.gradient = GradientForm::paper;
    if (i % 7 == 4) {
      s.controller.adaptive.gradient_scale = 0.5;
      s.controller.adaptive.leakage = 0.1;
    }
    if (i % 8 == 5) s.controller.adaptive.adapt << true, true, false;
    if (i % 9 == 6) s.controller.direct_model.online = false;
    if (i % 10 == 7) s.controller.backstepping.limits.accel_max = 1.5;  // often limited
    runs.push_back(s);
  }
  return runs;
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }

void expect_same_metrics(const Metrics& a, const Metrics& b, const std::string& what) {
  static const std::pair<const char*, double Metrics::*> fields[] = {
      {"duration", &Metrics::duration},
      {"position_iae", &Metrics::position_iae},
      {"position_ise", &Metrics::position_ise},
      {"position_rms", &Metrics::position_rms},
      {"position_max", &Metrics::position_max},
      {"position_steady_rms", &Metrics::position_steady_rms},
      {"heading_iae", &Metrics::heading_iae},
      {"heading_ise", &Metrics::heading_ise},
      {"heading_rms", &Metrics::heading_rms},
      {"heading_max", &Metrics::heading_max},
      {"heading_steady_rms", &Metrics::heading_steady_rms},
      {"reach_time", &Metrics::reach_time},
      {"reach_threshold", &Metrics::reach_threshold},
      {"angular_accel_integral", &Metrics::angular_accel_integral},
      {"linear_accel_integral", &Metrics::linear_accel_integral},
      {"omega_command_variation", &Metrics::omega_command_variation},
      {"effort", &Metrics::effort},
      {"torque_max", &Metrics::torque_max},
      {"saturated_fraction", &Metrics::saturated_fraction},
  };
  for (const auto& [name, field] : fields)
    EXPECT_TRUE(same(a.*field, b.*field)) << what << ": metric " << name << " " << a.*field << " vs " << b.*field;
  EXPECT_EQ(a.samples, b.samples) << what;
  EXPECT_EQ(std::memcmp(&a, &b, sizeof(Metrics)), 0) << what << ": the metrics differ (a field not listed above?)";
}

/// Every column of every row, bit for bit; reports the first difference.
void expect_same_log(const std::vector<LogRow<double>>& a, const std::vector<LogRow<double>>& b,
                     const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double* ra = &a[k].t;
    const double* rb = &b[k].t;
    for (int c = 0; c < kLogColumns; ++c)
      if (!same(ra[c], rb[c])) {
        ADD_FAILURE() << what << ": row " << k << " column " << kLogColumnNames[std::size_t(c)] << ": batch "
                      << ra[c] << ", scalar " << rb[c] << " (difference " << ra[c] - rb[c] << ")";
        return;
      }
  }
}

struct ScalarResult {
  Metrics metrics;
  long faults;
  std::vector<LogRow<double>> log;
  std::string controller;
};

ScalarResult scalar_run(const ScenarioConfig& s, const std::string& controller) {
  ScenarioRun<double> run(s, controller);
  run.simulation().run();
  return {run.simulation().metrics(), run.simulation().faults(), run.simulation().log(), run.controller().name()};
}

/// The batch kernels this build has, the baseline first.
std::vector<std::string> built_kernels() {
#if defined(__x86_64__) || defined(__i386__)
  return {"sse2", "avx2", "avx512"};
#elif defined(__aarch64__)
  return {"baseline", "neon"};
#else
  return {"baseline"};
#endif
}

std::vector<std::string> kernels() {
  std::vector<std::string> isas;
  for (const std::string& isa : built_kernels()) {
    try {
      batch::kernel_name(isa);
      isas.push_back(isa);
    } catch (const std::invalid_argument&) {
      // not on this CPU
    }
  }
  return isas;
}

void expect_batch_equals_scalar(const std::vector<ScenarioConfig>& runs, const std::string& controller,
                                int min_batched) {
  std::vector<ScalarResult> expected;
  for (const ScenarioConfig& s : runs) expected.push_back(scalar_run(s, controller));
  for (const std::string& isa : kernels()) {
    BatchOptions options;
    options.controller = controller;
    options.logs = true;
    options.isa = isa;
    const std::vector<BatchRun> got = batch::simulate_batch(runs, options);
    ASSERT_EQ(got.size(), runs.size());
    int batched = 0;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const std::string what = controller + " / " + isa + " / run " + std::to_string(i) + " (" + runs[i].name + ")";
      expect_same_log(got[i].log, expected[i].log, what);
      expect_same_metrics(got[i].metrics, expected[i].metrics, what);
      EXPECT_EQ(got[i].faults, expected[i].faults) << what;
      EXPECT_EQ(got[i].controller, expected[i].controller) << what;
      batched += got[i].batched ? 1 : 0;
    }
    EXPECT_GE(batched, min_batched) << controller << " / " << isa << ": runs the kernel ran";
  }
}

TEST(Batch, EveryKernelOfTheBuildRunsOnThisCpu) {
  // The equality tests run each kernel this CPU has. One it lacks (the AVX-512 kernel on an
  // AVX2-only machine: no emulator in Debian runs AVX-512) is not exercised on it: said here as a
  // skip that ctest lists, never dropped in silence. SSE2 is every x86-64's; on ARM64 the
  // baseline kernel runs everywhere and NEON wherever the processor has Advanced SIMD
  // (every ARM64 Linux machine, and qemu-aarch64).
  const std::vector<std::string> ran = kernels();
  ASSERT_FALSE(ran.empty()) << "no batch kernel runs on this CPU";
  EXPECT_EQ(ran.front(), built_kernels().front());
#if defined(__aarch64__)
  EXPECT_EQ(batch::kernel_name(), "neon") << "ARM64 Linux has Advanced SIMD: the automatic choice is NEON";
#endif
  std::string missing;
  for (const std::string& isa : built_kernels()) {
    if (std::find(ran.begin(), ran.end(), isa) == ran.end()) missing += std::string(missing.empty() ? "" : ", ") + isa;
  }
  if (!missing.empty()) {
    GTEST_SKIP() << "batch kernels this CPU cannot run, so not tested on it: " << missing;
  }
}

TEST(Batch, FixedEqualsScalarRunByRun) {
  // 71 runs: full blocks and a partial one for every kernel's lanes (2, 4, 8).
  expect_batch_equals_scalar(perturbed_runs(71, 71, 11), "fixed", 71);
}

TEST(Batch, AdaptiveExactEqualsScalarRunByRun) {
  expect_batch_equals_scalar(perturbed_runs(41, 41, 23), "adaptive-exact", 41);
}

TEST(Batch, AdaptiveNnEqualsScalarRunByRun) {
  expect_batch_equals_scalar(perturbed_runs(41, 8, 37), "adaptive-nn", 41);
}

TEST(Batch, ComputedTorqueRunsInTheScalarCore) {
  const std::vector<ScenarioConfig> runs = perturbed_runs(6, 6, 5, 3);
  for (const char* c : {"computed-torque", "nn-computed-torque"}) {
    EXPECT_NE(batch::scalar_reason(runs[0], c), nullptr);
    expect_batch_equals_scalar(runs, c, 0);
  }
}

TEST(Batch, EachScenarioItsOwnController) {
  std::vector<ScenarioConfig> runs = perturbed_runs(12, 12, 3, 3);
  const char* types[] = {"fixed", "adaptive-exact", "adaptive-nn", "computed-torque"};
  for (std::size_t i = 0; i < runs.size(); ++i) runs[i].controller.type = types[i % 4];
  runs[5].duration = 2.5;   // another group: fewer periods
  runs[6].substeps = 4;     // another group: fewer substeps
  runs[7].control_period = 0.02;
  const std::vector<BatchRun> got = batch::simulate_batch(runs, {"", true, ""});
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const ScalarResult want = scalar_run(runs[i], "");
    expect_same_log(got[i].log, want.log, "run " + std::to_string(i));
    expect_same_metrics(got[i].metrics, want.metrics, "run " + std::to_string(i));
    EXPECT_EQ(got[i].controller, want.controller);
    EXPECT_EQ(got[i].batched, i % 4 != 3) << i;
  }
}

TEST(Batch, RunsTheKernelHandsBackAreTheScalarCores) {
  std::vector<ScenarioConfig> runs = perturbed_runs(4, 4, 9, 2);
  runs[1].initial_pose[2] = 40;        // beyond the kernel's exact angle wrap
  runs[2].initial_pose[0] = 1e308;     // errors overflow: faults every period
  runs[3].initial_velocity[1] = 3e5;   // a fast spin the plant cannot integrate finitely
  for (const char* c : {"fixed", "adaptive-nn"}) {
    BatchOptions options;
    options.controller = c;
    options.logs = true;
    const std::vector<BatchRun> got = batch::simulate_batch(runs, options);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const ScalarResult want = scalar_run(runs[i], c);
      const std::string what = std::string(c) + " / run " + std::to_string(i);
      expect_same_log(got[i].log, want.log, what);
      expect_same_metrics(got[i].metrics, want.metrics, what);
      EXPECT_EQ(got[i].faults, want.faults) << what;
      EXPECT_EQ(got[i].batched, i == 0) << what;
    }
    EXPECT_GT(got[2].faults, 0) << c;
  }
}

TEST(Batch, TheRealLoopsImperfectionsRunInTheScalarCore) {
  // Each of issue 12's imperfections on one run; the kernel is the ideal loop.
  std::vector<ScenarioConfig> runs = perturbed_runs(9, 9, 17, 2);
  runs[0].sensors.pose_noise << 0.005, 0.005, 0.01;
  runs[1].plant.disturbance.noise << 0.2, 0.2;
  runs[2].plant.disturbance.step_duration = 0.5;
  runs[2].plant.disturbance.step_torque << 1, -1;
  runs[3].plant.actuator.time_constant = 0.02;
  runs[4].controller.backstepping.physical.enabled = true;
  runs[5].controller.latency_compensation.delay = 0.02;
  runs[5].sensors.delay = 0.02;
  runs[6].controller.pose_filter.time_constant = 0.1;
  runs[7].controller.adaptive.dead_zone << 0.01, 0.02;
  runs[8].controller.direct_model.dead_zone << 0.001, 0.001, 0.002;
  for (const char* c : {"fixed", "adaptive-exact", "adaptive-nn"}) {
    BatchOptions options;
    options.controller = c;
    options.logs = true;
    const std::vector<BatchRun> got = batch::simulate_batch(runs, options);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const ScalarResult want = scalar_run(runs[i], c);
      const std::string what = std::string(c) + " / run " + std::to_string(i);
      expect_same_log(got[i].log, want.log, what);
      expect_same_metrics(got[i].metrics, want.metrics, what);
      EXPECT_EQ(got[i].faults, want.faults) << what;
      // the tuner's and the network's dead zones do not touch the fixed controller
      const bool kernel_runs = (c == std::string("fixed") && i >= 7) || (c == std::string("adaptive-exact") && i == 8);
      EXPECT_EQ(got[i].batched, kernel_runs) << what;
      EXPECT_EQ(batch::scalar_reason(runs[i], c) == nullptr, kernel_runs) << what;
    }
  }
}

TEST(Batch, PretrainsOncePerRobot) {
  batch::clear_pretraining_cache();
  // 3 robots (plant and wheel loop), 4 runs each from other initial poses and gains.
  std::vector<ScenarioConfig> runs;
  for (const ScenarioConfig& robot : perturbed_runs(3, 3, 41, 1))
    for (int i = 0; i < 4; ++i) {
      ScenarioConfig s = robot;
      s.initial_pose[0] += 0.2 * i;
      s.controller.backstepping.gains.k_y += i;
      runs.push_back(s);
    }
  const long before = batch::pretraining_count();
  BatchOptions options;
  options.controller = "adaptive-nn";
  const std::vector<BatchRun> first = batch::simulate_batch(runs, options);
  EXPECT_EQ(batch::pretraining_count() - before, 3);
  // A later call with the same robots reuses them; another excitation seed is another model.
  runs[0].controller.excitation.seed = 99;
  const std::vector<BatchRun> second = batch::simulate_batch(runs, options);
  EXPECT_EQ(batch::pretraining_count() - before, 4);
  for (std::size_t i = 1; i < runs.size(); ++i)
    expect_same_metrics(second[i].metrics, first[i].metrics, "run " + std::to_string(i));
}

TEST(Batch, BadInputIsRejectedBeforeAnyRun) {
  std::vector<ScenarioConfig> runs = perturbed_runs(3, 3, 1, 1);
  BatchOptions options;
  options.controller = "no-such-controller";
  EXPECT_THROW(batch::simulate_batch(runs, options), std::invalid_argument);
  runs[2].plant.robot.chassis_mass = -1;
  try {
    batch::simulate_batch(runs, {});
    ADD_FAILURE() << "a negative mass ran";
  } catch (const InvalidParameter& e) {
    EXPECT_EQ(e.key(), "robot.chassis_mass");
  }
  EXPECT_THROW(batch::kernel_name("avx1024"), std::invalid_argument);
}

}  // namespace
}  // namespace backstep
