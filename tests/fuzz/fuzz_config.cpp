// Harness B: arbitrary bytes as a scenario file. load_scenario_string must
// either return a config the core's validators accept, or throw ConfigError.
// Any other exception, a crash or a sanitizer report is a bug.
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>

#include "backstep_io/config_loader.hpp"

namespace {
void fail(const char* what) {
  std::fprintf(stderr, "fuzz_config: %s\n", what);
  __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    // base_dir: an empty directory, so relative robot:/csv: paths resolve to nothing.
    const backstep::ScenarioConfig c = backstep::io::load_scenario_string(yaml, "fuzz.yaml", {}, "/nonexistent-fuzz-dir");
    if (!c.simulation_params<double>().validate().ok()) fail("simulation parameters invalid after a successful load");
    if (!backstep::backstepping_params<double>(c).validate().ok()) fail("back-stepping parameters invalid");
    if (!backstep::tuner_params<double>(c).validate().ok()) fail("tuner parameters invalid");
    if (!backstep::direct_model_params<double>(c).validate().ok()) fail("direct-model parameters invalid");
    if (!backstep::plant_params<double>(c).validate().ok()) fail("plant parameters invalid");
    if (!c.robot.validate().ok()) fail("nominal robot invalid");
    bool known = false;
    for (const auto& t : backstep::controller_types()) known = known || t == c.controller.type;
    if (!known) fail("unknown controller type accepted");
    // Building the trajectory runs its own validation (throws InvalidParameter).
    (void)backstep::make_trajectory<double>(c.trajectory);
  } catch (const backstep::io::ConfigError&) {
    // expected for malformed input
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_config: unexpected exception: %s\n", e.what());
    __builtin_trap();
  } catch (...) {
    fail("unexpected non-std exception");
  }
  return 0;
}
