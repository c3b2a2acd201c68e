// Many closed-loop runs in one call: the batched simulator behind
// backstep.simulate_batch (issue 14).
//
// Runs of the fixed, adaptive-exact and adaptive-nn controllers go through a
// SIMD kernel that advances a block of runs at once, one run per lane
// (kernel.cpp, built for SSE2, AVX2 and AVX-512, chosen at run time). Every
// other run (the computed-torque controllers, network training options the
// kernel does not implement) and every run the kernel flags (a fault, a
// non-finite value, an angle beyond its exact range) is run by the scalar
// core instead, so a caller always gets every run. Either way a run's log
// and metrics are those of backstep::Simulation, bit for bit (see
// kernel.cpp for why, tests/test_batch.cpp for the check).
//
// The direct model's pre-training (identification) is done once per
// distinct robot and pre-training configuration and kept for later calls
// (a small process-wide cache), not once per run.
//
// Not real-time code: it allocates, and runs a whole study at once.
#pragma once

#include <string>
#include <vector>

#include "backstep/metrics.hpp"
#include "backstep/scenario.hpp"
#include "backstep/simulation.hpp"

namespace backstep::batch {

struct BatchOptions {
  std::string controller;  ///< one of controller_types() for every run; empty: each scenario's own
  bool logs = false;       ///< keep every run's log (LogRow per period)
  /// Instruction set of the kernel: "" (the best this CPU has, or the
  /// environment variable BACKSTEP_BATCH_ISA), "sse2", "avx2", "avx512";
  /// on ARM64 "baseline" or "neon".
  std::string isa;
};

/// One run's results.
struct BatchRun {
  std::string controller;  ///< the controller's name ("fixed", ...)
  Metrics metrics;         ///< as Simulation::metrics()
  long faults = 0;         ///< periods whose controller step faulted
  bool batched = false;    ///< run by the SIMD kernel (false: by the scalar core)
  std::vector<LogRow<double>> log;  ///< with BatchOptions::logs
};

/// Run every scenario; results in the same order. Throws what building the
/// scalar run would throw (std::invalid_argument for an unknown controller,
/// InvalidParameter for a parameter the core rejects), before running any.
std::vector<BatchRun> simulate_batch(const std::vector<ScenarioConfig>& scenarios, const BatchOptions& options = {});

/// Why the kernel does not run this scenario with this controller (empty
/// controller: the scenario's own), or nullptr when it does.
const char* scalar_reason(const ScenarioConfig& scenario, const std::string& controller = "");

/// The kernel a call with this `isa` option uses ("sse2", "avx2", "avx512";
/// ARM64: "baseline", "neon")
/// and its lanes per block. Throws std::invalid_argument for an unknown
/// name or one this CPU cannot run.
std::string kernel_name(const std::string& isa = "");
int kernel_lanes(const std::string& isa = "");

/// Forget the cached pre-trained direct models (tests; memory).
void clear_pretraining_cache();
/// Pre-trainings done (identification runs) since the process started, by
/// these runs and by every other make_direct_model<double>() of the process.
long pretraining_count();

}  // namespace backstep::batch
