// Floor 1: counter-based random numbers for the simulated imperfections
// (sensor noise, dropout, torque noise).
//
// A value is a pure function of (seed, stream, counter): the noise of period
// k of a run does not depend on what was drawn before, on other runs in
// other threads or processes, or on how a sweep splits its runs, so a run is
// byte-identical when repeated. The mixer is SplitMix64's finaliser (Steele,
// Lea & Flood, OOPSLA 2014): counter k of a stream is SplitMix64's k-th
// output from a state derived from (seed, stream). Real-time safe.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "backstep/types.hpp"

namespace backstep {

/// SplitMix64's output function: a bijective avalanche of 64 bits.
constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

namespace detail {

/// SplitMix64 as a sequential generator (Steele, Lea & Flood 2014; Vigna's
/// splitmix64.c): state += γ, output mix64(state). Tiny, portable, the same
/// stream everywhere: SigmoidNet's initialisation, the identification run's
/// excitation, the tests' random inputs.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() noexcept {
    state += 0x9e3779b97f4a7c15ULL;  // SplitMix64's increment γ
    return mix64(state);
  }
  /// Uniform in [−1, 1), computed in double so float and double nets agree.
  double symmetric() noexcept {
    return double(next() >> 11) * 0x1.0p-52 - 1.0;
  }
};

}  // namespace detail

/// What a stream of random numbers is for; one stream per kind, so adding
/// noise to one channel never changes another's.
enum class RandomStream : std::uint64_t {
  pose_noise = 1,
  velocity_noise = 2,
  dropout = 3,
  torque_noise = 4,
};

/// 64 random bits for (seed, stream, counter).
constexpr std::uint64_t random_bits(std::uint64_t seed, RandomStream stream, std::uint64_t counter) noexcept {
  constexpr std::uint64_t kGamma = 0x9e3779b97f4a7c15ULL;  // SplitMix64's increment
  const std::uint64_t state = mix64(seed ^ mix64(static_cast<std::uint64_t>(stream) * kGamma));
  return mix64(state + (counter + 1) * kGamma);
}

/// A uniform number in (0, 1] from the top bits the scalar holds (53 for
/// double, 24 for float; never 0: safe for log).
template <class Scalar = double>
constexpr Scalar uniform_open0(std::uint64_t bits) noexcept {
  constexpr int kBits = std::numeric_limits<Scalar>::digits;
  return (Scalar(bits >> (64 - kBits)) + Scalar(1)) * (Scalar(1) / Scalar(std::uint64_t(1) << kBits));
}

/// Two independent standard normal samples for (seed, stream, counter), by
/// the Box–Muller transform of two uniforms (sub-counters 2k and 2k + 1),
/// in the caller's scalar (float on a firmware target: no double math).
template <class Scalar = double>
Vec2<Scalar> gaussian_pair(std::uint64_t seed, RandomStream stream, std::uint64_t counter) noexcept {
  const Scalar u1 = uniform_open0<Scalar>(random_bits(seed, stream, 2 * counter));
  const Scalar u2 = uniform_open0<Scalar>(random_bits(seed, stream, 2 * counter + 1));
  const Scalar r = std::sqrt(Scalar(-2) * std::log(u1));
  const Scalar a = Scalar(2 * EIGEN_PI) * u2;
  return Vec2<Scalar>(r * std::cos(a), r * std::sin(a));
}

/// Three independent standard normal samples (two Box–Muller pairs).
template <class Scalar = double>
Vec3<Scalar> gaussian_triple(std::uint64_t seed, RandomStream stream, std::uint64_t counter) noexcept {
  const Vec2<Scalar> a = gaussian_pair<Scalar>(seed, stream, 2 * counter);
  const Vec2<Scalar> b = gaussian_pair<Scalar>(seed, stream, 2 * counter + 1);
  return Vec3<Scalar>(a[0], a[1], b[0]);
}

/// True with probability p for (seed, stream, counter).
constexpr bool bernoulli(double p, std::uint64_t seed, RandomStream stream, std::uint64_t counter) noexcept {
  return uniform_open0<double>(random_bits(seed, stream, counter)) <= p;
}

}  // namespace backstep
