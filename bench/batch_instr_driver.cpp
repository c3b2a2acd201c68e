// Instruction-count driver for the batch kernel (make bench-instr-arm64,
// bench/instr_qemu.py runs it under QEMU with bench/qemu_insn_count.c):
//
//   backstep_batch_instr <controller-type> <isa> <robots> <periods>
//
// simulate_batch of <robots> runs of the circular scenario, <periods> control
// periods each, from initial poses on a ring around the reference start (as
// bench/batch_bench.py's robots: radius up to 1 m, any heading; a fixed
// sequence, not a generator, so every build runs the same ones), with the
// kernel <isa> ("" the automatic one). Instructions per robot-period =
// (I(P2) − I(P1)) / (robots (P2 − P1)): setup, adaptive-nn's pre-training
// and teardown cancel. Fails unless every run went through the kernel.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "backstep/scenario.hpp"
#include "backstep_batch/batch_simulation.hpp"

namespace bs = backstep;

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s <controller-type> <isa> <robots> <periods>\n", argv[0]);
    return 2;
  }
  const std::string type = argv[1], isa = argv[2];
  const int robots = std::atoi(argv[3]);
  const long periods = std::atol(argv[4]);
  if (robots < 1 || periods < 1) {
    std::fprintf(stderr, "robots and periods must be positive\n");
    return 2;
  }
  const bs::ScenarioConfig base = bs::paper_scenario("circular");
  std::vector<bs::ScenarioConfig> runs;
  for (int i = 0; i < robots; ++i) {
    bs::ScenarioConfig c = base;
    // Golden-angle spiral: radius sqrt((i + 0.5) / robots) m, heading i · 2.4 rad.
    const double radius = std::sqrt((i + 0.5) / robots), angle = 2.399963229728653 * i;
    c.initial_pose[0] += radius * std::cos(angle);
    c.initial_pose[1] += radius * std::sin(angle);
    c.initial_pose[2] = std::remainder(1.7 * i, 2 * M_PI);
    c.duration = double(periods) * c.control_period;
    runs.push_back(c);
  }
  bs::batch::BatchOptions options;
  options.controller = type;
  options.isa = isa;
  const std::vector<bs::batch::BatchRun> out = bs::batch::simulate_batch(runs, options);
  long batched = 0;
  double sink = 0;
  for (const auto& r : out) {
    batched += r.batched ? 1 : 0;
    sink += r.metrics.position_iae;
  }
  std::printf("%s kernel %s (%d lanes): %d robots x %ld periods, %ld batched (sink %g)\n", type.c_str(),
              bs::batch::kernel_name(isa).c_str(), bs::batch::kernel_lanes(isa), robots, periods, batched, sink);
  return batched == robots ? 0 : 1;
}
