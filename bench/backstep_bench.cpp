// Google Benchmark suite of backstep (make bench; see bench/README.md).
//
// Every per-call benchmark reports the counter `allocs_per_iter`: calls of
// the global operator new inside the timed loop divided by the iterations
// (tests/support/allocation_counter.cpp). The real-time steps must show 0.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "support/allocation_counter.hpp"
#include "backstep/scenario.hpp"
#include "recorded_run.hpp"

namespace bs = backstep;
using backstep::test::allocation_count;

namespace {

template <class Scalar>
const backstep_bench::Recording<Scalar>& recording() {
  static const auto rec = backstep_bench::record_circular<Scalar>(1000);
  return rec;
}

const bs::ScenarioConfig& circular() {
  static const bs::ScenarioConfig cfg = bs::paper_scenario("circular");
  return cfg;
}

/// Counts allocations from construction to `finish`, as a per-iteration counter.
class AllocationProbe {
 public:
  explicit AllocationProbe(benchmark::State& st) : st_(st), start_(allocation_count()) {}
  void finish() {
    const long n = allocation_count() - start_;
    st_.counters["allocs_per_iter"] = benchmark::Counter(double(n), benchmark::Counter::kAvgIterations);
  }

 private:
  benchmark::State& st_;
  long start_;
};

// ---------------------------------------------------------------- SigmoidNet

enum class NetMode { forward, jacobian32, jacobian34, train };

/// Latency of a dependent chain: each input is a table entry (O(1),
/// normalised like the direct model's) plus 1e-9 × a sum of the previous
/// call's outputs, so no call can start before the previous one finished.
template <class Scalar, int Hidden, NetMode Mode>
void BM_SigmoidNet(benchmark::State& st) {
  using Net = bs::SigmoidNet<Scalar, 4, Hidden, 3>;
  Net net;
  net.initialize(3, Scalar(0));
  constexpr int kTable = 64;
  std::array<typename Net::Input, kTable> xs;
  std::array<typename Net::Output, kTable> ts;
  for (int k = 0; k < kTable; ++k) {
    for (int i = 0; i < 4; ++i) xs[k][i] = Scalar(0.8 * std::sin(0.37 * k + 1.3 * i));
    for (int o = 0; o < 3; ++o) ts[k][o] = Scalar(0.5 * std::cos(0.21 * k + 0.7 * o));
  }
  typename Net::Input x = xs[0];
  typename Net::template JacobianColumns<2> J32;
  typename Net::Jacobian J34;
  unsigned k = 0;
  AllocationProbe probe(st);
  for (auto _ : st) {
    net.forward(x);
    Scalar s = net.output().sum();
    if constexpr (Mode == NetMode::jacobian32 || Mode == NetMode::train) {
      net.template jacobian_columns<0, 2>(J32);
      s += J32(0, 0) + J32(2, 1);
    }
    if constexpr (Mode == NetMode::jacobian34) {
      net.jacobian(J34);
      s += J34(0, 0) + J34(2, 3);
    }
    if constexpr (Mode == NetMode::train) net.train(ts[k % kTable]);
    benchmark::DoNotOptimize(s);
    ++k;
    x = xs[k % kTable];
    x.array() += Scalar(1e-9) * s;
  }
  probe.finish();
}

#define BACKSTEP_NET_BENCH(S, H)                                                               \
  BENCHMARK(BM_SigmoidNet<S, H, NetMode::forward>)->Name("SigmoidNet/" #S "/4-" #H "-3/forward");  \
  BENCHMARK(BM_SigmoidNet<S, H, NetMode::jacobian32>)                                          \
      ->Name("SigmoidNet/" #S "/4-" #H "-3/forward+jac3x2");                                   \
  BENCHMARK(BM_SigmoidNet<S, H, NetMode::jacobian34>)                                          \
      ->Name("SigmoidNet/" #S "/4-" #H "-3/forward+jac3x4");                                   \
  BENCHMARK(BM_SigmoidNet<S, H, NetMode::train>)->Name("SigmoidNet/" #S "/4-" #H "-3/forward+jac3x2+train");

BACKSTEP_NET_BENCH(double, 10)
BACKSTEP_NET_BENCH(double, 16)
BACKSTEP_NET_BENCH(double, 32)
BACKSTEP_NET_BENCH(float, 10)
BACKSTEP_NET_BENCH(float, 16)
BACKSTEP_NET_BENCH(float, 32)

// ---------------------------------------------------------------- components

void BM_KanayamaStep(benchmark::State& st) {
  const auto& rec = recording<double>();
  const auto bp = bs::backstepping_params<double>(circular());
  const double T = circular().control_period;
  bs::KanayamaController<double> kc(bp.limits);
  bs::KanayamaOutput<double> out;
  std::size_t k = 0;
  AllocationProbe probe(st);
  for (auto _ : st) {
    const auto& p = rec[k];
    benchmark::DoNotOptimize(kc.step(p.ref, bs::Vec3<double>(p.state.head<3>()), bp.gains, T, out));
    benchmark::DoNotOptimize(out);
    if (++k == rec.size()) k = 0;
  }
  probe.finish();
}
BENCHMARK(BM_KanayamaStep)->Name("Component/KanayamaController::step");

void BM_WheelPdStep(benchmark::State& st) {
  const auto& rec = recording<double>();
  const auto bp = bs::backstepping_params<double>(circular());
  const double T = circular().control_period;
  std::vector<bs::Vec2<double>, Eigen::aligned_allocator<bs::Vec2<double>>> cmd, meas;
  for (const auto& p : rec) {
    cmd.push_back(bs::body_to_wheel(bp.geometry, p.command));
    meas.push_back(bs::body_to_wheel(bp.geometry, bs::Vec2<double>(p.state.tail<2>())));
  }
  bs::WheelPd<double> pd(bp.wheel_pd);
  bs::WheelPdOutput<double> out;
  std::size_t k = 0;
  AllocationProbe probe(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(pd.step(cmd[k], meas[k], T, out));
    benchmark::DoNotOptimize(out);
    if (++k == rec.size()) k = 0;
  }
  probe.finish();
}
BENCHMARK(BM_WheelPdStep)->Name("Component/WheelPd::step");

/// What the adaptive controller does per period besides the core: the
/// source evaluates the period that ended, gives G (rotated into the current
/// heading), the tuner steps, the source learns from that period and records
/// this period's command.
template <class Source>
void run_tuner_bench(benchmark::State& st, Source& source, const bs::GainTunerParams<double>& tp) {
  const auto& rec = recording<double>();
  const double T = circular().control_period;
  bs::GainTuner<double> tuner(tp, bs::backstepping_params<double>(circular()).gains);
  source.reset();
  bs::Mat23<double> D_prev = bs::Mat23<double>::Zero();
  auto heading_prev = bs::HeadingRotation<double>::of(rec[0].state[2]);
  source.record_command(rec[0].command, rec[0].state, heading_prev);
  std::size_t k = 1;
  AllocationProbe probe(st);
  for (auto _ : st) {
    const auto& p = rec[k];
    const auto heading = bs::HeadingRotation<double>::of(p.state[2]);
    benchmark::DoNotOptimize(source.evaluate(p.state, T));
    const bs::Mat32<double> G = bs::rotate_sensitivity(source.sensitivity(T), heading.minus(heading_prev));
    benchmark::DoNotOptimize(tuner.step(p.error, G, D_prev, T));
    source.learn();
    D_prev = bs::command_gain_sensitivity(p.error, p.ref.v);
    source.record_command(p.command, p.state, heading);
    heading_prev = heading;
    benchmark::DoNotOptimize(tuner.gain_vector());
    if (++k == rec.size()) k = 1;
  }
  probe.finish();
}

void BM_TunerExact(benchmark::State& st) {
  bs::KinematicSensitivity<double> source;
  run_tuner_bench(st, source, bs::tuner_params<double>(circular()));
}
BENCHMARK(BM_TunerExact)->Name("Component/GainTuner::step+arc_sensitivity");

bs::DirectModel<double>& pretrained_model() {
  static bs::DirectModel<double> model = bs::make_direct_model<double>(circular());
  return model;
}

void BM_TunerNetwork(benchmark::State& st) {
  bs::DirectModel<double> source = pretrained_model();
  auto tp = bs::tuner_params<double>(circular());
  tp.learning_rate = circular().controller.nn_learning_rate;
  run_tuner_bench(st, source, tp);
}
BENCHMARK(BM_TunerNetwork)->Name("Component/GainTuner::step+DirectModel(evaluate+sensitivity+learn)");

// ---------------------------------------------------------------- controllers

template <class Scalar>
bs::Controller<Scalar>& cached_controller(const std::string& type) {
  static std::map<std::string, std::unique_ptr<bs::Controller<Scalar>>> cache;
  auto& c = cache[type];
  if (!c) c = bs::make_controller<Scalar>(circular(), type);
  return *c;
}

/// One full Controller::step (virtual call included) over the recorded
/// sequence, reset at each wrap (1 in 1000 steps).
template <class Scalar>
void BM_ControlStep(benchmark::State& st, std::string type) {
  const auto& rec = recording<Scalar>();
  const Scalar T = Scalar(circular().control_period);
  bs::Controller<Scalar>& ctrl = cached_controller<Scalar>(type);
  ctrl.reset(rec[0].state);
  bs::ControlOutput<Scalar> out;
  std::size_t k = 0;
  AllocationProbe probe(st);
  for (auto _ : st) {
    const auto& p = rec[k];
    benchmark::DoNotOptimize(ctrl.step(p.ref, p.state, T, out));
    benchmark::DoNotOptimize(out);
    if (++k == rec.size()) {
      k = 0;
      ctrl.reset(rec[0].state);
    }
  }
  probe.finish();
}

// ---------------------------------------------------------------- plant and loop

bs::Plant<double> circular_plant() { return bs::Plant<double>(bs::plant_params<double>(circular())); }

/// One RK4 substep (4 × Plant::derivative), replaying the recorded torques
/// from the recorded initial state (1 ms substeps, restart every 1000 periods).
void BM_Rk4Substep(benchmark::State& st) {
  const auto& rec = recording<double>();
  const bs::Plant<double> plant = circular_plant();
  const double T = circular().control_period;
  const int n = circular().substeps;
  const double h = T / n;
  bs::PlantState<double> s = rec[0].state;
  std::size_t k = 0;
  int j = 0;
  AllocationProbe probe(st);
  for (auto _ : st) {
    const bs::Vec2<double>& tau = rec[k].torque;
    const auto f = [&](double tt, const bs::PlantState<double>& x) noexcept { return plant.derivative(tt, x, tau); };
    s = bs::rk4_step(f, double(k) * T + j * h, s, h);
    benchmark::DoNotOptimize(s);
    if (++j == n) {
      j = 0;
      if (++k == rec.size()) {
        k = 0;
        s = rec[0].state;
      }
    }
  }
  probe.finish();
}
BENCHMARK(BM_Rk4Substep)->Name("Plant/rk4_step(1 substep)");

/// Plant::step over the recorded torques (restart every 1000 periods).
void plant_steps(benchmark::State& st, const bs::Plant<double>& plant) {
  const auto& rec = recording<double>();
  const double T = circular().control_period;
  const int n = circular().substeps;
  bs::PlantState<double> s = rec[0].state;
  std::size_t k = 0;
  AllocationProbe probe(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(plant.step(s, rec[k].torque, double(k) * T, T, n));
    benchmark::DoNotOptimize(s);
    if (++k == rec.size()) {
      k = 0;
      s = rec[0].state;
    }
  }
  probe.finish();
}

void BM_PlantStep(benchmark::State& st) { plant_steps(st, circular_plant()); }
BENCHMARK(BM_PlantStep)->Name("Plant/Plant::step(10 substeps)");

/// The same with a sinusoidal torque disturbance on both wheels (its
/// samples at the 21 stage times of a period).
void BM_PlantStepDisturbed(benchmark::State& st) {
  bs::PlantParams<double> pp = bs::plant_params<double>(circular());
  pp.disturbance.bias = bs::Vec2<double>(0.1, 0.0);
  pp.disturbance.amplitude = bs::Vec2<double>(0.5, 0.3);
  pp.disturbance.frequency = 0.5;
  plant_steps(st, bs::Plant<double>(pp));
}
BENCHMARK(BM_PlantStepDisturbed)->Name("Plant/Plant::step(10 substeps, disturbed)");

/// Simulation::step: reference sample, controller, log row, plant (10 RK4
/// substeps). The 40 s circular run restarts (Simulation::reset) when done.
void BM_SimulationStep(benchmark::State& st, std::string type) {
  bs::ScenarioRun<double> run(circular(), type);
  auto& sim = run.simulation();
  AllocationProbe probe(st);
  for (auto _ : st) {
    if (sim.done()) sim.reset();
    benchmark::DoNotOptimize(sim.step());
  }
  probe.finish();
}

// ---------------------------------------------------------------- paper comparison

const std::vector<std::string>& paper_controllers() {
  static const std::vector<std::string> c = {"fixed", "adaptive-exact", "adaptive-nn"};
  return c;
}

using RunList = std::vector<std::unique_ptr<bs::ScenarioRun<double>>>;

RunList build_paper_runs() {
  RunList runs;
  for (const auto& name : bs::paper_scenario_names())
    for (const auto& type : paper_controllers())
      runs.push_back(std::make_unique<bs::ScenarioRun<double>>(bs::paper_scenario(name), type));
  return runs;
}

/// Building the 12 runs: adaptive-nn pre-trains its network on an
/// identification run of the plant at construction (`kept`: the process's
/// pre-trained models kept from the iteration before, as for every run of
/// a robot after its first; else forgotten, the first run's cost).
void BM_PaperConstruct(benchmark::State& st, bool kept) {
  for (auto _ : st) {
    if (!kept) bs::pretrained_models<double>().clear();
    RunList runs = build_paper_runs();
    benchmark::DoNotOptimize(runs.data());
  }
}
BENCHMARK_CAPTURE(BM_PaperConstruct, first, false)
    ->Name("Paper/construct(4 scenarios x 3 controllers)")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperConstruct, kept, true)
    ->Name("Paper/construct(4 scenarios x 3 controllers, pre-trained models kept)")
    ->Unit(benchmark::kMillisecond);

void BM_ConstructOne(benchmark::State& st, std::string type) {
  for (auto _ : st) {
    bs::pretrained_models<double>().clear();  // a robot's first run
    bs::ScenarioRun<double> run(circular(), type);
    benchmark::DoNotOptimize(&run);
  }
}

/// Running them: reset, the full duration, the metrics. Construction excluded.
void BM_PaperRun(benchmark::State& st) {
  static RunList runs = build_paper_runs();
  long periods = 0;
  for (auto _ : st) {
    for (auto& r : runs) {
      r->simulation().reset();
      r->simulation().run();
      bs::Metrics m = r->simulation().metrics();
      benchmark::DoNotOptimize(m);
      periods += long(r->simulation().log().size());
    }
  }
  st.counters["periods"] = benchmark::Counter(double(periods), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_PaperRun)->Name("Paper/run(4 scenarios x 3 controllers, full durations)")->Unit(benchmark::kMillisecond);

struct Registrar {
  Registrar() {
    for (const auto& type : bs::controller_types()) {
      benchmark::RegisterBenchmark(("Controller/double/" + type).c_str(), BM_ControlStep<double>, type);
      benchmark::RegisterBenchmark(("Controller/float/" + type).c_str(), BM_ControlStep<float>, type);
    }
    for (const auto& type : bs::controller_types())
      benchmark::RegisterBenchmark(("Loop/Simulation::step/" + type).c_str(), BM_SimulationStep, type);
    for (const auto& type : bs::controller_types())
      benchmark::RegisterBenchmark(("Construct/circular/" + type).c_str(), BM_ConstructOne, type)
          ->Unit(benchmark::kMillisecond);
  }
} registrar;

}  // namespace

BENCHMARK_MAIN();
