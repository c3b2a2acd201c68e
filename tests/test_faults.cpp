// Bad input never gives a bad command.
//
// Every real-time step, fed NaN or ±Inf in one input component (or a zero,
// negative or non-finite dt), must return a fault status, zero torque and a
// finite output, and leave its adapted state alone. "Alone" is tested
// bit-exactly: two instances run side by side on the same valid inputs, one
// of them also gets the bad sample in between, and every following output
// (and the gains and network weights) must be identical to the last bit.
//
// The configuration's malformed classes (each gives one FILE:LINE message)
// complete test_config_loader.cpp for real files on disk.
#include "test_support.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "backstep/scenario.hpp"
#include "backstep_io/config_loader.hpp"

namespace backstep {
namespace {

template <class S>
constexpr S kNaN = std::numeric_limits<S>::quiet_NaN();
template <class S>
constexpr S kInf = std::numeric_limits<S>::infinity();

template <class S>
std::vector<std::pair<S, const char*>> bad_values() {
  return {{kNaN<S>, "nan"}, {kInf<S>, "+inf"}, {-kInf<S>, "-inf"}};
}
template <class S>
std::vector<std::pair<S, const char*>> bad_dts() {
  return {{S(0), "0"}, {S(-0.0), "-0"}, {S(-0.01), "-0.01"}, {kNaN<S>, "nan"}, {kInf<S>, "+inf"}, {-kInf<S>, "-inf"}};
}

/// Bitwise equality of two Eigen objects (NaN == NaN, +0 != -0).
template <class A, class B>
bool bit_equal(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  using S = typename A::Scalar;
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      const S x = a(i, j), y = b(i, j);
      if (std::memcmp(&x, &y, sizeof(S)) != 0) return false;
    }
  return true;
}

template <class S>
bool output_finite(const ControlOutput<S>& o) {
  return all_finite(o.torque) && all_finite(o.command) && all_finite(o.error) && all_finite(o.gains) &&
         all_finite(o.velocity_error);
}

template <class S>
::testing::AssertionResult same_output(const ControlOutput<S>& a, const ControlOutput<S>& b) {
  if (bit_equal(a.torque, b.torque) && bit_equal(a.command, b.command) && bit_equal(a.error, b.error) &&
      bit_equal(a.gains, b.gains) && bit_equal(a.velocity_error, b.velocity_error))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "torque " << a.torque.transpose() << " vs " << b.torque.transpose()
                                       << ", gains " << a.gains.transpose() << " vs " << b.gains.transpose();
}

// ---------------------------------------------------------------------------
// Controllers: every type of controller_types(), double and float.

/// One bad sample: which input, which component, which value.
template <class S>
struct BadSample {
  enum class Where { measured, reference, dt } where;
  int index;  ///< measured: 0..4; reference: 0..2 pose, 3 v, 4 ω
  S value;
  std::string label;
  /// NaN, Inf and bad dt must fault; a finite extreme (±max, a tiny or huge
  /// dt) may also be a valid step, but then with a finite, limited torque.
  bool must_fault = true;

  void apply(ReferenceSample<S>& ref, PlantState<S>& x, S& dt) const {
    switch (where) {
      case Where::measured: x[index] = value; break;
      case Where::reference:
        if (index < 3) ref.pose[index] = value;
        else if (index == 3) ref.v = value;
        else ref.omega = value;
        break;
      case Where::dt: dt = value; break;
    }
  }
};

template <class S>
std::vector<BadSample<S>> controller_bad_samples(bool extremes) {
  using W = typename BadSample<S>::Where;
  const char* mnames[] = {"x", "y", "theta", "v", "omega"};
  const char* rnames[] = {"x_r", "y_r", "theta_r", "v_r", "omega_r"};
  std::vector<BadSample<S>> cases;
  for (int i = 0; i < 5; ++i)
    for (const auto& [v, n] : bad_values<S>()) cases.push_back({W::measured, i, v, std::string("measured.") + mnames[i] + "=" + n});
  for (int i = 0; i < 5; ++i)
    for (const auto& [v, n] : bad_values<S>()) cases.push_back({W::reference, i, v, std::string("ref.") + rnames[i] + "=" + n});
  for (const auto& [v, n] : bad_dts<S>()) cases.push_back({W::dt, 0, v, std::string("dt=") + n});
  if (!extremes) return cases;
  cases.clear();
  // Finite extremes: they overflow products inside a step (k_y e_y, ω N η,
  // a network's pre-activations) unless the step guards every result.
  const S big = std::numeric_limits<S>::max();
  for (int i = 0; i < 5; ++i)
    for (const S v : {big, -big, big / S(3)}) {
      cases.push_back({W::measured, i, v, std::string("measured.") + mnames[i] + "=" + std::to_string(double(v)), false});
      cases.push_back({W::reference, i, v, std::string("ref.") + rnames[i] + "=" + std::to_string(double(v)), false});
    }
  for (const S v : {big, std::numeric_limits<S>::denorm_min(), std::numeric_limits<S>::min()})
    cases.push_back({W::dt, 0, v, "dt=" + std::to_string(double(v)), false});
  return cases;
}

/// The adapted state a controller exposes: gains and network weights.
template <class S>
Eigen::Matrix<S, Eigen::Dynamic, 1> adapted_state(const Controller<S>& c) {
  std::vector<S> v;
  auto push = [&](const auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) v.push_back(m.data()[i]);
  };
  if (auto* a = dynamic_cast<const AdaptiveExactController<S>*>(&c)) push(a->tuner().gain_vector());
  if (auto* a = dynamic_cast<const AdaptiveNnController<S>*>(&c)) {
    push(a->tuner().gain_vector());
    push(a->source().net().V());
    push(a->source().net().W());
  }
  if (auto* a = dynamic_cast<const NnComputedTorqueController<S>*>(&c)) {
    push(a->net().V());
    push(a->net().W());
  }
  // Pure pursuit's clock: where on the reference it believes it is (a fault must not advance it).
  if (auto* a = dynamic_cast<const PurePursuitController<S>*>(&c)) push(Eigen::Matrix<S, 1, 1>(a->clock()));
  Eigen::Matrix<S, Eigen::Dynamic, 1> r(Eigen::Index(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) r[Eigen::Index(i)] = v[i];
  return r;
}

template <class S>
void check_controller_faults(const std::string& type, bool extremes) {
  const ScenarioConfig sc = paper_scenario("circular_mismatch");
  const auto traj = make_trajectory<S>(sc.trajectory);
  const Plant<S> plant(plant_params<S>(sc));
  std::unique_ptr<Controller<S>> a = make_controller<S>(sc, type);  // never sees a bad sample
  std::unique_ptr<Controller<S>> b = make_controller<S>(sc, type);  // gets one before some valid ones
  const S T = S(sc.control_period);
  const S torque_max = S(sc.controller.backstepping.wheel_pd.torque_max);
  PlantState<S> x = sc.simulation_params<S>().initial_state;
  a->reset(x);
  b->reset(x);

  const std::vector<BadSample<S>> cases = controller_bad_samples<S>(extremes);
  const long warmup = 300;  // past adaptive-nn's warm-up, gains moving
  const long every = 4;     // a bad sample every 4th period, then 3 compared periods
  const long periods = warmup + every * long(cases.size()) + 50;
  std::size_t next_case = 0;
  long adapted_changes = 0;
  Eigen::Matrix<S, Eigen::Dynamic, 1> previous_state = adapted_state(*a);
  for (long k = 0; k < periods; ++k) {
    const S t = S(double(k) * double(T));
    const ReferenceSample<S> ref = traj->sample(t);
    if (k >= warmup && (k - warmup) % every == 0 && next_case < cases.size()) {
      const BadSample<S>& bad = cases[next_case++];
      SCOPED_TRACE(type + ": " + bad.label + " at period " + std::to_string(k));
      ReferenceSample<S> rb = ref;
      PlantState<S> xb = x;
      S dtb = T;
      bad.apply(rb, xb, dtb);
      const auto before = adapted_state(*b);
      ControlOutput<S> ob;
      const Status s = b->step(rb, xb, dtb, ob);
      if (bad.must_fault || is_fault(s)) {
        EXPECT_TRUE(is_fault(s)) << "status " << unsigned(s);
        if (bad.where == BadSample<S>::Where::dt && bad.must_fault) {
          EXPECT_TRUE(has(s, Status::fault_invalid_dt));
        } else {
          EXPECT_TRUE(has(s, Status::fault_invalid_input));
        }
        EXPECT_TRUE(ob.torque.isZero(0)) << ob.torque.transpose();
        EXPECT_TRUE(output_finite(ob));
        EXPECT_TRUE(bit_equal(adapted_state(*b), before)) << "adapted state changed by a faulted step";
      } else {
        // A valid step on an extreme input: a finite command within the
        // limits; the twins then part ways, so both start again from x.
        EXPECT_TRUE(all_finite(ob.torque)) << ob.torque.transpose();
        EXPECT_LE(ob.torque.cwiseAbs().maxCoeff(), torque_max) << ob.torque.transpose();
        EXPECT_TRUE(all_finite(ob.command) && all_finite(ob.gains)) << ob.command.transpose();
        a->reset(x);
        b->reset(x);
        previous_state = adapted_state(*a);
      }
    }
    ControlOutput<S> oa, ob;
    const Status sa = a->step(ref, x, T, oa);
    const Status sb = b->step(ref, x, T, ob);
    ASSERT_FALSE(is_fault(sa)) << type << " period " << k;
    ASSERT_EQ(unsigned(sa), unsigned(sb)) << type << " period " << k;
    ASSERT_TRUE(same_output(oa, ob)) << type << " period " << k << " (after case "
                                     << (next_case ? cases[next_case - 1].label : std::string("none")) << ")";
    ASSERT_TRUE(bit_equal(adapted_state(*a), adapted_state(*b))) << type << " period " << k;
    const auto now = adapted_state(*a);
    if (!bit_equal(now, previous_state)) ++adapted_changes;
    previous_state = now;
    ASSERT_EQ(plant.step(x, oa.torque, t, T, sc.substeps), Status::ok);
  }
  EXPECT_EQ(next_case, cases.size());
  // The comparison means something only if the adapted state really moves.
  if (!extremes && type != "fixed" && type != "computed-torque") {
    EXPECT_GT(adapted_changes, 100) << type;
  }
}

enum class ScalarKind { f64, f32 };

class ControllerFaults : public ::testing::TestWithParam<std::tuple<std::string, ScalarKind>> {};

TEST_P(ControllerFaults, BadSampleGivesFaultZeroTorqueAndLeavesStateAlone) {
  const auto& [type, kind] = GetParam();
  if (kind == ScalarKind::f64) check_controller_faults<double>(type, false);
  else check_controller_faults<float>(type, false);
}

/// ±max or a third of it in any input, dt = max or denormal: finite inputs
/// that overflow inside a step give a fault (zero torque, state unchanged,
/// the next step identical) or a valid, limited command; never NaN or Inf.
TEST_P(ControllerFaults, ExtremeFiniteInputGivesAFaultOrALimitedCommand) {
  const auto& [type, kind] = GetParam();
  if (kind == ScalarKind::f64) check_controller_faults<double>(type, true);
  else check_controller_faults<float>(type, true);
}

/// v̇_r and ω̇_r are not in the validated set: a non-finite one must still
/// never give a non-finite or out-of-limit torque.
TEST_P(ControllerFaults, NonFiniteReferenceRatesNeverGiveABadCommand) {
  // Not a structured binding: C++17 lambdas cannot capture one (Clang rejects it).
  const std::string& type = std::get<0>(GetParam());
  const ScalarKind kind = std::get<1>(GetParam());
  const auto run = [&](auto zero) {
    using S = decltype(zero);
    const ScenarioConfig sc = paper_scenario("circular");
    const auto traj = make_trajectory<S>(sc.trajectory);
    auto c = make_controller<S>(sc, type);
    const S tmax = S(sc.controller.backstepping.wheel_pd.torque_max);
    PlantState<S> x = sc.simulation_params<S>().initial_state;
    c->reset(x);
    for (int k = 0; k < 40; ++k) {
      ReferenceSample<S> r = traj->sample(S(k) * S(0.01));
      const S bad = bad_values<S>()[std::size_t(k % 3)].first;
      if (k % 2) r.v_dot = bad;
      else r.omega_dot = bad;
      ControlOutput<S> o;
      const Status s = c->step(r, x, S(0.01), o);
      EXPECT_TRUE(all_finite(o.torque)) << type << " " << k;
      EXPECT_LE(o.torque.cwiseAbs().maxCoeff(), tmax) << type;
      if (is_fault(s)) {
        EXPECT_TRUE(o.torque.isZero(0));
      }
    }
  };
  if (kind == ScalarKind::f64) run(0.0);
  else run(0.0f);
}

INSTANTIATE_TEST_SUITE_P(EveryController, ControllerFaults,
                         ::testing::Combine(::testing::ValuesIn(controller_types()),
                                            ::testing::Values(ScalarKind::f64, ScalarKind::f32)),
                         [](const auto& tp) {
                           std::string n = std::get<0>(tp.param);
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n + (std::get<1>(tp.param) == ScalarKind::f64 ? "_double" : "_float");
                         });

// ---------------------------------------------------------------------------
// The lower steps, one typed suite per class.

template <class S>
class KanayamaFaults : public ::testing::Test {};
TYPED_TEST_SUITE(KanayamaFaults, test::Scalars);

TYPED_TEST(KanayamaFaults, BadInputHoldsTheLastCommandAndResumesIdentically) {
  using S = TypeParam;
  const CircularTrajectory<S> circle;
  const KanayamaGains<S> gains;
  KanayamaController<S> a, b;
  auto pose_at = [&](int k) {
    const ReferenceSample<S> r = circle.sample(S(k) * S(0.01));
    return Vec3<S>(r.pose[0] + S(0.1), r.pose[1] - S(0.05), r.pose[2] + S(0.2));
  };
  // Every bad variant: ref (pose, v, ω), pose, gains, dt.
  struct Case {
    int where;  // 0 ref, 1 pose, 2 gains, 3 dt
    int index;
    S value;
  };
  std::vector<Case> cases;
  for (const auto& [v, n] : bad_values<S>()) {
    for (int i = 0; i < 5; ++i) cases.push_back({0, i, v});
    for (int i = 0; i < 3; ++i) cases.push_back({1, i, v});
    for (int i = 0; i < 3; ++i) cases.push_back({2, i, v});
  }
  for (int i = 0; i < 3; ++i) {
    cases.push_back({2, i, S(0)});
    cases.push_back({2, i, S(-1)});
  }
  for (const auto& [v, n] : bad_dts<S>()) cases.push_back({3, 0, v});

  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE("case where=" + std::to_string(c.where) + " index=" + std::to_string(c.index) + " value=" +
                 std::to_string(double(c.value)));
    for (int j = 0; j < 3; ++j, ++k) {  // valid periods, identical on both
      const ReferenceSample<S> r = circle.sample(S(k) * S(0.01));
      KanayamaOutput<S> oa, ob;
      const Status sa = a.step(r, pose_at(k), gains, S(0.01), oa);
      const Status sb = b.step(r, pose_at(k), gains, S(0.01), ob);
      ASSERT_EQ(unsigned(sa), unsigned(sb));
      ASSERT_TRUE(bit_equal(oa.command, ob.command) && bit_equal(oa.command_rate, ob.command_rate) &&
                  bit_equal(oa.error, ob.error) && bit_equal(oa.unlimited, ob.unlimited));
    }
    ReferenceSample<S> r = circle.sample(S(k) * S(0.01));
    Vec3<S> pose = pose_at(k);
    KanayamaGains<S> g = gains;
    S dt = S(0.01);
    if (c.where == 0) {
      if (c.index < 3) r.pose[c.index] = c.value;
      else if (c.index == 3) r.v = c.value;
      else r.omega = c.value;
    } else if (c.where == 1) {
      pose[c.index] = c.value;
    } else if (c.where == 2) {
      (c.index == 0 ? g.k_x : c.index == 1 ? g.k_y : g.k_theta) = c.value;
    } else {
      dt = c.value;
    }
    const Vec2<S> last = b.last_command();
    KanayamaOutput<S> ob;
    const Status s = b.step(r, pose, g, dt, ob);
    EXPECT_TRUE(is_fault(s));
    EXPECT_TRUE(bit_equal(ob.command, last));
    EXPECT_TRUE(ob.command_rate.isZero(0));
    EXPECT_TRUE(all_finite(ob.command) && all_finite(ob.error) && all_finite(ob.unlimited));
    EXPECT_TRUE(bit_equal(b.last_command(), last));
  }
}

template <class S>
class WheelPdFaults : public ::testing::Test {};
TYPED_TEST_SUITE(WheelPdFaults, test::Scalars);

TYPED_TEST(WheelPdFaults, BadInputGivesZeroTorqueAndResumesIdentically) {
  using S = TypeParam;
  WheelPd<S> a, b;
  test::Rng rng(7);
  struct Case {
    int where;  // 0 command, 1 measured, 2 dt
    int index;
    S value;
  };
  std::vector<Case> cases;
  for (const auto& [v, n] : bad_values<S>())
    for (int i = 0; i < 2; ++i) {
      cases.push_back({0, i, v});
      cases.push_back({1, i, v});
    }
  for (const auto& [v, n] : bad_dts<S>()) cases.push_back({2, 0, v});
  for (const Case& c : cases) {
    SCOPED_TRACE("where=" + std::to_string(c.where) + " index=" + std::to_string(c.index));
    for (int j = 0; j < 3; ++j) {
      const Vec2<S> cmd(S(rng.uniform(-10, 10)), S(rng.uniform(-10, 10)));
      const Vec2<S> meas(S(rng.uniform(-10, 10)), S(rng.uniform(-10, 10)));
      WheelPdOutput<S> oa, ob;
      ASSERT_EQ(unsigned(a.step(cmd, meas, S(0.01), oa)), unsigned(b.step(cmd, meas, S(0.01), ob)));
      ASSERT_TRUE(bit_equal(oa.torque, ob.torque) && bit_equal(oa.error_rate, ob.error_rate));
    }
    Vec2<S> cmd(S(1), S(2)), meas(S(0.5), S(0.5));
    S dt = S(0.01);
    if (c.where == 0) cmd[c.index] = c.value;
    else if (c.where == 1) meas[c.index] = c.value;
    else dt = c.value;
    WheelPdOutput<S> ob;
    ob.torque << S(3), S(4);  // a stale value must not survive
    const Status s = b.step(cmd, meas, dt, ob);
    EXPECT_TRUE(is_fault(s));
    EXPECT_TRUE(ob.torque.isZero(0));
    EXPECT_TRUE(all_finite(ob.error) && all_finite(ob.error_rate));
  }
}

template <class S>
class GainTunerFaults : public ::testing::Test {};
TYPED_TEST_SUITE(GainTunerFaults, test::Scalars);

TYPED_TEST(GainTunerFaults, BadInputLeavesGainsAloneAndResumesIdentically) {
  using S = TypeParam;
  GainTuner<S> a, b;
  test::Rng rng(11);
  auto random_inputs = [&](Vec3<S>& e, Mat32<S>& G, Mat23<S>& d) {
    for (int i = 0; i < 3; ++i) e[i] = S(rng.uniform(-0.2, 0.2));
    for (int i = 0; i < 6; ++i) G.data()[i] = S(rng.uniform(-0.01, 0.01));
    for (int i = 0; i < 6; ++i) d.data()[i] = S(rng.uniform(-0.5, 0.5));
  };
  std::vector<std::tuple<int, int, S>> cases;  // where (0 e, 1 G, 2 dvc, 3 dt), index, value
  for (const auto& [v, n] : bad_values<S>()) {
    for (int i = 0; i < 3; ++i) cases.emplace_back(0, i, v);
    for (int i = 0; i < 6; ++i) cases.emplace_back(1, i, v);
    for (int i = 0; i < 6; ++i) cases.emplace_back(2, i, v);
  }
  for (const auto& [v, n] : bad_dts<S>()) cases.emplace_back(3, 0, v);
  long moved = 0;
  for (const auto& [where, index, value] : cases) {
    SCOPED_TRACE("where=" + std::to_string(where) + " index=" + std::to_string(index));
    for (int j = 0; j < 3; ++j) {
      Vec3<S> e;
      Mat32<S> G;
      Mat23<S> d;
      random_inputs(e, G, d);
      const Vec3<S> before = a.gain_vector();
      ASSERT_EQ(unsigned(a.step(e, G, d, S(0.01))), unsigned(b.step(e, G, d, S(0.01))));
      ASSERT_TRUE(bit_equal(a.gain_vector(), b.gain_vector()));
      ASSERT_TRUE(bit_equal(a.last_gradient(), b.last_gradient()));
      moved += !bit_equal(before, a.gain_vector());
    }
    Vec3<S> e;
    Mat32<S> G;
    Mat23<S> d;
    random_inputs(e, G, d);
    S dt = S(0.01);
    if (where == 0) e[index] = value;
    else if (where == 1) G.data()[index] = value;
    else if (where == 2) d.data()[index] = value;
    else dt = value;
    const Vec3<S> gains = b.gain_vector(), grad = b.last_gradient();
    EXPECT_TRUE(is_fault(b.step(e, G, d, dt)));
    EXPECT_TRUE(bit_equal(b.gain_vector(), gains));
    EXPECT_TRUE(bit_equal(b.last_gradient(), grad));
  }
  EXPECT_GT(moved, 10);
}

template <class S>
class DirectModelFaults : public ::testing::Test {};
TYPED_TEST_SUITE(DirectModelFaults, test::Scalars);

TYPED_TEST(DirectModelFaults, BadObservationLeavesWeightsAloneAndResumesIdentically) {
  using S = TypeParam;
  DirectModelParams<S> p;
  p.warmup_periods = 0;
  DirectModel<S> a(p), b(p);
  const CircularTrajectory<S> circle;
  // Observe() uses the measured pose (the period's end) and dt; the measured
  // velocity enters only through record_command().
  std::vector<std::pair<int, S>> cases;  // index 0..2 pose, 3 = dt
  for (const auto& [v, n] : bad_values<S>())
    for (int i = 0; i < 3; ++i) cases.emplace_back(i, v);
  for (const auto& [v, n] : bad_dts<S>()) cases.emplace_back(3, v);
  int k = 0;
  auto state_at = [&](int kk) {
    const ReferenceSample<S> r = circle.sample(S(kk) * S(0.01));
    PlantState<S> x;
    x << r.pose, r.v, r.omega;
    return x;
  };
  for (const auto& [index, value] : cases) {
    SCOPED_TRACE("index=" + std::to_string(index) + " value=" + std::to_string(double(value)));
    for (int j = 0; j < 3; ++j, ++k) {
      const PlantState<S> x0 = state_at(k), x1 = state_at(k + 1);
      const Vec2<S> cmd(S(0.5) + S(0.01) * S(j), S(0.33));
      a.record_command(cmd, x0);
      b.record_command(cmd, x0);
      ASSERT_EQ(unsigned(a.observe(x1, S(0.01))), unsigned(b.observe(x1, S(0.01))));
      ASSERT_TRUE(bit_equal(a.net().V(), b.net().V()) && bit_equal(a.net().W(), b.net().W()));
      ASSERT_TRUE(bit_equal(a.sensitivity(S(0.01)), b.sensitivity(S(0.01))));
    }
    // b: the same period, first observed with a bad sample.
    const PlantState<S> x0 = state_at(k), x1 = state_at(k + 1);
    a.record_command(Vec2<S>(S(0.5), S(0.3)), x0);
    b.record_command(Vec2<S>(S(0.5), S(0.3)), x0);
    PlantState<S> bad = x1;
    S dt = S(0.01);
    if (index < 3) bad[index] = value;
    else dt = value;
    const auto V = b.net().V();
    const auto W = b.net().W();
    const auto G = b.sensitivity(S(0.01));
    EXPECT_TRUE(is_fault(b.observe(bad, dt)));
    EXPECT_TRUE(bit_equal(b.net().V(), V) && bit_equal(b.net().W(), W));
    EXPECT_TRUE(bit_equal(b.sensitivity(S(0.01)), G));
    EXPECT_TRUE(all_finite(G));
    ASSERT_EQ(unsigned(a.observe(x1, S(0.01))), unsigned(b.observe(x1, S(0.01))));
    ASSERT_TRUE(bit_equal(a.net().V(), b.net().V()) && bit_equal(a.net().W(), b.net().W()));
    ++k;
  }
  EXPECT_GT(a.trained_periods(), 50);
}

template <class S>
class PlantFaults : public ::testing::Test {};
TYPED_TEST_SUITE(PlantFaults, test::Scalars);

TYPED_TEST(PlantFaults, BadInputLeavesTheStateAlone) {
  using S = TypeParam;
  PlantParams<S> pp;
  pp.friction.viscous = S(0.05);
  pp.disturbance.amplitude << S(0.5), S(0.5);
  pp.disturbance.frequency = S(0.5);
  const Plant<S> plant(pp);
  PlantState<S> a, b;
  a << S(0.1), S(-0.2), S(0.3), S(0.4), S(0.5);
  b = a;
  const Vec2<S> tau(S(1), S(-0.5));
  struct Case {
    int where;  // 0 state, 1 torque, 2 t, 3 dt, 4 substeps
    int index;
    S value;
  };
  std::vector<Case> cases;
  for (const auto& [v, n] : bad_values<S>()) {
    for (int i = 0; i < 5; ++i) cases.push_back({0, i, v});
    for (int i = 0; i < 2; ++i) cases.push_back({1, i, v});
    cases.push_back({2, 0, v});
  }
  for (const auto& [v, n] : bad_dts<S>()) cases.push_back({3, 0, v});
  cases.push_back({4, 0, S(0)});
  cases.push_back({4, 0, S(-1)});
  S t = S(0);
  for (const Case& c : cases) {
    SCOPED_TRACE("where=" + std::to_string(c.where) + " index=" + std::to_string(c.index));
    PlantState<S> xs = b;
    Vec2<S> tq = tau;
    S tt = t, dt = S(0.01);
    int sub = 10;
    if (c.where == 0) xs[c.index] = c.value;
    else if (c.where == 1) tq[c.index] = c.value;
    else if (c.where == 2) tt = c.value;
    else if (c.where == 3) dt = c.value;
    else sub = int(c.value);
    const PlantState<S> before = xs;
    EXPECT_TRUE(is_fault(plant.step(xs, tq, tt, dt, sub)));
    EXPECT_TRUE(bit_equal(xs, before));
    // then both take the same valid step
    ASSERT_EQ(plant.step(a, tau, t, S(0.01), 10), Status::ok);
    ASSERT_EQ(plant.step(b, tau, t, S(0.01), 10), Status::ok);
    ASSERT_TRUE(bit_equal(a, b));
    t += S(0.01);
  }
}

template <class S>
class SigmoidNetFaults : public ::testing::Test {};
TYPED_TEST_SUITE(SigmoidNetFaults, test::Scalars);

TYPED_TEST(SigmoidNetFaults, BadForwardOrTrainLeavesWeightsAloneAndResumesIdentically) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  // Momentum, decay and clipping on: their hidden state must survive a fault too.
  const TrainOptions<S> opts{S(0.05), S(0.5), S(1e-3), S(10)};
  Net a(opts), b(opts);
  a.initialize(3, S(0));
  b.initialize(3, S(0));
  test::Rng rng(5);
  auto sample = [&](typename Net::Input& x, typename Net::Output& y) {
    for (int i = 0; i < 4; ++i) x[i] = S(rng.uniform(-1, 1));
    y << S(0.5) * x[0] - x[1], x[2] * x[3], std::sin(x[0]);
  };
  auto valid_round = [&](int n) {
    for (int j = 0; j < n; ++j) {
      typename Net::Input x;
      typename Net::Output y;
      sample(x, y);
      ASSERT_EQ(unsigned(a.forward(x)), unsigned(b.forward(x)));
      ASSERT_TRUE(bit_equal(a.output(), b.output()));
      ASSERT_EQ(unsigned(a.train(y)), unsigned(b.train(y)));
      ASSERT_TRUE(bit_equal(a.V(), b.V()) && bit_equal(a.W(), b.W()));
    }
  };
  valid_round(5);
  // forward with a bad input: fault, zero (finite) output, no train after it.
  for (int i = 0; i < 4; ++i)
    for (const auto& [v, n] : bad_values<S>()) {
      SCOPED_TRACE(std::string("forward x[") + std::to_string(i) + "]=" + n);
      typename Net::Input x;
      typename Net::Output y;
      sample(x, y);
      x[i] = v;
      const auto V = b.V();
      const auto W = b.W();
      EXPECT_TRUE(is_fault(b.forward(x)));
      EXPECT_TRUE(b.output().isZero(0));
      EXPECT_FALSE(b.has_forward());
      EXPECT_TRUE(is_fault(b.train(y)));
      typename Net::Jacobian J;
      EXPECT_TRUE(is_fault(b.jacobian(J)));
      EXPECT_TRUE(bit_equal(b.V(), V) && bit_equal(b.W(), W));
      valid_round(2);
    }
  // train with a bad target or learning rate after a valid forward.
  std::vector<std::pair<int, S>> cases;  // index 0..2 target, 3 learning rate
  for (const auto& [v, n] : bad_values<S>())
    for (int i = 0; i < 4; ++i) cases.emplace_back(i, v);
  cases.emplace_back(3, S(-0.1));
  for (const auto& [index, value] : cases) {
    SCOPED_TRACE("train index=" + std::to_string(index) + " value=" + std::to_string(double(value)));
    typename Net::Input x;
    typename Net::Output y;
    sample(x, y);
    ASSERT_EQ(b.forward(x), Status::ok);
    const auto V = b.V();
    const auto W = b.W();
    if (index < 3) {
      y[index] = value;
      EXPECT_TRUE(is_fault(b.train(y)));
    } else {
      EXPECT_TRUE(is_fault(b.train(y, value)));
    }
    EXPECT_TRUE(bit_equal(b.V(), V) && bit_equal(b.W(), W));
    valid_round(2);
  }
}

// ---------------------------------------------------------------------------
// Configuration files on disk: one located message per malformed class.
// (test_config_loader.cpp covers these classes through load_scenario_string;
// here: real files, nested keys, and the what() being a single line that
// starts with the file's path and the line.)

struct ConfigCase {
  const char* name;
  const char* yaml;
  int line;
  const char* key;   ///< expected e.key ("" = no key)
  const char* part;  ///< a part of the message
};

void PrintTo(const ConfigCase& c, std::ostream* os) { *os << c.name; }

class ConfigFileErrors : public ::testing::TestWithParam<ConfigCase> {};

TEST_P(ConfigFileErrors, OneMessageWithFileAndLine) {
  const ConfigCase& c = GetParam();
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("backstep_faults_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / (std::string(c.name) + ".yaml")).string();
  std::ofstream(path, std::ios::binary) << c.yaml;
  try {
    (void)io::load_scenario(path);
    ADD_FAILURE() << "no error for " << c.name;
  } catch (const io::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(e.file, path);
    EXPECT_EQ(e.line, c.line) << what;
    EXPECT_EQ(e.key, c.key) << what;
    const std::string prefix = path + ":" + std::to_string(c.line) + ": ";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    EXPECT_NE(what.find(c.part), std::string::npos) << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << e.what();
  }
  std::error_code ec;
  fs::remove(path, ec);
}

INSTANTIATE_TEST_SUITE_P(
    EveryClass, ConfigFileErrors,
    ::testing::Values(
        ConfigCase{"missing_key", "name: x\ntrajectory:\n  type: circular\n", 1, "duration", "required key missing"},
        ConfigCase{"missing_nested_key", "duration: 5\ntrajectory:\n  radius: 2\n", 2, "trajectory.type",
                   "required key missing"},
        ConfigCase{"wrong_type_sequence_for_number", "duration: [1, 2]\ntrajectory: {type: linear}\n", 1, "duration",
                   "duration"},
        ConfigCase{"wrong_type_number_for_map", "duration: 5\ntrajectory: {type: linear}\ncontroller:\n  gains: 3\n",
                   4, "controller.gains", "controller.gains"},
        ConfigCase{"wrong_type_pair", "duration: 5\ntrajectory: {type: linear}\ninitial_velocity: [1, 2, 3]\n", 3,
                   "initial_velocity", "initial_velocity"},
        ConfigCase{"out_of_range_nested",
                   "duration: 5\ntrajectory: {type: linear}\ncontroller:\n  wheel_pd:\n    torque_max: -1\n", 5,
                   "controller.wheel_pd.torque_max", "controller.wheel_pd.torque_max = -1"},
        ConfigCase{"out_of_range_unit", "duration: 5\ntrajectory: {type: linear}\nsimulation:\n  control_period: -0.01\n",
                   4, "simulation.control_period", "[s]"},
        ConfigCase{"unknown_nested_key", "duration: 5\ntrajectory:\n  type: linear\n  sped: 1\n", 4,
                   "trajectory.sped", "unknown key"},
        ConfigCase{"empty_file", "", 1, "", "empty file"},
        ConfigCase{"only_blank_lines", "\n\n\n", 1, "", "empty file"},
        ConfigCase{"not_yaml_tab", "duration: 5\ntrajectory:\n\ttype: linear\n", 3, "", "not valid YAML"},
        ConfigCase{"not_yaml_sequence_in_map", "duration: 5\n- item\n", 2, "", "not valid YAML"},
        ConfigCase{"not_yaml_binary", "\x01\x02\x03: [\n", 2, "", "not valid YAML"},
        ConfigCase{"duplicate_nested_key",
                   "duration: 5\ntrajectory: {type: linear}\ncontroller:\n  gains:\n    k_y: 1\n    k_y: 2\n", 6,
                   "controller.gains.k_y", "duplicate key (first given at line 5)"}),
    [](const auto& tp) { return std::string(tp.param.name); });

}  // namespace
}  // namespace backstep
