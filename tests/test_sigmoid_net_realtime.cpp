// SigmoidNet's real-time guarantees: faults (non-finite or overflowing
// input) leave the weights unchanged, the steps never allocate, 1-wide
// layers work, and AffineMap maps a range onto the unit interval.

#include "backstep/sigmoid_net_text.hpp"
#include "support/sigmoid_net_testing.hpp"

namespace {

using namespace sigmoid_net_testing;

template <class T>
class SigmoidNetRealTime : public ::testing::Test {};
TYPED_TEST_SUITE(SigmoidNetRealTime, Scalars);

// ---- faults ----

TYPED_TEST(SigmoidNetRealTime, NonFiniteInputsFaultAndLeaveWeightsUnchanged) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>;
  Net net(test_lo<S>(), test_hi<S>());
  net.initialize(6, S(0));
  const auto V0 = net.V();
  const auto W0 = net.W();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();

  typename Net::Input x(S(0.1), nan, S(0.3), S(0.4));
  EXPECT_EQ(net.forward(x), Status::fault_invalid_input);
  EXPECT_TRUE(backstep::all_finite(net.output()));
  EXPECT_TRUE(net.output().isZero(0));
  typename Net::Jacobian J = Net::Jacobian::Constant(S(7));
  EXPECT_EQ(net.jacobian(J), Status::fault_invalid_input);
  EXPECT_TRUE(J.isZero(0));
  EXPECT_EQ(net.train(Net::Output::Zero()), Status::fault_invalid_input);
  x(1) = inf;
  EXPECT_EQ(net.forward(x), Status::fault_invalid_input);

  x(1) = S(0.2);
  ASSERT_EQ(net.forward(x), Status::ok);
  EXPECT_EQ(net.train(typename Net::Output(S(0), nan, S(0))), Status::fault_invalid_input);
  EXPECT_EQ(net.train(typename Net::Output(inf, S(0), S(0))), Status::fault_invalid_input);
  EXPECT_TRUE(std::isnan(net.loss(typename Net::Output(S(0), nan, S(0)))));
  typename Net::WeightsV dV;
  typename Net::WeightsW dW;
  EXPECT_EQ(net.loss_gradient(typename Net::Output(S(0), nan, S(0)), dV, dW),
            Status::fault_invalid_input);
  EXPECT_TRUE(dV.isZero(0) && dW.isZero(0));
  EXPECT_EQ(net.train(Net::Output::Zero(), nan), Status::fault_invalid_input);
  EXPECT_EQ(net.train(Net::Output::Zero(), -inf), Status::fault_invalid_input);
  EXPECT_EQ(net.train(Net::Output::Zero(), S(-1)), Status::fault_invalid_input);
  EXPECT_TRUE(bit_equal(net.V(), V0));
  EXPECT_TRUE(bit_equal(net.W(), W0));
  EXPECT_TRUE(net.has_forward());  // the faulted train calls kept the activations
  EXPECT_TRUE(backstep::all_finite(net.output()));
}

TYPED_TEST(SigmoidNetRealTime, OverflowingStepFaultsAndLeavesWeightsUnchanged) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  TrainOptions<S> opts;
  opts.momentum = S(0.5);
  Net net(opts);
  net.initialize(6, S(1));
  const typename Net::Input x(S(1), S(2), S(-1), S(0.5));
  // A finite target and a finite learning rate whose product overflows.
  const typename Net::Output t = Net::Output::Constant(std::numeric_limits<S>::max() / S(4));
  net.forward(x);
  const auto V0 = net.V();
  const auto W0 = net.W();
  EXPECT_EQ(net.train(t, std::numeric_limits<S>::max()), Status::fault_invalid_input);
  EXPECT_TRUE(bit_equal(net.V(), V0));
  EXPECT_TRUE(bit_equal(net.W(), W0));
  // Momentum state unchanged too: the next ordinary step is plain SGD.
  typename Net::WeightsV gV;
  typename Net::WeightsW gW;
  const typename Net::Output t2 = Net::Output::Constant(S(0.5));
  net.loss_gradient(t2, gV, gW);
  ASSERT_EQ(net.train(t2, S(0.1)), Status::ok);
  EXPECT_LE((net.V() - (V0 - S(0.1) * gV)).cwiseAbs().maxCoeff(), Tol<S>::step);
  EXPECT_TRUE(backstep::all_finite(net.V()) && backstep::all_finite(net.W()));
}

TYPED_TEST(SigmoidNetRealTime, ExtremeInputsStayFinite) {
  using S = TypeParam;
  SigmoidNet<S, 4, 32, 3, OutputKind::scaled_sigmoid> net(test_lo<S>(), test_hi<S>());
  net.initialize(2, S(3));
  const S big = std::numeric_limits<S>::max() / S(8);
  using In = typename decltype(net)::Input;
  // Large inputs saturate the hidden layer; absurd ones (V x̄ overflowing to
  // inf − inf) fault. Either way the output is finite and inside the range.
  int ok = 0;
  for (const In& x : {In(big, -big, big, -big), In(-big, -big, -big, -big), In(S(1e4), 0, 0, 0),
                      In(S(-1e30), S(1e30), 0, 0)}) {
    const Status st = net.forward(x);
    EXPECT_TRUE(backstep::all_finite(net.output()));
    typename decltype(net)::Jacobian J;
    if (st == Status::ok) {
      ++ok;
      EXPECT_TRUE((net.output().array() >= test_lo<S>().array()).all());
      EXPECT_TRUE((net.output().array() <= test_hi<S>().array()).all());
      ASSERT_EQ(net.jacobian(J), Status::ok);
      EXPECT_TRUE(backstep::all_finite(J));
    } else {
      EXPECT_EQ(st, Status::fault_invalid_input);
      EXPECT_TRUE(net.output().isZero(0));
      EXPECT_EQ(net.jacobian(J), Status::fault_invalid_input);
    }
  }
  EXPECT_GE(ok, 2);
}

// ---- real-time safety ----

static_assert(noexcept(std::declval<SigmoidNet<double, 4, 10, 3>&>().forward(
    std::declval<const Eigen::Vector4d&>())));
static_assert(noexcept(std::declval<SigmoidNet<double, 4, 10, 3>&>().train(
    std::declval<const Eigen::Vector3d&>(), 0.1)));
static_assert(noexcept(std::declval<const SigmoidNet<double, 4, 10, 3>&>().jacobian(
    std::declval<Eigen::Matrix<double, 3, 4>&>())));

TEST(SigmoidNetNoAlloc, GuardsAreLive) {
  // The counting operator new sees allocations ...
  const long before = backstep::test::allocation_count();
  // (a call of the function itself: a new-expression's pair may be elided)
  void* p = ::operator new(sizeof(int));
  ::operator delete(p);
  const std::vector<double> buffer(16);
  backstep::test::keep_alive(buffer.data());
  EXPECT_EQ(backstep::test::allocation_count() - before, 2);
  // ... and Eigen's guard aborts on a heap allocation.
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(16);
        v.setZero();
        std::printf("%g\n", v.sum());
      },
      "");
}

template <class Net>
void run_steps_without_allocation() {
  using S = typename Net::Output::Scalar;
  TrainOptions<S> opts;
  opts.learning_rate = S(0.01);
  opts.momentum = S(0.9);
  opts.weight_decay = S(1e-4);
  opts.gradient_clip = S(1);
  Net net = make_net<Net>(opts);
  net.initialize(1, S(0));
  Rng rng(3);
  typename Net::Input xs[64];
  typename Net::Output ts[64];
  for (int k = 0; k < 64; ++k) {
    xs[k] = rng.vector<typename Net::Input>(-1.0, 1.0);
    ts[k] = rng.vector<typename Net::Output>(0.0, 0.4);
  }
  typename Net::Input bad = xs[0];
  bad(2) = std::numeric_limits<S>::quiet_NaN();
  typename Net::Jacobian J;
  typename Net::template JacobianColumns<2> J2;
  typename Net::WeightsV dV;
  typename Net::WeightsW dW;
  int faults = 0;
  S sink = 0;

  const long before = backstep::test::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 1000; ++k) {
    const auto& x = xs[k % 64];
    const auto& t = ts[k % 64];
    faults += is_fault(net.forward(x));
    faults += is_fault(net.jacobian(J));
    faults += is_fault(net.template jacobian_columns<0, 2>(J2));
    faults += is_fault(net.loss_gradient(t, dV, dW));
    sink += net.loss(t) + J(0, 0) + J2(1, 1);
    faults += is_fault(net.train(t));
    // Fault paths as well.
    faults -= is_fault(net.forward(bad));
    faults -= is_fault(net.train(t));
  }
  Eigen::internal::set_is_malloc_allowed(true);
  const long allocations = backstep::test::allocation_count() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(faults, -2000);
  EXPECT_TRUE(std::isfinite(sink));
}

TYPED_TEST(SigmoidNetRealTime, RealTimeStepsDoNotAllocate) {
  using S = TypeParam;
  run_steps_without_allocation<SigmoidNet<S, 4, 10, 3>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 16, 3>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 32, 3>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 32, 3, OutputKind::scaled_sigmoid>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 16, 3, OutputKind::scaled_sigmoid>>();
}

// ---- unusual sizes (storage-order corner cases: 1-wide layers) ----

template <class Net>
void check_small_net(Net net) {
  using S = typename Net::Output::Scalar;
  net.initialize(21, S(1));
  Rng rng(4);
  const auto x = rng.vector<typename Net::Input>(-1.0, 1.0);
  ASSERT_EQ(net.forward(x), Status::ok);
  typename Net::Jacobian J;
  ASSERT_EQ(net.jacobian(J), Status::ok);
  auto ref = to_double(net);
  EXPECT_LE(rel_error(J, fd_jacobian(ref, x.template cast<double>())), Tol<S>::jacobian);
  typename Net::template JacobianColumns<1> J0;
  ASSERT_EQ((net.template jacobian_columns<0, 1>(J0)), Status::ok);
  EXPECT_TRUE(J0.isApprox(J.template leftCols<1>()));
  const typename Net::Output t = net.output() * S(0.9);
  const S l0 = net.loss(t);
  ASSERT_EQ(net.train(t, S(0.05)), Status::ok);
  net.forward(x);
  EXPECT_LT(net.loss(t), l0);
  Net copy = net;
  copy.initialize(1, S(0));
  std::string err;
  ASSERT_TRUE(from_text(copy, to_text(net), &err)) << err;
  EXPECT_TRUE(bit_equal(copy.V(), net.V()));
  EXPECT_TRUE(bit_equal(copy.W(), net.W()));
}

TEST(SigmoidNetSizes, OneWideLayersWork) {
  check_small_net(SigmoidNet<double, 1, 1, 1>());
  check_small_net(SigmoidNet<double, 3, 5, 1>());
  check_small_net(SigmoidNet<float, 1, 3, 2>());
  using Wide = SigmoidNet<double, 2, 1, 4, OutputKind::scaled_sigmoid>;
  check_small_net(Wide(Wide::Output::Constant(-1), Wide::Output::Constant(1)));
  using One = SigmoidNet<float, 1, 1, 1, OutputKind::scaled_sigmoid>;
  check_small_net(One(One::Output::Constant(-2.f), One::Output::Constant(3.f)));
}

// ---- normalisation helper ----

TYPED_TEST(SigmoidNetRealTime, AffineMapMapsRangeToUnitInterval) {
  using S = TypeParam;
  using Map = backstep::AffineMap<S, 4>;
  const typename Map::Vector lo(S(-1), S(0), S(2), S(-10));
  const typename Map::Vector hi(S(1), S(4), S(3), S(10));
  const Map m = Map::from_range(lo, hi);
  EXPECT_LE((m.apply(lo) + Map::Vector::Ones()).cwiseAbs().maxCoeff(), S(1e-6));
  EXPECT_LE((m.apply(hi) - Map::Vector::Ones()).cwiseAbs().maxCoeff(), S(1e-6));
  const typename Map::Vector x(S(0.3), S(1), S(2.5), S(-7));
  EXPECT_LE((m.invert(m.apply(x)) - x).cwiseAbs().maxCoeff(), S(1e-5));
  const Map id;
  EXPECT_TRUE(id.apply(x) == x);
}

}  // namespace
