// The scenario loader (src/backstep_io/config_loader.*) and the output
// writers (output.*): every shipped file loads to the values docs/theory.md and config/README.md give,
// every class of bad input gives one located message, overrides and
// waypoints work, and the CSV/JSON round-trip.
#include <cstring>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <unistd.h>

#include "backstep_io/config_loader.hpp"
#include "backstep_io/output.hpp"
#include "support/test_paths.hpp"

namespace fs = std::filesystem;
using backstep::RobotParams;
using backstep::ScenarioConfig;
using backstep::TrajectoryConfig;
using backstep::io::ConfigError;
using backstep::io::load_scenario;
using backstep::io::load_scenario_string;

namespace {

const std::string kConfigDir = backstep::test::source_dir() + "/config";
const std::string kScenarioDir = kConfigDir + "/scenarios";

std::string scenario_path(const std::string& name) { return kScenarioDir + "/" + name + ".yaml"; }

/// A fresh directory under the system temp dir, removed at the end.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("backstep_config_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
  std::string path() const { return path_.string(); }

 private:
  fs::path path_;
};

/// Run `f`, expect a ConfigError, and check its fields and its one-line what().
void expect_error(const std::function<void()>& f, const std::string& file, int line, const std::string& key,
                  const std::string& message_part) {
  try {
    f();
    ADD_FAILURE() << "no ConfigError; expected one about " << key << ": " << message_part;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file, file) << what;
    EXPECT_EQ(e.line, line) << what;
    EXPECT_EQ(e.key, key) << what;
    EXPECT_NE(what.find(message_part), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    const std::string prefix = line > 0 ? file + ":" + std::to_string(line) + ": " : file + ": ";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    if (!key.empty()) {
      EXPECT_NE(what.find(key), std::string::npos) << what;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << e.what();
  }
}

/// A YAML string → config, named "t.yaml" in messages.
ScenarioConfig load(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  return load_scenario_string(yaml, "t.yaml", overrides, "");
}

void expect_string_error(const std::string& yaml, int line, const std::string& key, const std::string& part,
                         const std::vector<std::string>& overrides = {}) {
  expect_error([&] { load(yaml, overrides); }, "t.yaml", line, key, part);
}

const char* const kMinimal = "duration: 5\ntrajectory:\n  type: linear\n";

void expect_nominal_robot(const RobotParams<double>& r) {
  EXPECT_EQ(r.chassis_mass, 17.0);
  EXPECT_EQ(r.chassis_inertia, 0.537);
  EXPECT_EQ(r.wheel_mass, 0.5);
  EXPECT_EQ(r.wheel_spin_inertia, 0.0023);
  EXPECT_EQ(r.wheel_diameter_inertia, 0.0012);
  EXPECT_EQ(r.wheel_radius, 0.095);
  EXPECT_EQ(r.half_track, 0.24);
  EXPECT_EQ(r.com_offset, 0.05);
}

void expect_robot_eq(const RobotParams<double>& a, const RobotParams<double>& b) {
  EXPECT_EQ(a.chassis_mass, b.chassis_mass);
  EXPECT_EQ(a.chassis_inertia, b.chassis_inertia);
  EXPECT_EQ(a.wheel_mass, b.wheel_mass);
  EXPECT_EQ(a.wheel_spin_inertia, b.wheel_spin_inertia);
  EXPECT_EQ(a.wheel_diameter_inertia, b.wheel_diameter_inertia);
  EXPECT_EQ(a.wheel_radius, b.wheel_radius);
  EXPECT_EQ(a.half_track, b.half_track);
  EXPECT_EQ(a.com_offset, b.com_offset);
  EXPECT_EQ(a.com_height, b.com_height);
  EXPECT_EQ(a.caster_offset, b.caster_offset);
  EXPECT_EQ(a.friction_coefficient, b.friction_coefficient);
}

/// The defaults the shipped files restate: nominal plant, default limits and PD.
void expect_common(const ScenarioConfig& c, double k_y) {
  EXPECT_EQ(c.control_period, 0.01);
  EXPECT_EQ(c.substeps, 10);
  expect_nominal_robot(c.robot);
  EXPECT_EQ(c.controller.type, "fixed");
  const auto& b = c.controller.backstepping;
  EXPECT_EQ(b.gains.k_x, 1.0);
  EXPECT_EQ(b.gains.k_y, k_y);
  EXPECT_EQ(b.gains.k_theta, 15.0);
  EXPECT_EQ(b.limits.v_max, 1.5);
  EXPECT_EQ(b.limits.omega_max, 4.0);
  EXPECT_EQ(b.limits.accel_max, 5.0);
  EXPECT_EQ(b.limits.alpha_max, 30.0);
  EXPECT_EQ(b.wheel_pd.kp, backstep::Vec2<double>(5, 5));
  EXPECT_EQ(b.wheel_pd.kd, backstep::Vec2<double>(0.02, 0.02));
  EXPECT_EQ(b.wheel_pd.derivative_filter, 0.02);
  EXPECT_EQ(b.wheel_pd.torque_max, 10.0);
  EXPECT_TRUE(b.wheel_pd.curvature_keeping);
  EXPECT_EQ(c.initial_velocity, backstep::Vec2<double>::Zero());
}

void expect_ideal_plant(const ScenarioConfig& c) {
  expect_robot_eq(c.plant.robot, c.robot);
  EXPECT_EQ(c.plant.friction.viscous, 0.0);
  EXPECT_EQ(c.plant.disturbance.bias, backstep::Vec2<double>::Zero());
  EXPECT_EQ(c.plant.disturbance.amplitude, backstep::Vec2<double>::Zero());
  EXPECT_EQ(c.plant.disturbance.frequency, 0.0);
}

}  // namespace

// ---------------------------------------------------------------------------
// The shipped files

TEST(ConfigLoader, RobotFileIsTheMathDefault) {
  expect_nominal_robot(backstep::io::load_robot(kConfigDir + "/robot.yaml"));
  expect_robot_eq(backstep::io::load_robot(kConfigDir + "/robot.yaml"), RobotParams<double>{});
}

// Each shipped file is the scenario the core defines in code
// (backstep::paper_scenario): the whole fixed-gain run is bit-identical.
TEST(ConfigLoader, ShippedFilesAreThePaperScenariosInCode) {
  for (const char* name : {"linear", "sinusoidal", "rectangular", "circular", "circular_mismatch"}) {
    backstep::ScenarioRun<double> from_file(load_scenario(scenario_path(name)));
    backstep::ScenarioRun<double> in_code(backstep::paper_scenario(name));
    from_file.simulation().run();
    in_code.simulation().run();
    const auto& a = from_file.simulation().log();
    const auto& b = in_code.simulation().log();
    ASSERT_EQ(a.size(), b.size()) << name;
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0]))) << name;
  }
}

TEST(ConfigLoader, Linear) {
  const ScenarioConfig c = load_scenario(scenario_path("linear"));
  EXPECT_EQ(c.name, "linear");
  EXPECT_EQ(c.duration, 20.0);
  EXPECT_EQ(c.initial_pose, backstep::Vec3<double>(0, 1, 0));
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::linear);
  EXPECT_EQ(c.trajectory.start, backstep::Vec2<double>(0, 0));
  EXPECT_EQ(c.trajectory.heading, double(EIGEN_PI / 4));
  EXPECT_EQ(c.trajectory.speed, 0.5);
  expect_common(c, 55);
  expect_ideal_plant(c);
}

TEST(ConfigLoader, Sinusoidal) {
  const ScenarioConfig c = load_scenario(scenario_path("sinusoidal"));
  EXPECT_EQ(c.name, "sinusoidal");
  EXPECT_EQ(c.duration, 30.0);
  EXPECT_EQ(c.initial_pose, backstep::Vec3<double>(0, 0, 0));
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::sinusoidal);
  EXPECT_EQ(c.trajectory.start, backstep::Vec2<double>(0, 0));
  EXPECT_EQ(c.trajectory.forward_speed, 0.5);
  EXPECT_EQ(c.trajectory.amplitude, 1.0);
  EXPECT_EQ(c.trajectory.angular_frequency, 0.5);
  expect_common(c, 55);
  expect_ideal_plant(c);
}

TEST(ConfigLoader, Rectangular) {
  const ScenarioConfig c = load_scenario(scenario_path("rectangular"));
  EXPECT_EQ(c.name, "rectangular");
  EXPECT_EQ(c.duration, 28.0);
  EXPECT_EQ(c.initial_pose, backstep::Vec3<double>(0, 1, 0));
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::rectangular);
  ASSERT_EQ(c.trajectory.corners.size(), 4u);
  EXPECT_EQ(c.trajectory.corners[0], backstep::Vec2<double>(0, 0));
  EXPECT_EQ(c.trajectory.corners[1], backstep::Vec2<double>(4, 0));
  EXPECT_EQ(c.trajectory.corners[2], backstep::Vec2<double>(4, 3));
  EXPECT_EQ(c.trajectory.corners[3], backstep::Vec2<double>(0, 3));
  EXPECT_TRUE(c.trajectory.closed);
  EXPECT_EQ(c.trajectory.speed, 0.5);
  expect_common(c, 65);
  expect_ideal_plant(c);
  // 14 m of perimeter at 0.5 m/s: the reference is back at the start at 28 s.
  const auto traj = backstep::make_trajectory<double>(c.trajectory);
  EXPECT_NEAR(traj->sample(28.0).pose[0], 0.0, 1e-12);
  EXPECT_NEAR(traj->sample(28.0).pose[1], 0.0, 1e-12);
}

TEST(ConfigLoader, Circular) {
  const ScenarioConfig c = load_scenario(scenario_path("circular"));
  EXPECT_EQ(c.name, "circular");
  EXPECT_EQ(c.duration, 40.0);
  EXPECT_EQ(c.initial_pose, backstep::Vec3<double>(0, 0, 0));
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::circular);
  EXPECT_EQ(c.trajectory.centre, backstep::Vec2<double>(0, 0));
  EXPECT_EQ(c.trajectory.radius, 1.5);
  EXPECT_EQ(c.trajectory.speed, 0.5);
  EXPECT_EQ(c.trajectory.start_angle, double(-EIGEN_PI / 2));
  EXPECT_EQ(c.trajectory.direction, 1);
  expect_common(c, 55);
  expect_ideal_plant(c);
  const auto traj = backstep::make_trajectory<double>(c.trajectory);
  EXPECT_NEAR(traj->sample(0).pose[0], 0.0, 1e-12);
  EXPECT_NEAR(traj->sample(0).pose[1], -1.5, 1e-12);
  EXPECT_GT(traj->sample(0).omega, 0.0);  // counter-clockwise
}

TEST(ConfigLoader, CircularMismatch) {
  const ScenarioConfig c = load_scenario(scenario_path("circular_mismatch"));
  const ScenarioConfig circ = load_scenario(scenario_path("circular"));
  EXPECT_EQ(c.name, "circular_mismatch");
  EXPECT_EQ(c.duration, circ.duration);
  EXPECT_EQ(c.initial_pose, circ.initial_pose);
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::circular);
  EXPECT_EQ(c.trajectory.radius, circ.trajectory.radius);
  EXPECT_EQ(c.trajectory.start_angle, circ.trajectory.start_angle);
  expect_common(c, 55);
  // The controller keeps the nominal robot; the plant is 30 % heavier and more inert.
  const RobotParams<double>& p = c.plant.robot;
  EXPECT_DOUBLE_EQ(p.chassis_mass, 17.0 * 1.3);
  EXPECT_DOUBLE_EQ(p.wheel_mass, 0.5 * 1.3);
  EXPECT_DOUBLE_EQ(p.chassis_inertia, 0.537 * 1.3);
  EXPECT_DOUBLE_EQ(p.wheel_spin_inertia, 0.0023 * 1.3);
  EXPECT_DOUBLE_EQ(p.wheel_diameter_inertia, 0.0012 * 1.3);
  EXPECT_EQ(p.wheel_radius, 0.095);
  EXPECT_EQ(p.half_track, 0.24);
  EXPECT_EQ(p.com_offset, 0.05);
  EXPECT_EQ(c.plant.friction.viscous, 0.05);
  EXPECT_EQ(c.plant.disturbance.bias, backstep::Vec2<double>(0.3, -0.2));
  EXPECT_EQ(c.plant.disturbance.amplitude, backstep::Vec2<double>(0.5, 0.5));
  EXPECT_EQ(c.plant.disturbance.frequency, 0.5);
  EXPECT_EQ(c.plant.disturbance.phase, backstep::Vec2<double>(0.0, 1.57));
}

TEST(ConfigLoader, EveryShippedScenarioBuildsAndRunsInDoubleAndFloat) {
  for (const char* name : {"linear", "sinusoidal", "rectangular", "circular", "circular_mismatch"}) {
    SCOPED_TRACE(name);
    ScenarioConfig c = load_scenario(scenario_path(name));
    c.duration = 1.0;  // a short run is enough to see it build and step
    backstep::ScenarioRun<double> d(c);
    EXPECT_EQ(d.simulation().run(), 0);
    backstep::ScenarioRun<float> f(c);
    EXPECT_EQ(f.simulation().run(), 0);
  }
}

TEST(ConfigLoader, DefaultsAreTheStructsAndNameIsTheFileStem) {
  const ScenarioConfig c = load(kMinimal);
  const ScenarioConfig d;
  EXPECT_EQ(c.name, "t");
  EXPECT_EQ(c.duration, 5.0);
  EXPECT_EQ(c.initial_pose, d.initial_pose);
  EXPECT_EQ(c.control_period, d.control_period);
  EXPECT_EQ(c.substeps, d.substeps);
  EXPECT_EQ(c.trajectory.heading, d.trajectory.heading);
  EXPECT_EQ(c.controller.backstepping.gains.k_y, d.controller.backstepping.gains.k_y);
  expect_robot_eq(c.robot, RobotParams<double>{});
  expect_ideal_plant(c);
}

TEST(ConfigLoader, InlineRobotScalarPairsAndInfiniteLimits) {
  const ScenarioConfig c = load(std::string(kMinimal) +
                                "robot: {chassis_mass: 20, half_track: 0.25}\n"
                                "plant:\n  robot: {chassis_mass: 22.1}\n"
                                "  disturbance: {bias: 0.3, amplitude: [0.1, 0.2]}\n"
                                "controller:\n  limits: {v_max: .inf}\n  wheel_pd: {kp: [3, 4], kd: 0.01}\n");
  EXPECT_EQ(c.robot.chassis_mass, 20.0);
  EXPECT_EQ(c.robot.half_track, 0.25);
  EXPECT_EQ(c.robot.wheel_mass, 0.5);
  EXPECT_EQ(c.plant.robot.chassis_mass, 22.1);  // the plant's own
  EXPECT_EQ(c.plant.robot.half_track, 0.25);    // the rest from the nominal robot
  EXPECT_EQ(c.plant.disturbance.bias, backstep::Vec2<double>(0.3, 0.3));
  EXPECT_EQ(c.plant.disturbance.amplitude, backstep::Vec2<double>(0.1, 0.2));
  EXPECT_TRUE(std::isinf(c.controller.backstepping.limits.v_max));
  EXPECT_EQ(c.controller.backstepping.wheel_pd.kp, backstep::Vec2<double>(3, 4));
  EXPECT_EQ(c.controller.backstepping.wheel_pd.kd, backstep::Vec2<double>(0.01, 0.01));
}

TEST(ConfigLoader, RobotPathIsRelativeToTheScenario) {
  TempDir dir;
  dir.file("robots/small.yaml", "robot:\n  chassis_mass: 9\n");
  const std::string scen = dir.file("scen/s.yaml", std::string(kMinimal) + "robot: ../robots/small.yaml\n");
  const ScenarioConfig c = load_scenario(scen);
  EXPECT_EQ(c.robot.chassis_mass, 9.0);
  EXPECT_EQ(c.plant.robot.chassis_mass, 9.0);
  EXPECT_EQ(c.robot.wheel_mass, 0.5);
  // load_scenario_string resolves against base_dir.
  const ScenarioConfig s = load_scenario_string(std::string(kMinimal) + "robot: ../robots/small.yaml\n", "x.yaml", {},
                                                dir.path() + "/scen");
  EXPECT_EQ(s.robot.chassis_mass, 9.0);
}

// ---------------------------------------------------------------------------
// Waypoints

TEST(ConfigLoader, InlineWaypoints) {
  const ScenarioConfig c = load(
      "duration: 3\ntrajectory:\n  type: waypoints\n  interpolation: linear\n"
      "  points: [[0, 0, 0], [1, 1, 0], [2.5, 1, 1]]\n");
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::waypoints);
  EXPECT_EQ(c.trajectory.interpolation, backstep::WaypointTrajectory<double>::Interpolation::linear);
  ASSERT_EQ(c.trajectory.waypoints.size(), 3u);
  EXPECT_EQ(c.trajectory.waypoints[2].t, 2.5);
  EXPECT_EQ(c.trajectory.waypoints[2].x, 1.0);
  EXPECT_EQ(c.trajectory.waypoints[2].y, 1.0);
  // cubic by default
  const ScenarioConfig d = load("duration: 3\ntrajectory: {type: waypoints, points: [[0, 0, 0], [1, 1, 0]]}\n");
  EXPECT_EQ(d.trajectory.interpolation, backstep::WaypointTrajectory<double>::Interpolation::cubic);
}

TEST(ConfigLoader, CsvWaypoints) {
  TempDir dir;
  dir.file("data/path.csv", "t,x,y\n# a comment\n0,0,0\n1.5, 1.0, -0.5\r\n3,2,0\n\n");
  const std::string scen =
      dir.file("s.yaml", "duration: 3\ntrajectory:\n  type: waypoints\n  csv: data/path.csv\n");
  const ScenarioConfig c = load_scenario(scen);
  ASSERT_EQ(c.trajectory.waypoints.size(), 3u);
  EXPECT_EQ(c.trajectory.waypoints[1].t, 1.5);
  EXPECT_EQ(c.trajectory.waypoints[1].x, 1.0);
  EXPECT_EQ(c.trajectory.waypoints[1].y, -0.5);
  EXPECT_EQ(c.trajectory.waypoints[2].t, 3.0);
  backstep::ScenarioRun<double> run(c);
  EXPECT_EQ(run.simulation().run(), 0);
}

TEST(ConfigErrors, CsvWaypointsMalformed) {
  TempDir dir;
  const std::string scen = dir.file("s.yaml", "duration: 3\ntrajectory:\n  type: waypoints\n  csv: w.csv\n");
  const std::string csv = dir.path() + "/w.csv";
  const auto with = [&](const std::string& text) {
    dir.file("w.csv", text);
    return [&scen] { load_scenario(scen); };
  };
  expect_error(with("a,b,c\n0,0,0\n1,1,1\n"), csv, 1, "trajectory.csv", "expected the header line t,x,y");
  expect_error(with("t,x,y\n0,0,0\n1,1\n"), csv, 3, "trajectory.csv", "expected 3 comma-separated numbers");
  expect_error(with("t,x,y\n0,0,0\n1,one,1\n"), csv, 3, "trajectory.csv", "column x = 'one': expected a finite number");
  expect_error(with("t,x,y\n0,0,0\n2,1,1\n2,2,2\n"), csv, 4, "trajectory.csv", "times must increase strictly");
  expect_error(with("t,x,y\n0,0,0\n"), csv, 2, "trajectory.csv", "at least 2 waypoint rows");
  expect_error(with(""), csv, 1, "trajectory.csv", "empty CSV file");
  fs::remove(csv);
  expect_error([&] { load_scenario(scen); }, scen, 4, "trajectory.csv", "cannot read");
}

TEST(ConfigErrors, WaypointsInline) {
  expect_string_error("duration: 3\ntrajectory:\n  type: waypoints\n  points:\n    - [0, 0, 0]\n    - [0, 1, 1]\n", 6,
                      "trajectory.points", "trajectory.points[1]: t = 0 s is not after");
  expect_string_error("duration: 3\ntrajectory:\n  type: waypoints\n  points: [[0, 0], [1, 1]]\n", 4,
                      "trajectory.points", "trajectory.points[0]: expected a list of 3 numbers [s, m, m]");
  expect_string_error("duration: 3\ntrajectory:\n  type: waypoints\n", 2, "trajectory.points",
                      "required when trajectory.type is waypoints");
  expect_string_error("duration: 3\ntrajectory:\n  type: waypoints\n  points: [[0, 0, 0], [1, 1, 1]]\n  csv: w.csv\n",
                      5, "trajectory.csv", "not both");
}

// ---------------------------------------------------------------------------
// Error classes: one clear message each, located

TEST(ConfigErrors, MissingRequiredKey) {
  expect_string_error("trajectory:\n  type: linear\n", 1, "duration", "duration: required key missing");
  expect_string_error("duration: 5\ntrajectory:\n  speed: 1\n", 2, "trajectory.type",
                      "trajectory.type: required key missing");
}

TEST(ConfigErrors, WrongType) {
  expect_string_error("duration: abc\ntrajectory: {type: linear}\n", 1, "duration",
                      "duration = abc: expected a number > 0 [s], got a string");
  expect_string_error("duration: \"5\"\ntrajectory: {type: linear}\n", 1, "duration", "got a quoted string");
  expect_string_error(std::string(kMinimal) + "initial_pose: {x: 1}\n", 4, "initial_pose",
                      "initial_pose: expected a list of 3 numbers [m, m, rad], got a map");
  expect_string_error(std::string(kMinimal) + "initial_pose: [0, 1]\n", 4, "initial_pose", "got a list of 2");
  expect_string_error(std::string(kMinimal) + "initial_pose: [0, x, 1]\n", 4, "initial_pose",
                      "initial_pose[1] = x: expected a finite number [m]");
  expect_string_error(std::string(kMinimal) + "simulation: {substeps: 2.5}\n", 4, "simulation.substeps",
                      "expected an integer in [1, 10000]");
  expect_string_error(std::string(kMinimal) + "controller:\n  wheel_pd:\n    curvature_keeping: 1\n", 6,
                      "controller.wheel_pd.curvature_keeping", "expected true or false");
  expect_string_error(std::string(kMinimal) + "controller:\n  gains: 5\n", 5, "controller.gains",
                      "controller.gains = 5: expected a map of k_x, k_y, k_theta");
  expect_string_error(std::string(kMinimal) + "duration_x: 1\n", 4, "duration_x", "unknown key");
  expect_string_error("duration: 5\ntrajectory: {type: line}\n", 2, "trajectory.type",
                      "trajectory.type = line: expected one of linear, sinusoidal, rectangular, circular, waypoints");
}

TEST(ConfigErrors, OutOfRangeWithUnit) {
  try {
    load("duration: 20\ntrajectory:\n  type: linear\ncontroller:\n  gains:\n    k_y: -3\n");
    FAIL() << "accepted k_y = -3";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "t.yaml:6: controller.gains.k_y = -3: expected a number > 0 [1/m^2]");
    EXPECT_EQ(e.file, "t.yaml");
    EXPECT_EQ(e.line, 6);
    EXPECT_EQ(e.key, "controller.gains.k_y");
  }
  expect_string_error(std::string(kMinimal) + "controller: {limits: {omega_max: 0}}\n", 4,
                      "controller.limits.omega_max", "expected a number > 0 or .inf (no limit) [rad/s]");
  expect_string_error(std::string(kMinimal) + "plant: {disturbance: {amplitude: [0.1, -1]}}\n", 4,
                      "plant.disturbance.amplitude", "plant.disturbance.amplitude[1] = -1: expected a number >= 0 [N m]");
  expect_string_error(std::string(kMinimal) + "trajectory_x: 1\n", 4, "trajectory_x", "unknown key");
  expect_string_error("duration: 5\ntrajectory: {type: circular, direction: 2}\n", 2, "trajectory.direction",
                      "expected an integer +1 (counter-clockwise) or -1 (clockwise)");
  expect_string_error("duration: .nan\ntrajectory: {type: linear}\n", 1, "duration", "expected a number > 0");
}

TEST(ConfigErrors, CoreValidatorsReportTheKeysLine) {
  // Cross-field: a wheel cannot spin with more inertia than its two diameters.
  expect_string_error(std::string(kMinimal) + "robot:\n  chassis_mass: 17\n  wheel_spin_inertia: 0.01\n", 6,
                      "robot.wheel_spin_inertia", "expected <= 2 * robot.wheel_diameter_inertia");
  // Shorter than one control period.
  expect_string_error("duration: 0.001\ntrajectory: {type: linear}\n", 1, "duration",
                      "expected >= simulation.control_period");
  // The plant made impossible by a scale: the scale's line.
  expect_string_error(std::string(kMinimal) + "plant:\n  inertia_scale: 3\n", 5, "plant.robot.wheel_spin_inertia",
                      "plant.robot.wheel_spin_inertia = 0.0069");
  expect_string_error("duration: 5\ntrajectory:\n  type: rectangular\n  corners: [[0, 0], [1, 0], [1, 0]]\n", 4,
                      "trajectory.corners", "consecutive corners must differ");
}

TEST(ConfigErrors, UnknownKeyWithSuggestion) {
  expect_string_error(std::string(kMinimal) + "controller:\n  gains:\n    ky: 3\n", 6, "controller.gains.ky",
                      "controller.gains.ky: unknown key; did you mean controller.gains.k_y?");
  expect_string_error(std::string(kMinimal) + "controller:\n  kp: 3\n", 5, "controller.kp",
                      "did you mean controller.wheel_pd.kp?");
  expect_string_error("duration: 5\ntrajectory: {type: circular, center: [0, 0]}\n", 2, "trajectory.center",
                      "did you mean trajectory.centre?");
  expect_string_error(std::string(kMinimal) + "plant: {robot: {chasis_mass: 3}}\n", 4, "plant.robot.chasis_mass",
                      "did you mean plant.robot.chassis_mass?");
  expect_string_error(std::string(kMinimal) + "zzz: 3\n", 4, "zzz", "unknown key; the top level takes: name, duration");
}

TEST(ConfigErrors, KeyNotUsedByTheTrajectoryType) {
  expect_string_error("duration: 5\ntrajectory:\n  type: linear\n  radius: 2\n", 4, "trajectory.radius",
                      "trajectory.radius: not used when trajectory.type is linear (only for circular)");
}

TEST(ConfigErrors, EmptyFile) {
  expect_string_error("", 1, "", "empty file");
  expect_string_error("# only a comment\n", 1, "", "empty file");
  expect_string_error("just a string\n", 1, "", "expected a map of scenario keys at the top level, got a string");
}

TEST(ConfigErrors, NotYaml) {
  expect_string_error("duration: 5\ntrajectory: [1, 2\n", 3, "", "not valid YAML");
  expect_string_error("a: 1\n  b: 2\n", 2, "", "not valid YAML: illegal map value");
}

TEST(ConfigErrors, DuplicateKey) {
  expect_string_error("duration: 5\ntrajectory:\n  type: linear\nduration: 6\n", 4, "duration",
                      "duration: duplicate key (first given at line 1)");
  expect_string_error("duration: 5\ntrajectory: {type: linear, speed: 1, speed: 2}\n", 2, "trajectory.speed",
                      "duplicate key");
}

TEST(ConfigAliases, SmallAliasesAreCopies) {
  const ScenarioConfig c = load(std::string(kMinimal) +
                                "robot: &r {chassis_mass: 18, half_track: 0.25}\nplant: {robot: *r}\n");
  EXPECT_EQ(c.robot.chassis_mass, 18.0);
  EXPECT_EQ(c.plant.robot.chassis_mass, 18.0);
  EXPECT_EQ(c.plant.robot.half_track, 0.25);
}

// tests/fuzz/corpus/config/alias_bomb.yaml: ten anchors of ten references,
// 10^9 values once every alias is copied. Loaded in a child process whose
// address space is capped at 512 MiB (not under AddressSanitizer, which
// reserves terabytes), so a loader without the cap fails here with
// bad_alloc in a second instead of taking the machine's memory.
// GCC says it is under AddressSanitizer with __SANITIZE_ADDRESS__, Clang with
// __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define BACKSTEP_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BACKSTEP_TEST_UNDER_ASAN 1
#endif
#endif

TEST(ConfigAliases, AliasBombFailsFastInLittleMemory) {
  const std::string path = backstep::test::source_dir() + "/tests/fuzz/corpus/config/alias_bomb.yaml";
  const auto load_in_little_memory = [&path] {
#if !defined(BACKSTEP_TEST_UNDER_ASAN)
    const rlim_t cap = rlim_t(512) << 20;
    const rlimit limit{cap, cap};
    if (setrlimit(RLIMIT_AS, &limit) != 0) std::_Exit(3);
#endif
    try {
      load_scenario(path);
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      std::_Exit(0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "not a ConfigError: %s\n", e.what());
      std::_Exit(2);
    }
    std::_Exit(1);
  };
  // The file and the line of one of the bomb's keys (lines 3-12), the key
  // path into the copies and the limit.
  EXPECT_EXIT(load_in_little_memory(), ::testing::ExitedWithCode(0),
              "alias_bomb\\.yaml:([3-9]|1[0-2]): [a-j](\\[[0-9]\\])+: the document expands to more than [0-9]+ "
              "values \\(each YAML alias expands to a copy");
}

/// Load `yaml`, expect the nesting cap's error at or after `min_line`, about
/// a key under `key_prefix`.
void expect_too_deep(const std::string& yaml, int min_line, const std::string& key_prefix) {
  try {
    load(yaml);
    ADD_FAILURE() << "loaded a document nested 100 levels deep";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("levels deep"), std::string::npos) << what;
    EXPECT_GE(e.line, min_line) << what;
    EXPECT_EQ(e.key.rfind(key_prefix, 0), 0u) << what;
    EXPECT_EQ(what.rfind("t.yaml:" + std::to_string(e.line) + ": ", 0), 0u) << what;
    // The key keeps the whole path; the message shows only its start.
    EXPECT_GT(e.key.size(), 48u) << what;
    EXPECT_NE(what.find("...: "), std::string::npos) << what;
    EXPECT_EQ(what.find(e.key), std::string::npos) << what;
  }
}

TEST(ConfigAliases, NestingIsCapped) {
  // A chain of anchors nests one level deeper per anchor than the text shows.
  std::string chain = std::string(kMinimal) + "x0: &x0 1\n";
  for (int i = 1; i <= 100; ++i)
    chain += "x" + std::to_string(i) + ": &x" + std::to_string(i) + " [*x" + std::to_string(i - 1) + "]\n";
  expect_too_deep(chain, 5, "x");
  // And plainly written nesting, 100 lists deep.
  expect_too_deep(std::string(kMinimal) + "x: " + std::string(100, '[') + std::string(100, ']') + "\n", 4, "x[0]");
}

TEST(ConfigErrors, MissingFiles) {
  expect_error([] { load_scenario("/nonexistent/backstep/x.yaml"); }, "/nonexistent/backstep/x.yaml", 0, "",
               "cannot read scenario file: No such file or directory");
  TempDir dir;
  const std::string scen = dir.file("s.yaml", std::string(kMinimal) + "robot: ../no_robot.yaml\n");
  expect_error([&] { load_scenario(scen); }, scen, 4, "robot", "cannot read robot file");
  // A robot file with keys outside `robot:`
  dir.file("r.yaml", "chassis_mass: 3\n");
  const std::string scen2 = dir.file("s2.yaml", std::string(kMinimal) + "robot: r.yaml\n");
  expect_error([&] { load_scenario(scen2); }, dir.path() + "/r.yaml", 1, "chassis_mass",
               "did you mean robot.chassis_mass?");
  // An unknown key inside a robot file is reported in the robot file.
  dir.file("r3.yaml", "robot:\n  wheel_mas: 3\n");
  const std::string scen3 = dir.file("s3.yaml", std::string(kMinimal) + "robot: r3.yaml\n");
  expect_error([&] { load_scenario(scen3); }, dir.path() + "/r3.yaml", 2, "robot.wheel_mas",
               "did you mean robot.wheel_mass?");
}

// ---------------------------------------------------------------------------
// --set overrides

TEST(ConfigOverrides, ApplyBeforeValidation) {
  const std::string lin = scenario_path("linear");
  const ScenarioConfig c = load_scenario(lin, {"controller.gains.k_y=5", "initial_pose=[0,2,0]",
                                               "plant.robot.chassis_mass=22", "simulation.substeps=4"});
  EXPECT_EQ(c.controller.backstepping.gains.k_y, 5.0);
  EXPECT_EQ(c.controller.backstepping.gains.k_x, 1.0);
  EXPECT_EQ(c.initial_pose, backstep::Vec3<double>(0, 2, 0));
  EXPECT_EQ(c.plant.robot.chassis_mass, 22.0);
  EXPECT_EQ(c.robot.chassis_mass, 17.0);  // the nominal model keeps the file's value
  EXPECT_EQ(c.substeps, 4);
  // Into the robot file the scenario points at.
  EXPECT_EQ(load_scenario(lin, {"robot.half_track=0.3"}).robot.half_track, 0.3);
  // The last override wins.
  EXPECT_EQ(load_scenario(lin, {"duration=3", "duration=4"}).duration, 4.0);
  // A map value replaces the whole section.
  const ScenarioConfig m = load_scenario(lin, {"controller.gains={k_y: 7}"});
  EXPECT_EQ(m.controller.backstepping.gains.k_y, 7.0);
  EXPECT_EQ(m.controller.backstepping.gains.k_theta, 15.0);  // the struct's default
  // Into a section the file does not have.
  EXPECT_EQ(load_scenario(lin, {"plant.friction.viscous=0.1"}).plant.friction.viscous, 0.1);
}

TEST(ConfigOverrides, SwitchingTheTrajectoryTypeIgnoresTheFilesShapeKeys) {
  const ScenarioConfig c = load_scenario(scenario_path("linear"), {"trajectory.type=circular", "trajectory.radius=2"});
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::circular);
  EXPECT_EQ(c.trajectory.radius, 2.0);
  EXPECT_EQ(c.trajectory.speed, 0.5);  // shared by both shapes: kept
}

TEST(ConfigOverrides, BadOverridesNameTheOverride) {
  const std::string lin = scenario_path("linear");
  const auto with = [&](std::string o) { return [lin, o] { load_scenario(lin, {o}); }; };
  expect_error(with("controller.gains.k_y=-3"), "--set", 0, "controller.gains.k_y",
               "controller.gains.k_y = -3: expected a number > 0 [1/m^2]");
  expect_error(with("controller.gains.ky=3"), "--set", 0, "controller.gains.ky", "did you mean controller.gains.k_y?");
  expect_error(with("controller.gains.k_y=[1"), "--set", 0, "controller.gains.k_y", "not valid YAML");
  expect_error(with("controller.gains.k_y"), "--set", 0, "", "expected KEY=VALUE");
  expect_error(with("a..b=1"), "--set", 0, "a..b", "is not a key path");
  expect_error(with("duration.x=1"), "--set", 0, "duration.x", "cannot set a key inside duration");
  expect_error(with("trajectory.radius=2"), "--set", 0, "trajectory.radius", "not used when trajectory.type is linear");
  expect_error(with("plant.robot.wheel_mass=abc"), "--set", 0, "plant.robot.wheel_mass",
               "expected a number > 0 [kg], got a string");
  expect_error(with("robot=/nonexistent/robot.yaml"), "--set", 0, "robot", "cannot read robot file");
  expect_error(with("controller.type=neural"), "--set", 0, "controller.type", "expected one of fixed");
}

TEST(ConfigOverrides, TheCallerNamesTheOverrides) {
  // From Python they are the `overrides=` argument, and their errors say so.
  const std::string lin = scenario_path("linear");
  expect_error([&] { load_scenario(lin, {"controller.gains.ky=3"}, "overrides"); }, "overrides", 0,
               "controller.gains.ky", "did you mean controller.gains.k_y?");
  expect_error([&] { load_scenario_string("name: s\n", "t.yaml", {"duration=-1"}, "", "overrides"); }, "overrides",
               0, "duration", "duration = -1: expected");
  expect_error([&] { load_scenario(lin, {"noequals"}, "overrides"); }, "overrides", 0, "", "expected KEY=VALUE");
  // An override whatever its name, even the file's own: switching the trajectory type still
  // ignores the file's shape keys (provenance is a flag, not a name).
  const ScenarioConfig c = load_scenario(lin, {"trajectory.type=circular", "trajectory.radius=2"}, lin);
  EXPECT_EQ(c.trajectory.type, TrajectoryConfig::Type::circular);
  EXPECT_EQ(c.trajectory.radius, 2.0);
}

// ---------------------------------------------------------------------------
// The key table is the documentation

TEST(ConfigKeys, EveryKeyIsDocumentedInTheReadme) {
  std::ifstream in(kConfigDir + "/README.md");
  ASSERT_TRUE(in) << "config/README.md missing";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string readme = ss.str();
  for (const auto& k : backstep::io::scenario_keys())
    EXPECT_NE(readme.find("`" + k.path + "`"), std::string::npos) << k.path << " is not in config/README.md";
  EXPECT_NE(backstep::io::format_key_table(true).find("| `controller.gains.k_y` | number | 1/m^2 | 55 | > 0 |"),
            std::string::npos);
}

TEST(ConfigKeys, EveryKeyLoadsFromItsDocumentedDefault) {
  // Setting every key that applies to a line to its documented default (as
  // --set) loads, and changes nothing: the table's defaults are the structs'.
  std::vector<std::string> overrides;
  for (const auto& k : backstep::io::scenario_keys()) {
    if (k.required || k.path == "robot" || k.path == "name" || k.path.rfind("plant.robot.", 0) == 0) continue;
    if (k.type == "path") continue;  // a file name has no default value to write
    if (!k.applies_to.empty() && k.applies_to.find("linear") == std::string::npos) continue;
    overrides.push_back(k.path + "=" + k.default_value);
  }
  ASSERT_GT(overrides.size(), 30u);
  const ScenarioConfig c = load(kMinimal, overrides);
  const ScenarioConfig d;
  EXPECT_EQ(c.initial_pose, d.initial_pose);
  EXPECT_EQ(c.control_period, d.control_period);
  EXPECT_EQ(c.trajectory.heading, d.trajectory.heading);
  EXPECT_EQ(c.controller.backstepping.gains.k_theta, d.controller.backstepping.gains.k_theta);
  EXPECT_EQ(c.controller.backstepping.wheel_pd.kd, d.controller.backstepping.wheel_pd.kd);
  expect_robot_eq(c.robot, RobotParams<double>{});
  expect_ideal_plant(c);
}

// ---------------------------------------------------------------------------
// Output: log.csv and metrics.json

TEST(ConfigOutput, LogCsvHeaderRowsAndRoundTrip) {
  ScenarioConfig c = load_scenario(scenario_path("circular_mismatch"));
  c.duration = 0.5;
  backstep::ScenarioRun<double> run(c);
  run.simulation().run();
  const auto& log = run.simulation().log();
  TempDir dir;
  const std::string path = dir.path() + "/log.csv";
  backstep::io::write_log_csv(path, log);
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  std::string header;
  for (const char* n : backstep::kLogColumnNames) header += (header.empty() ? "" : ",") + std::string(n);
  EXPECT_EQ(line, header);
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(rows, log.size());
    const double* expected = &log[rows].t;
    std::stringstream fields(line);
    std::string f;
    int col = 0;
    while (std::getline(fields, f, ',')) {
      ASSERT_LT(col, backstep::kLogColumns);
      EXPECT_EQ(std::strtod(f.c_str(), nullptr), expected[col]) << "row " << rows << " column " << col;  // bit-exact
      char printf_form[40];
      std::snprintf(printf_form, sizeof printf_form, "%.17g", expected[col]);
      EXPECT_EQ(f, printf_form);
      ++col;
    }
    EXPECT_EQ(col, backstep::kLogColumns);
    ++rows;
  }
  EXPECT_EQ(rows, 50u);
}

TEST(ConfigOutput, LogCsvFloatAndErrors) {
  ScenarioConfig c = load_scenario(scenario_path("linear"));
  c.duration = 0.1;
  backstep::ScenarioRun<float> run(c);
  run.simulation().run();
  TempDir dir;
  backstep::io::write_log_csv(dir.path() + "/f.csv", run.simulation().log());
  std::ifstream in(dir.path() + "/f.csv");
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  EXPECT_EQ(line.rfind("0,0,1,0,", 0), 0u) << line;
  EXPECT_THROW(backstep::io::write_log_csv("/nonexistent/dir/log.csv", run.simulation().log()), std::runtime_error);
  EXPECT_THROW(backstep::io::write_metrics_json("/nonexistent/dir/m.json", backstep::Metrics{}, {}),
               std::runtime_error);
}

TEST(ConfigOutput, MetricsJsonKeysUnitsAndNullReachTime) {
  backstep::Metrics m;
  m.position_iae = 1.25;
  m.torque_max = 4.5;
  m.samples = 100;  // reach_time stays NaN: never settled
  backstep::io::RunInfo info{"linear", "fixed", "double", 0.01, 3};
  const auto j = nlohmann::json::parse(backstep::io::metrics_to_json(m, info));
  EXPECT_EQ(j.at("scenario"), "linear");
  EXPECT_EQ(j.at("controller"), "fixed");
  EXPECT_EQ(j.at("faults"), 3);
  const auto& mj = j.at("metrics");
  for (const char* k :
       {"position_iae_m_s", "position_ise_m2_s", "position_rms_m", "position_max_m", "position_steady_state_rms_m",
        "position_steady_state_max_m", "heading_iae_rad_s", "heading_ise_rad2_s", "heading_rms_rad", "heading_max_rad",
        "heading_steady_state_rms_rad", "reach_time_s", "reach_threshold_m", "angular_acceleration_integral_rad2_s3",
        "linear_acceleration_integral_m2_s3", "omega_command_total_variation_rad_s", "control_effort_n2m2_s",
        "torque_max_n_m", "saturated_fraction", "duration_s", "samples"})
    EXPECT_TRUE(mj.contains(k)) << k;
  EXPECT_TRUE(mj.at("reach_time_s").is_null());
  EXPECT_EQ(mj.at("position_iae_m_s"), 1.25);
  EXPECT_EQ(mj.at("torque_max_n_m"), 4.5);
  EXPECT_EQ(mj.at("samples"), 100);
  m.reach_time = 2.5;
  EXPECT_EQ(nlohmann::json::parse(backstep::io::metrics_to_json(m, info, -1)).at("metrics").at("reach_time_s"), 2.5);
}
