// Harness A: arbitrary bytes → a sequence of (reference sample, measured
// state, dt) with arbitrary values (NaN, ±Inf, huge, denormal, or plausible
// ones), fed to every controller of controller_types() in double and float.
// Every step must give a finite torque within ±torque_max (zero on a
// fault), and the adaptive controllers' gains must stay within the tuner's
// [k_min, k_max].
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "backstep/scenario.hpp"

namespace {

/// Reads values from the fuzzer's bytes: a mode byte, then the value.
class Reader {
 public:
  Reader(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  bool empty() const { return i_ >= n_; }
  template <class S>
  S value() {
    const std::uint8_t mode = byte();
    switch (mode % 8) {
      case 0: {  // raw bits of the scalar: NaN payloads, Inf, denormals, huge
        S v;
        std::uint8_t b[sizeof(S)] = {};
        for (auto& x : b) x = byte();
        std::memcpy(&v, b, sizeof(S));
        return v;
      }
      case 1: return S(std::int16_t(word())) / S(1000);  // plausible: ±32 m, rad, m/s
      case 2: return S(std::int16_t(word())) / S(100);
      case 3: return S(std::int8_t(byte())) / S(16);
      case 4: {
        const S special[] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                             -std::numeric_limits<S>::infinity(), std::numeric_limits<S>::max(),
                             -std::numeric_limits<S>::max(), std::numeric_limits<S>::denorm_min(),
                             std::numeric_limits<S>::min(), S(0), S(-0.0), S(1e30), S(-1e30), S(1e-30)};
        return special[byte() % (sizeof special / sizeof special[0])];
      }
      default: return S(std::int16_t(word())) / S(3000);  // mostly small and valid
    }
  }
  std::uint8_t byte() { return i_ < n_ ? d_[i_++] : 0; }
  std::uint16_t word() { return std::uint16_t(byte() | (byte() << 8)); }

 private:
  const std::uint8_t* d_;
  std::size_t n_, i_ = 0;
};

template <class S>
struct Controllers {
  backstep::ScenarioConfig config = backstep::paper_scenario("circular_mismatch");
  std::vector<std::unique_ptr<backstep::Controller<S>>> all;
  Controllers() {
    for (const std::string& t : backstep::controller_types()) all.push_back(backstep::make_controller<S>(config, t));
  }
};

template <class S>
void check_gains(const backstep::Controller<S>& c, const backstep::GainTunerParams<double>& p) {
  const backstep::Vec3<S>* g = nullptr;
  if (auto* a = dynamic_cast<const backstep::AdaptiveExactController<S>*>(&c)) g = &a->tuner().gain_vector();
  if (auto* a = dynamic_cast<const backstep::AdaptiveNnController<S>*>(&c)) g = &a->tuner().gain_vector();
  if (!g) return;
  for (int i = 0; i < 3; ++i) {
    if (!(double((*g)[i]) >= double(S(p.k_min[i])) && double((*g)[i]) <= double(S(p.k_max[i])))) {
      std::fprintf(stderr, "%s: gain %d = %g outside [%g, %g]\n", c.name(), i, double((*g)[i]), p.k_min[i], p.k_max[i]);
      __builtin_trap();
    }
  }
}

template <class S>
void run(Controllers<S>& cs, Reader& in) {
  const S tmax = S(cs.config.controller.backstepping.wheel_pd.torque_max);
  const backstep::PlantState<S> start = backstep::PlantState<S>::Zero();
  for (auto& c : cs.all) c->reset(start);
  for (int k = 0; k < 64 && !in.empty(); ++k) {
    backstep::ReferenceSample<S> ref;
    for (int i = 0; i < 3; ++i) ref.pose[i] = in.value<S>();
    ref.v = in.value<S>();
    ref.omega = in.value<S>();
    ref.v_dot = in.value<S>();
    ref.omega_dot = in.value<S>();
    backstep::PlantState<S> x;
    for (int i = 0; i < 5; ++i) x[i] = in.value<S>();
    const S dt = in.value<S>();
    const int repeat = 1 + in.byte() % 8;  // hold the sample for a few periods (lets the adaptation move)
    for (int r = 0; r < repeat; ++r)
      for (auto& c : cs.all) {
        backstep::ControlOutput<S> out;
        const backstep::Status s = c->step(ref, x, dt, out);
        const bool finite = std::isfinite(out.torque[0]) && std::isfinite(out.torque[1]);
        if (!finite || std::abs(out.torque[0]) > tmax || std::abs(out.torque[1]) > tmax ||
            (backstep::is_fault(s) && !out.torque.isZero(0))) {
          std::fprintf(stderr, "%s (%s): torque [%g %g], status %u\n", c->name(), sizeof(S) == 4 ? "float" : "double",
                       double(out.torque[0]), double(out.torque[1]), unsigned(s));
          __builtin_trap();
        }
        check_gains(*c, cs.config.controller.adaptive);
      }
  }
}

Controllers<double>* g_double = nullptr;
Controllers<float>* g_float = nullptr;

}  // namespace

// Built once, outside the per-input timeout: adaptive-nn pre-trains at construction.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_double = new Controllers<double>;
  g_float = new Controllers<float>;
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Reader in(data + 1, size - 1);
  if (data[0] & 1) run(*g_float, in);
  else run(*g_double, in);
  return 0;
}
