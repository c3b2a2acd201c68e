// The `backstep` command: run a scenario file, the paper's demo, or print
// the key table. Exit codes: 0 ok, 1 runtime failure, 2 usage or
// configuration error; every error is one line `backstep: error: ...` on
// stderr, and no exception escapes main.
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "backstep/scenario.hpp"
#include "backstep/sigmoid_net_text.hpp"
#include "backstep_io/config_loader.hpp"
#include "backstep_io/output.hpp"

namespace {

namespace fs = std::filesystem;
using backstep::Metrics;
using backstep::ScenarioConfig;

/// A usage or configuration error: exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const char* const kScenarios[] = {"linear", "sinusoidal", "rectangular", "circular"};

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string one_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  std::string r;
  for (char c : s) {
    if (c == '\n') r += "; ";
    else r += c;
  }
  return r;
}

void print_error(const std::string& message) {
  std::fprintf(stderr, "backstep: error: %s\n", one_line(message).c_str());
}

std::string format_value(double v, const char* fmt = "%.4g") {
  if (std::isnan(v)) return "never";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void check_controller(const std::string& name) {
  if (name.empty()) return;
  const auto& known = backstep::controller_types();
  const auto& external = backstep::external_command_types();
  if (std::find(external.begin(), external.end(), name) != external.end())
    throw UsageError("--controller " + name + ": runs from Python only (its solver is CasADi): python -m backstep run "
                     "SCENARIO --controller " + name + " --out DIR");
  if (std::find(known.begin(), known.end(), name) == known.end())
    throw UsageError("--controller " + name + ": unknown controller; expected one of: " + join(known, ", "));
}

/// Create DIR (and parents) and make sure files can be written into it.
void prepare_out_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec && !fs::is_directory(dir)) throw UsageError("--out " + dir + ": cannot create directory: " + ec.message());
  if (!fs::is_directory(dir)) throw UsageError("--out " + dir + ": not a directory");
  if (::access(dir.c_str(), W_OK) != 0)
    throw UsageError("--out " + dir + ": cannot write into directory: " + std::strerror(errno));
}

struct RunResult {
  Metrics metrics;
  long faults = 0;
  long periods = 0;
  std::string controller;
};

template <class Scalar>
RunResult simulate(const ScenarioConfig& cfg, const std::string& out_dir, const char* scalar) {
  const auto periods = cfg.simulation_params<Scalar>().periods();
  // The log is allocated up front: refuse one larger than the machine's
  // memory rather than meet the OOM killer half-way through.
  const double log_bytes = double(periods) * double(sizeof(backstep::LogRow<Scalar>));
  const double ram = double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGESIZE));
  if (ram > 0 && log_bytes > ram)
    throw std::runtime_error("out of memory: the log of " + std::to_string(periods) + " control periods needs " +
                             format_value(log_bytes / 1e9, "%.1f") + " GB, more than this machine's " +
                             format_value(ram / 1e9, "%.1f") +
                             " GB (shorten duration or lengthen simulation.control_period)");
  std::unique_ptr<backstep::ScenarioRun<Scalar>> run;
  try {
    run = std::make_unique<backstep::ScenarioRun<Scalar>>(cfg, cfg.controller.type);
  } catch (const std::bad_alloc&) {
    const double mb = double(periods) * double(sizeof(backstep::LogRow<Scalar>)) / 1e6;
    throw std::runtime_error("out of memory: the log of " + std::to_string(periods) + " control periods needs " +
                             format_value(mb, "%.0f") + " MB (shorten duration or lengthen the control period)");
  } catch (const std::invalid_argument& e) {  // the core rejects a value (in float, say)
    throw UsageError(cfg.name + " (" + scalar + "): " + e.what());
  }
  RunResult r;
  r.faults = run->simulation().run();
  r.periods = long(run->simulation().log().size());
  r.metrics = run->simulation().metrics();
  r.controller = run->controller().name();
  if (!out_dir.empty()) {
    const std::string log_path = (fs::path(out_dir) / "log.csv").string();
    const std::string json_path = (fs::path(out_dir) / "metrics.json").string();
    backstep::io::write_log_csv(log_path, run->simulation().log());
    backstep::io::RunInfo info;
    info.scenario = cfg.name;
    info.controller = r.controller;
    info.scalar = scalar;
    info.control_period = cfg.control_period;
    info.faults = r.faults;
    backstep::io::write_metrics_json(json_path, r.metrics, info);
  }
  if (r.faults > 0)
    std::fprintf(stderr, "backstep: warning: %s: %ld of %ld control periods faulted (zero torque applied)\n",
                 cfg.name.c_str(), r.faults, r.periods);
  return r;
}

RunResult simulate(const ScenarioConfig& cfg, const std::string& out_dir, bool use_float) {
  return use_float ? simulate<float>(cfg, out_dir, "float") : simulate<double>(cfg, out_dir, "double");
}

/// Where the demo's scenario files are: DIR/scenarios or DIR itself.
std::string find_scenario_dir(const std::string& given) {
  const auto has_all = [](const fs::path& d) {
    for (const char* s : kScenarios)
      if (!fs::is_regular_file(d / (std::string(s) + ".yaml"))) return false;
    return true;
  };
  std::vector<fs::path> candidates;
  if (!given.empty()) {
    candidates = {fs::path(given) / "scenarios", fs::path(given)};
  } else {
    candidates.push_back(fs::path("config") / "scenarios");
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const fs::path bin = exe.parent_path();
      candidates.push_back(bin / ".." / "share" / "backstep" / "config" / "scenarios");  // installed
      candidates.push_back(bin / ".." / ".." / "config" / "scenarios");                 // build tree
    }
  }
  for (const fs::path& d : candidates)
    if (has_all(d)) return d.lexically_normal().string();
  if (!given.empty())
    throw UsageError("--config-dir " + given + ": no linear.yaml, sinusoidal.yaml, rectangular.yaml and circular.yaml "
                     "in it or in its scenarios/ folder");
  throw UsageError("cannot find the scenario files (config/scenarios/*.yaml); pass --config-dir DIR");
}

int cmd_run(const std::string& scenario, const std::string& controller, const std::vector<std::string>& sets,
            const std::string& out, bool use_float) {
  check_controller(controller);
  ScenarioConfig cfg = backstep::io::load_scenario(scenario, sets);
  if (!controller.empty()) cfg.controller.type = controller;
  prepare_out_dir(out);
  const RunResult r = simulate(cfg, out, use_float);
  const Metrics& m = r.metrics;
  std::printf(
      "%s (%s, %s): position IAE %s m s, steady-state RMS %s m, reach time %s%s, max |tau| %s N m -> %s\n",
      cfg.name.c_str(), r.controller.c_str(), use_float ? "float" : "double", format_value(m.position_iae).c_str(),
      format_value(m.position_steady_rms).c_str(), format_value(m.reach_time).c_str(),
      std::isnan(m.reach_time) ? "" : " s", format_value(m.torque_max).c_str(),
      (fs::path(out) / "{log.csv,metrics.json}").string().c_str());
  return 0;
}

int cmd_demo(const std::string& config_dir, const std::string& out, bool use_float) {
  const std::string dir = find_scenario_dir(config_dir);
  if (!out.empty()) prepare_out_dir(out);
  std::printf("%-12s  %18s  %20s  %14s  %15s  %19s\n", "scenario", "position IAE [m s]", "steady-state RMS [m]",
              "reach time [s]", "max |tau| [N m]", "heading IAE [rad s]");
  for (const char* name : kScenarios) {
    const ScenarioConfig cfg = backstep::io::load_scenario((fs::path(dir) / (std::string(name) + ".yaml")).string());
    std::string run_out;
    if (!out.empty()) {
      run_out = (fs::path(out) / name).string();
      prepare_out_dir(run_out);
    }
    const RunResult r = simulate(cfg, run_out, use_float);
    const Metrics& m = r.metrics;
    std::printf("%-12s  %18s  %20s  %14s  %15s  %19s\n", name, format_value(m.position_iae).c_str(),
                format_value(m.position_steady_rms).c_str(), format_value(m.reach_time).c_str(),
                format_value(m.torque_max).c_str(), format_value(m.heading_iae).c_str());
    std::fflush(stdout);
  }
  if (!out.empty()) std::printf("logs and metrics under %s/<scenario>/\n", out.c_str());
  return 0;
}

/// Pre-train adaptive-nn's direct model on an identification run of the
/// scenario's plant and write its weights (SigmoidNet text format).
int cmd_identify(const std::string& scenario, const std::vector<std::string>& sets, const std::string& out) {
  ScenarioConfig cfg = backstep::io::load_scenario(scenario, sets);
  cfg.controller.direct_model_weights_text.clear();  // identify afresh, whatever the file starts from
  const fs::path path(out);
  if (path.has_parent_path()) prepare_out_dir(path.parent_path().string());
  backstep::IdentificationReport report;
  const backstep::DirectModel<double> model = backstep::make_direct_model<double>(cfg, &report);
  const std::string text = to_text(model.net());
  std::FILE* f = std::fopen(out.c_str(), "wb");
  if (!f) throw UsageError("--out " + out + ": cannot open for writing: " + std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(out + ": write failed");
  const auto& e = cfg.controller.excitation;
  std::printf("%s: identified on %ld samples (%.4g s of excitation, %d epochs): one-step mse %.3g -> %.3g "
              "(normalised); weights -> %s\n",
              cfg.name.c_str(), report.samples, e.duration, report.epochs, report.mse_initial, report.mse_final,
              out.c_str());
  std::printf("use them with: --set controller.direct_model.weights=%s\n", out.c_str());
  return 0;
}

int run_cli(int argc, char** argv) {
  const std::string controllers = join(backstep::controller_types(), ", ");
  CLI::App app{"backstep: back-stepping trajectory tracking of a differential-drive robot, simulated.\n"
               "Runs scenario files (YAML) through trajectory -> controller -> plant and writes the log and the "
               "tracking metrics.",
               "backstep"};
  app.footer("Controllers: " + controllers +
             "\nScenario keys: config/README.md, or `backstep keys`.\n"
             "Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error.\n"
             "Run `backstep COMMAND --help` for a command's options.");
  app.require_subcommand(0, 1);

  std::string scenario, controller, out;
  std::vector<std::string> sets;
  bool use_float = false;
  CLI::App* run = app.add_subcommand("run", "Run one scenario; write DIR/log.csv and DIR/metrics.json");
  run->add_option("scenario", scenario, "Scenario YAML file (e.g. config/scenarios/linear.yaml)")
      ->required()
      ->type_name("SCENARIO.yaml");
  run->add_option("--controller", controller, "Controller to run instead of the scenario's controller.type; one of: " +
                                                  controllers)
      ->type_name("NAME");
  run->add_option("--set", sets,
                  "Override a scenario key before validation; repeatable. VALUE is parsed as YAML, so the same checks "
                  "apply. Examples: --set controller.gains.k_y=5  --set initial_pose=[0,2,0]  "
                  "--set trajectory.type=circular  --set plant.robot.chassis_mass=22  "
                  "--set 'plant.disturbance={bias: 0.3}' (a map replaces the whole section). "
                  "Keys: `backstep keys`")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  run->add_option("--out", out, "Output directory (created if needed) for log.csv and metrics.json")
      ->required()
      ->type_name("DIR");
  run->add_flag("--float", use_float, "Simulate in single precision (default: double)");
  run->footer("The log has one row per control period (duration / simulation.control_period rows), columns "
              "t,x,y,theta,x_r,...,status in SI units. Scenario keys: config/README.md or `backstep keys`. "
              "MCAP for Foxglove comes from the Python package: python -m backstep run SCENARIO.yaml "
              "--mcap FILE.mcap (Debian has no MCAP library for C++).");

  std::string config_dir, demo_out;
  bool demo_float = false;
  CLI::App* demo = app.add_subcommand(
      "demo", "Run the paper's four scenarios (linear, sinusoidal, rectangular, circular) and print a metrics table");
  demo->add_option("--config-dir", config_dir,
                   "Folder holding scenarios/{linear,sinusoidal,rectangular,circular}.yaml (default: ./config, "
                   "then the installed or build-tree config)")
      ->type_name("DIR");
  demo->add_option("--out", demo_out, "Also write each run's log.csv and metrics.json under DIR/<scenario>/")
      ->type_name("DIR");
  demo->add_flag("--float", demo_float, "Simulate in single precision");

  std::string id_scenario, id_out;
  std::vector<std::string> id_sets;
  CLI::App* identify = app.add_subcommand(
      "identify", "Pre-train adaptive-nn's network on an identification run of the scenario's plant; write WEIGHTS");
  identify->add_option("scenario", id_scenario, "Scenario YAML file: its plant is the robot identified")
      ->required()
      ->type_name("SCENARIO.yaml");
  identify->add_option("--set", id_sets, "Override a scenario key (as for run), e.g. "
                                         "--set controller.direct_model.pretrain.duration=300")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  identify->add_option("--out", id_out, "Weights file to write (SigmoidNet text format)")->required()->type_name("WEIGHTS");
  identify->footer(
      "Excitation: the wheel PD loop alone tracks random steps of [v_c, omega_c], each held for a time drawn "
      "uniformly from [pretrain.hold_min, pretrain.hold_max], the command uniform within +-amplitude x the "
      "network's speed scales; then pretrain.epochs passes of SGD over the shuffled data. Keys under "
      "controller.direct_model.pretrain (backstep keys). Start adaptive-nn from the result with "
      "--set controller.direct_model.weights=WEIGHTS.");

  bool markdown = false;
  CLI::App* keys = app.add_subcommand("keys", "Print every scenario key: type, unit, default, range, meaning");
  keys->add_flag("--markdown", markdown, "As a Markdown table (the one in config/README.md)");

  // An unknown command is a clearer error than CLI11's "subcommand required".
  if (argc > 1 && argv[1][0] != '-') {
    const std::string cmd = argv[1];
    if (cmd != "run" && cmd != "demo" && cmd != "keys" && cmd != "identify")
      throw UsageError("unknown command '" + cmd + "'; expected run, demo, identify or keys (see backstep --help)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    throw UsageError(std::string(e.what()) + " (see backstep " +
                     (run->parsed() ? "run " : demo->parsed() ? "demo " : identify->parsed() ? "identify " : "") + "--help)");
  }

  if (run->parsed()) return cmd_run(scenario, controller, sets, out, use_float);
  if (demo->parsed()) return cmd_demo(config_dir, demo_out, demo_float);
  if (identify->parsed()) return cmd_identify(id_scenario, id_sets, id_out);
  if (keys->parsed()) {
    std::fputs(backstep::io::format_key_table(markdown).c_str(), stdout);
    return 0;
  }
  throw UsageError("a command is required: run, demo, identify or keys (see backstep --help)");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_cli(argc, argv);
  } catch (const backstep::io::ConfigError& e) {
    print_error(e.what());
    return 2;
  } catch (const UsageError& e) {
    print_error(e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    print_error("out of memory");
    return 1;
  } catch (const std::exception& e) {
    print_error(e.what());
    return 1;
  } catch (...) {
    print_error("unknown failure");
    return 1;
  }
}
