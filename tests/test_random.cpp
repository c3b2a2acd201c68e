// The counter-based random numbers (backstep/random.hpp): a pure function
// of (seed, stream, counter), streams independent, the moments of a
// standard normal, Bernoulli frequencies.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "backstep/random.hpp"

namespace backstep {
namespace {

TEST(CounterRandom, IsAPureFunctionOfSeedStreamAndCounter) {
  // The same triple gives the same bits in any order of calls.
  const std::uint64_t a = random_bits(7, RandomStream::pose_noise, 1000);
  for (std::uint64_t k = 0; k < 100; ++k) (void)random_bits(7, RandomStream::pose_noise, k);
  EXPECT_EQ(random_bits(7, RandomStream::pose_noise, 1000), a);
  // Any change of seed, stream or counter changes them.
  EXPECT_NE(random_bits(8, RandomStream::pose_noise, 1000), a);
  EXPECT_NE(random_bits(7, RandomStream::velocity_noise, 1000), a);
  EXPECT_NE(random_bits(7, RandomStream::pose_noise, 1001), a);
  // No repeats over a run's worth of counters (10^5 of them).
  std::set<std::uint64_t> seen;
  for (std::uint64_t k = 0; k < 100000; ++k) seen.insert(random_bits(1, RandomStream::dropout, k));
  EXPECT_EQ(seen.size(), 100000u);
}

TEST(CounterRandom, UniformIsInTheOpenClosedUnitInterval) {
  EXPECT_GT(uniform_open0(0), 0.0);
  EXPECT_EQ(uniform_open0(~std::uint64_t(0)), 1.0);
  double sum = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) sum += uniform_open0(random_bits(3, RandomStream::dropout, std::uint64_t(k)));
  EXPECT_NEAR(sum / n, 0.5, 4 * std::sqrt(1.0 / 12 / n));  // 4 standard errors
}

TEST(CounterRandom, GaussianHasStandardMomentsAndIndependentStreams) {
  const int n = 100000;
  double m1 = 0, m2 = 0, m4 = 0, cross = 0, cross_streams = 0;
  for (int k = 0; k < n; ++k) {
    const Vec2<double> g = gaussian_pair(11, RandomStream::torque_noise, std::uint64_t(k));
    const Vec2<double> h = gaussian_pair(11, RandomStream::velocity_noise, std::uint64_t(k));
    m1 += g[0] + g[1];
    m2 += g[0] * g[0] + g[1] * g[1];
    m4 += std::pow(g[0], 4) + std::pow(g[1], 4);
    cross += g[0] * g[1];
    cross_streams += g[0] * h[0];
  }
  const double N = 2.0 * n;
  // Standard errors: mean 1/√N, variance √(2/N), 4th moment √(96/N), products 1/√n.
  EXPECT_NEAR(m1 / N, 0.0, 4 / std::sqrt(N));
  EXPECT_NEAR(m2 / N, 1.0, 4 * std::sqrt(2 / N));
  EXPECT_NEAR(m4 / N, 3.0, 4 * std::sqrt(96 / N));
  EXPECT_NEAR(cross / n, 0.0, 4 / std::sqrt(double(n)));
  EXPECT_NEAR(cross_streams / n, 0.0, 4 / std::sqrt(double(n)));
}

TEST(CounterRandom, BernoulliFrequencyMatchesItsProbability) {
  for (const double p : {0.0, 0.05, 0.5, 1.0}) {
    int hits = 0;
    const int n = 100000;
    for (int k = 0; k < n; ++k) hits += bernoulli(p, 5, RandomStream::dropout, std::uint64_t(k));
    EXPECT_NEAR(double(hits) / n, p, 4 * std::sqrt(p * (1 - p) / n) + 1e-12) << p;
  }
}

}  // namespace
}  // namespace backstep
