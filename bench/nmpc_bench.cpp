// Google Benchmark of a solve of the real-time NMPC (include/backstep/nmpc.hpp), issue 31.
//
// The solves of a closed loop, replayed: NmpcRtiPlanner<Scalar, 20> drives the RK4 unicycle on
// the circle (r = 1.5 m, 0.5 m/s, from 0.3 m and 0.4 rad off, 10 ms periods, a solve every 50 ms,
// 400 solves); each solve's pose, horizon reference and last command are recorded, and the
// benchmark runs NmpcRti::solve on them in order (the warm start of each is its predecessor's
// plan, as in the loop; reset() when the sequence starts over). Reports allocs_per_iter (must be 0)
// and the mean QP iterations a solve.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "backstep/nmpc.hpp"
#include "support/allocation_counter.hpp"

namespace {

namespace bs = backstep;
constexpr int kN = 20;

template <class S>
struct Recorded {
  bs::Vec3<S> pose;
  bs::NmpcReference<S, kN> reference;
  bs::Vec2<S> last_command;
};

template <class S>
bs::NmpcParams<S> bench_params(int sqp) {
  bs::NmpcParams<S> p;
  p.sqp_iterations = sqp;
  return p;
}

template <class S>
const std::vector<Recorded<S>>& recording() {
  static const std::vector<Recorded<S>> rec = [] {
    std::vector<Recorded<S>> out;
    auto planner = std::make_unique<bs::NmpcRtiPlanner<S, kN>>(bench_params<S>(1));
    const bs::CircularTrajectory<S> circle(bs::Vec2<S>::Zero(), S(1.5), S(0.5));
    bs::Vec3<S> q = circle.sample(S(0)).pose + bs::Vec3<S>(S(-0.3), S(0.2), S(-0.4));
    planner->reset(bs::Vec2<S>::Zero());
    bs::Vec2<S> command = bs::Vec2<S>::Zero();
    for (int k = 0; k < 2000; ++k) {
      const long before = planner->solves();
      const bs::Vec2<S> last = command;
      planner->step(circle, S(k) * S(0.01), q, S(0.01), command);
      if (planner->solves() != before) out.push_back({q, planner->reference(), last});
      bs::Vec3<S> next;
      bs::unicycle_rk4_step(q, command, S(0.01), next);
      q = next;
    }
    return out;
  }();
  return rec;
}

template <class S>
void BM_NmpcRtiSolve(benchmark::State& st) {
  const auto& rec = recording<S>();
  auto nmpc = std::make_unique<bs::NmpcRti<S, kN>>(bench_params<S>(int(st.range(0))));
  std::size_t i = 0;
  long qp_iterations = 0, solves = 0;
  const long start = bs::test::allocation_count();
  for (auto _ : st) {
    if (i == rec.size()) {
      i = 0;
      nmpc->reset();
    }
    const bs::NmpcSolveInfo<S> info = nmpc->solve(rec[i].pose, rec[i].reference, rec[i].last_command);
    benchmark::DoNotOptimize(info);
    qp_iterations += info.qp_iterations;
    ++solves;
    ++i;
  }
  st.counters["allocs_per_iter"] =
      benchmark::Counter(double(bs::test::allocation_count() - start), benchmark::Counter::kAvgIterations);
  st.counters["qp_iterations"] = double(qp_iterations) / double(solves > 0 ? solves : 1);
}

BENCHMARK(BM_NmpcRtiSolve<double>)->Name("NmpcRti/double/N=20/solve")->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NmpcRtiSolve<float>)->Name("NmpcRti/float/N=20/solve")->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
