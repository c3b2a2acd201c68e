// The `backstep` command, run as a user would: through the shell, into a
// temporary directory. Output files, exit codes and one-line error messages.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "backstep/scenario.hpp"
#include "backstep/simulation.hpp"
#include "support/test_paths.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kCli = backstep::test::cli_path();
const std::string kScenarios = backstep::test::source_dir() + "/config/scenarios";

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Result {
  int code = -1;
  std::string out, err;
};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::temp_directory_path() / ("backstep_cli_test_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(counter++));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  /// Run `backstep ARGS` (ARGS already shell-quoted where needed).
  Result run(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = quote(kCli) + " " + args + " >" + quote(out.string()) + " 2>" + quote(err.string());
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read(out);
    r.err = read(err);
    return r;
  }

  /// A bad input: exit code `code`, one line on stderr naming the problem, nothing else.
  void expect_failure(const std::string& args, int code, const std::string& part) const {
    SCOPED_TRACE(args);
    const Result r = run(args);
    EXPECT_EQ(r.code, code) << r.err;
    EXPECT_EQ(r.err.rfind("backstep: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(part), std::string::npos) << r.err;
  }

  std::string scenario(const std::string& name) const { return quote(kScenarios + "/" + name + ".yaml"); }
  std::string out(const std::string& name = "out") const { return quote((dir_ / name).string()); }
  std::string file(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return quote((dir_ / name).string());
  }

  /// The CSV as rows of fields (header included).
  std::vector<std::vector<std::string>> csv(const fs::path& p) const {
    std::vector<std::vector<std::string>> rows;
    std::ifstream in(p);
    std::string line;
    while (std::getline(in, line)) {
      std::vector<std::string> fields;
      std::stringstream ss(line);
      std::string f;
      while (std::getline(ss, f, ',')) fields.push_back(f);
      rows.push_back(fields);
    }
    return rows;
  }

  fs::path dir_;
};

std::vector<std::string> header_names() {
  return {backstep::kLogColumnNames.begin(), backstep::kLogColumnNames.end()};
}

}  // namespace

TEST_F(Cli, RunWritesTheLogAndTheMetrics) {
  const Result r = run("run " + scenario("linear") + " --out " + out());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  // The one-line summary.
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  for (const char* part : {"linear", "position IAE", "steady-state RMS", "reach time", "max |tau|"})
    EXPECT_NE(r.out.find(part), std::string::npos) << r.out;

  const auto rows = csv(dir_ / "out" / "log.csv");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows[0], header_names());
  EXPECT_EQ(rows.size(), 1u + 2000u);  // duration 20 s / T 0.01 s
  for (std::size_t i = 1; i < rows.size(); ++i) ASSERT_EQ(rows[i].size(), std::size_t(backstep::kLogColumns));
  EXPECT_EQ(std::stod(rows[1][0]), 0.0);
  EXPECT_DOUBLE_EQ(std::stod(rows.back()[0]), 19.99);

  const auto j = nlohmann::json::parse(read(dir_ / "out" / "metrics.json"));
  EXPECT_EQ(j.at("scenario"), "linear");
  EXPECT_EQ(j.at("controller"), "fixed");
  EXPECT_EQ(j.at("faults"), 0);
  const auto& m = j.at("metrics");
  for (const char* k : {"position_iae_m_s", "position_ise_m2_s", "position_rms_m", "position_max_m",
                        "position_steady_state_rms_m", "position_steady_state_max_m", "heading_iae_rad_s", "reach_time_s", "reach_threshold_m",
                        "angular_acceleration_integral_rad2_s3", "linear_acceleration_integral_m2_s3",
                        "omega_command_total_variation_rad_s", "control_effort_n2m2_s", "torque_max_n_m",
                        "saturated_fraction", "duration_s", "samples"})
    EXPECT_TRUE(m.contains(k)) << k;
  EXPECT_EQ(m.at("samples"), 2000);
  EXPECT_DOUBLE_EQ(m.at("duration_s").get<double>(), 20.0);
  EXPECT_GT(m.at("position_iae_m_s").get<double>(), 0.0);
  EXPECT_LT(m.at("position_steady_state_rms_m").get<double>(), 0.01);  // it tracks the line
}

TEST_F(Cli, SetChangesTheGainsColumn) {
  const Result r = run("run " + scenario("linear") + " --set controller.gains.k_y=5 --set duration=2 --out " + out());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = csv(dir_ / "out" / "log.csv");
  ASSERT_EQ(rows.size(), 1u + 200u);
  const auto k_y = std::find(rows[0].begin(), rows[0].end(), "k_y") - rows[0].begin();
  ASSERT_LT(k_y, backstep::kLogColumns);
  for (std::size_t i = 1; i < rows.size(); ++i) ASSERT_EQ(rows[i][std::size_t(k_y)], "5") << "row " << i;
}

TEST_F(Cli, FloatAndControllerOptions) {
  const Result r = run("run " + scenario("circular_mismatch") + " --float --controller fixed --set duration=1 --out " +
                       out());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("float"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(read(dir_ / "out" / "metrics.json"));
  EXPECT_EQ(j.at("scalar"), "float");
  EXPECT_EQ(csv(dir_ / "out" / "log.csv").size(), 1u + 100u);
}

TEST_F(Cli, Demo) {
  const Result r = run("demo --config-dir " + quote(backstep::test::source_dir() + "/config") + " --out " + out());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* part : {"scenario", "position IAE [m s]", "steady-state RMS [m]", "reach time [s]",
                           "max |tau| [N m]", "heading IAE [rad s]", "linear", "sinusoidal", "rectangular",
                           "circular"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << "\n" << r.out;
  for (const char* s : {"linear", "sinusoidal", "rectangular", "circular"}) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "out" / s / "log.csv")) << s;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "out" / s / "metrics.json")) << s;
  }
}

TEST_F(Cli, HelpAndKeys) {
  Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* part : {"run", "demo", "keys", "fixed", "config/README.md"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << "\n" << r.out;
  r = run("run --help");
  EXPECT_EQ(r.code, 0);
  for (const char* part : {"--set", "controller.gains.k_y=5", "--controller", "--out", "--float", "fixed"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << "\n" << r.out;
  r = run("demo --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--config-dir"), std::string::npos);
  r = run("keys");
  EXPECT_EQ(r.code, 0);
  for (const char* key : {"duration", "controller.gains.k_y", "plant.robot.chassis_mass", "trajectory.csv"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  r = run("keys --markdown");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("| `controller.gains.k_y` |"), std::string::npos);
}

TEST_F(Cli, BadInputGivesOneLineAndAnExitCode) {
  const std::string lin = scenario("linear");
  // usage
  expect_failure("", 2, "a command is required");
  expect_failure("frobnicate", 2, "unknown command 'frobnicate'");
  expect_failure("run " + lin, 2, "--out is required");
  expect_failure("run " + lin + " --out " + out() + " --bogus", 2, "--bogus");
  // configuration
  expect_failure("run " + quote((dir_ / "missing.yaml").string()) + " --out " + out(), 2,
                 "missing.yaml: cannot read scenario file");
  expect_failure("run " + file("bad.yaml", "duration: [1, 2\n") + " --out " + out(), 2, "bad.yaml:2: not valid YAML");
  expect_failure("run " + file("dup.yaml", "duration: 1\nduration: 2\n") + " --out " + out(), 2,
                 "dup.yaml:2: duration: duplicate key");
  expect_failure("run " + file("empty.yaml", "") + " --out " + out(), 2, "empty.yaml:1: empty file");
  expect_failure("run " + lin + " --set controller.gains.ky=3 --out " + out(), 2,
                 "--set: controller.gains.ky: unknown key; did you mean controller.gains.k_y?");
  expect_failure("run " + lin + " --set controller.gains.k_y=-3 --out " + out(), 2,
                 "controller.gains.k_y = -3: expected a number > 0 [1/m^2]");
  expect_failure("run " + lin + " --set noequals --out " + out(), 2, "expected KEY=VALUE");
  expect_failure("run " + lin + " --set robot.wheel_spin_inertia=0.01 --out " + out(), 2,
                 "robot.wheel_spin_inertia = 0.01: expected <= 2 * robot.wheel_diameter_inertia");
  expect_failure("run " + lin + " --controller neural --out " + out(), 2,
                 "--controller neural: unknown controller; expected one of: fixed");
  // an output directory that cannot be made: a path through a regular file
  const std::string blocker = file("blocker", "x");
  expect_failure("run " + lin + " --out " + quote((dir_ / "blocker" / "sub").string()), 2, "--out");
  expect_failure("run " + lin + " --out " + blocker, 2, "--out");
  expect_failure("demo --config-dir " + out("nowhere"), 2, "--config-dir");
  // Nothing was written for the failed runs.
  EXPECT_FALSE(fs::exists(dir_ / "out" / "log.csv"));
}

TEST_F(Cli, RuntimeFailureIsExitCodeOne) {
  // The log of 10^9 control periods (192 GB) does not fit: a runtime failure, not a crash.
  Result r = run("run " + scenario("linear") + " --set duration=1e7 --out " + out());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("backstep: error: out of memory", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // log.csv cannot be written (a directory is in the way) after the run.
  fs::create_directories(dir_ / "out" / "log.csv");
  r = run("run " + scenario("linear") + " --set duration=1 --out " + out());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("backstep: error: cannot write ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("log.csv"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// `identify` writes the direct model's weights; adaptive-nn started from
// them runs exactly as adaptive-nn pre-training itself on the same plant.
TEST_F(Cli, IdentifyWritesWeightsThatAdaptiveNnStartsFrom) {
  const std::string scenario = quote(kScenarios + "/circular_mismatch.yaml");
  const fs::path weights = dir_ / "model" / "nn.txt";
  const Result id = run("identify " + scenario + " --out " + quote(weights.string()));
  ASSERT_EQ(id.code, 0) << id.err;
  EXPECT_NE(id.out.find("12000 samples"), std::string::npos) << id.out;
  const std::string text = read(weights);
  EXPECT_EQ(text.rfind("backstep-sigmoidnet 1\n4 10 3 linear\n", 0), 0u) << text.substr(0, 80);
  const std::string short_run = " --set duration=5 --controller adaptive-nn";
  const Result a = run("run " + scenario + short_run + " --set controller.direct_model.weights=" +
                       quote(weights.string()) + " --out " + quote((dir_ / "a").string()));
  const Result b = run("run " + scenario + short_run + " --out " + quote((dir_ / "b").string()));
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(read(dir_ / "a" / "log.csv"), read(dir_ / "b" / "log.csv"));
  // A damaged weights file is a configuration error naming the key.
  std::ofstream(dir_ / "bad.txt") << "backstep-sigmoidnet 1\n4 8 3 linear\n";
  expect_failure("run " + scenario + short_run + " --set controller.direct_model.weights=" +
                     quote((dir_ / "bad.txt").string()) + " --out " + quote((dir_ / "c").string()),
                 2, "controller.direct_model.weights");
}
