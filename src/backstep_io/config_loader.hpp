// Floor 6 (the edge): scenario YAML → a validated backstep::ScenarioConfig.
//
// The loader is table-driven: one table of keys (config_loader.cpp,
// `key_table()`) gives each key's dotted path, type, unit, default, range
// check and setter. Validation, `--set` overrides, unknown-key suggestions,
// `backstep keys` and the reference in config/README.md all come from it.
//
// Nothing is half-loaded: a load either returns a complete config that the
// core's validators accept, or throws ConfigError. Not real-time code (it
// allocates and reads files). yaml-cpp stays private to the .cpp.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "backstep/scenario.hpp"

namespace backstep::io {

/// A configuration problem, located. `what()` is one line:
/// `FILE:LINE: DETAIL`, e.g.
/// `linear.yaml:12: controller.gains.k_y = -3: expected a number > 0 [1/m^2]`
/// (`FILE: DETAIL` when the line is unknown). An override's problems have
/// as file the overrides' name: "--set" for the CLI, "overrides" from Python.
class ConfigError : public std::runtime_error {
 public:
  /// The error at file:line (0 = unknown) about key (may be empty); what() is the located line.
  ConfigError(std::string file, int line, std::string key, std::string detail);

  std::string file;    ///< the file the problem is in (as given), or the overrides' name ("--set")
  int line;            ///< 1-based line, 0 if unknown
  std::string key;     ///< dotted key path (e.g. "controller.gains.k_y"); empty when not about one key
  std::string detail;  ///< the message after "FILE:LINE: " (it starts with the key when there is one)
};

/// What an error in an override names as its file unless the caller says otherwise.
inline constexpr const char* kDefaultOverridesName = "--set";

/// Load a scenario file. `overrides` are `KEY=VALUE` strings (the CLI's
/// `--set`), the value parsed as YAML and applied to the node tree before
/// validation, in order. Relative paths inside the file (`robot:`,
/// `trajectory.csv:`) are relative to the file's directory; inside an
/// override, to the working directory. `overrides_name` is what an error in
/// an override shows as its file (the argument the caller took them from:
/// "--set" for the CLI, "overrides" for Python). Throws ConfigError.
ScenarioConfig load_scenario(const std::string& path, const std::vector<std::string>& overrides = {},
                             const std::string& overrides_name = kDefaultOverridesName);

/// The same from YAML text: `name_for_errors` is the file name messages show
/// (and the default `name`), `base_dir` what relative paths are relative to
/// ("" = the working directory). Throws ConfigError.
ScenarioConfig load_scenario_string(const std::string& yaml, const std::string& name_for_errors,
                                    const std::vector<std::string>& overrides = {},
                                    const std::string& base_dir = "",
                                    const std::string& overrides_name = kDefaultOverridesName);

/// A robot file (a top-level `robot:` map, as config/robot.yaml). Throws ConfigError.
RobotParams<double> load_robot(const std::string& path);

/// One row of the key table, for documentation and help texts.
struct KeyInfo {
  std::string path;           ///< dotted path, e.g. "controller.gains.k_y"
  std::string type;           ///< e.g. "number", "[x, y]", "linear|cubic"
  std::string unit;           ///< SI unit, empty if dimensionless
  std::string default_value;  ///< as YAML would write it, or a description
  std::string range;          ///< e.g. "> 0", empty if any finite value
  std::string applies_to;     ///< e.g. "trajectory.type: circular", empty if always
  std::string description;    ///< what the key sets, one line
  bool required = false;      ///< true for the keys a scenario must give (duration, trajectory.type)
};

/// Every key a scenario file may hold, in table order.
const std::vector<KeyInfo>& scenario_keys();

/// The key table as aligned text (`markdown == false`) or a Markdown table.
std::string format_key_table(bool markdown);

}  // namespace backstep::io
