// Determinism: the same scenario gives a bit-identical log on two runs, for
// every controller in double and float; and two runs in two std::threads
// give the same logs as one after the other (no hidden shared state).
#include "test_support.hpp"

#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

template <class S>
std::vector<LogRow<S>> run_log(const ScenarioConfig& sc, const std::string& type) {
  ScenarioRun<S> run(sc, type);
  run.simulation().run();
  return run.simulation().log();
}

template <class S>
::testing::AssertionResult bit_identical(const std::vector<LogRow<S>>& a, const std::vector<LogRow<S>>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << a.size() << " vs " << b.size() << " rows";
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(LogRow<S>)) != 0)
      return ::testing::AssertionFailure() << "first difference in row " << i << " (t = " << a[i].t << ")";
  return ::testing::AssertionSuccess();
}

ScenarioConfig short_mismatch() {
  ScenarioConfig sc = paper_scenario("circular_mismatch");
  sc.duration = 8;
  return sc;
}

template <class S>
class Determinism : public ::testing::Test {};
TYPED_TEST_SUITE(Determinism, test::Scalars);

TYPED_TEST(Determinism, TwoRunsGiveBitIdenticalLogs) {
  using S = TypeParam;
  const ScenarioConfig sc = short_mismatch();
  for (const std::string& type : controller_types()) {
    const auto a = run_log<S>(sc, type);
    const auto b = run_log<S>(sc, type);
    ASSERT_FALSE(a.empty());
    EXPECT_TRUE(bit_identical(a, b)) << type;
  }
}

TYPED_TEST(Determinism, TwoThreadsGiveTheSameLogsAsOneAfterTheOther) {
  using S = TypeParam;
  const ScenarioConfig sc = short_mismatch();
  const std::vector<std::string>& types = controller_types();
  for (std::size_t i = 0; i < types.size(); ++i) {
    const std::string& ta = types[i];
    const std::string& tb = types[(i + 2) % types.size()];  // a different controller alongside
    const auto seq_a = run_log<S>(sc, ta);
    const auto seq_b = run_log<S>(sc, tb);
    std::vector<LogRow<S>> par_a, par_b;
    std::thread th_a([&] { par_a = run_log<S>(sc, ta); });
    std::thread th_b([&] { par_b = run_log<S>(sc, tb); });
    th_a.join();
    th_b.join();
    EXPECT_TRUE(bit_identical(seq_a, par_a)) << ta;
    EXPECT_TRUE(bit_identical(seq_b, par_b)) << tb;
  }
}

}  // namespace
}  // namespace backstep
