// callgrind driver for `make bench-instr` (bench/instr.py runs it).
//
//   backstep_instr <controller-type> control <N>   N Controller::step calls
//   backstep_instr <controller-type> loop <N>      N Simulation::step calls (controller + plant)
//
// Everything before the measured loop (construction, adaptive-nn's
// pre-training, 200 warm-up steps) runs with callgrind's instrumentation
// off; run with --instr-atstart=no. Ir per step = (Ir(N2) − Ir(N1))/(N2 − N1)
// cancels what is left of setup and teardown. Prints the allocations made
// inside the loop (must be 0).
#include <valgrind/callgrind.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "support/allocation_counter.hpp"
#include "backstep/scenario.hpp"
#include "recorded_run.hpp"

namespace bs = backstep;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s <controller-type> control|loop <N>\n", argv[0]);
    return 2;
  }
  const std::string type = argv[1], mode = argv[2];
  const long n = std::atol(argv[3]);
  const long warmup = 200;
  bs::ScenarioConfig cfg = bs::paper_scenario("circular");
  long allocs = 0;
  double sink = 0;
  if (mode == "control") {
    const auto rec = backstep_bench::record_circular<double>(1000);
    auto ctrl = bs::make_controller<double>(cfg, type);
    ctrl->reset(rec[0].state);
    bs::ControlOutput<double> out;
    std::size_t k = 0;
    const auto step = [&] {
      const auto& p = rec[k];
      ctrl->step(p.ref, p.state, cfg.control_period, out);
      sink += out.torque[0];
      if (++k == rec.size()) {
        k = 0;
        ctrl->reset(rec[0].state);
      }
    };
    for (long i = 0; i < warmup; ++i) step();
    CALLGRIND_START_INSTRUMENTATION;
    const auto a0 = backstep::test::allocation_count();
    for (long i = 0; i < n; ++i) step();
    allocs = backstep::test::allocation_count() - a0;
    CALLGRIND_STOP_INSTRUMENTATION;
  } else if (mode == "loop") {
    cfg.duration = double(n + warmup + 10) * cfg.control_period;  // one run, no reset inside the loop
    bs::ScenarioRun<double> run(cfg, type);
    auto& sim = run.simulation();
    for (long i = 0; i < warmup; ++i) sim.step();
    CALLGRIND_START_INSTRUMENTATION;
    const auto a0 = backstep::test::allocation_count();
    for (long i = 0; i < n; ++i) sim.step();
    allocs = backstep::test::allocation_count() - a0;
    CALLGRIND_STOP_INSTRUMENTATION;
    sink = sim.state()[0];
  } else {
    std::fprintf(stderr, "mode must be control or loop\n");
    return 2;
  }
  std::printf("%s %s %ld steps: allocations %ld (sink %g)\n", type.c_str(), mode.c_str(), n, allocs, sink);
  return 0;
}
