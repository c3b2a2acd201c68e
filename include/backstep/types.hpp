// Floor 1: the vocabulary every other header speaks.
//
// Fixed-size Eigen aliases, the status a real-time step returns, angle
// wrapping, finiteness checks and the construction-time validation error.
// Real-time safe: everything here is allocation-free and noexcept except
// `throw_if_invalid`, which is only ever called at construction.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#define BACKSTEP_HAS_EXCEPTIONS 1
#else
#define BACKSTEP_HAS_EXCEPTIONS 0
#include <cstdlib>
#endif

namespace backstep {

/// A column 2-vector of Scalar (a body velocity, a wheel pair, a command).
template <class Scalar> using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
/// A column 3-vector of Scalar (a pose x, y, θ, an error, a gain triple).
template <class Scalar> using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
/// A column 5-vector of Scalar (the plant's state: pose and body velocity).
template <class Scalar> using Vec5 = Eigen::Matrix<Scalar, 5, 1>;
/// A 2×2 matrix of Scalar.
template <class Scalar> using Mat2 = Eigen::Matrix<Scalar, 2, 2>;
/// A 3×3 matrix of Scalar.
template <class Scalar> using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
/// A 3×2 matrix of Scalar (a pose's sensitivity to a 2-vector).
template <class Scalar> using Mat32 = Eigen::Matrix<Scalar, 3, 2>;
/// A 2×3 matrix of Scalar.
template <class Scalar> using Mat23 = Eigen::Matrix<Scalar, 2, 3>;

/// Outcome of one real-time step. Values are bit flags so a step can report
/// several conditions at once (a saturated torque during a limited command).
/// With `fault_invalid_input` or `fault_invalid_dt` set the output is the safe
/// fallback (zero torque, state unchanged), not a computed command.
enum class Status : std::uint16_t {
  ok = 0,
  command_limited = 1u << 0,   ///< a velocity, acceleration or jerk limit clipped v_c or ω_c
  torque_saturated = 1u << 1,  ///< at least one wheel torque hit its limit
  gains_clipped = 1u << 2,     ///< gain projection hit K_min or K_max
  traction_limited = 1u << 3,  ///< the summed torque (or v̇_c) was clipped to the traction and tipping limits
  watchdog_braking = 1u << 4,  ///< no valid measurement for controller.watchdog.timeout: braking to rest open loop
  command_held = 1u << 5,      ///< the last command was held: its planner (the NMPC) failed or ran out of iterations
  fault_invalid_input = 1u << 6,  ///< NaN/Inf in a measurement, reference or parameter
  fault_invalid_dt = 1u << 7,     ///< dt was zero, negative or not finite
  watchdog_holding = 1u << 8,     ///< the watchdog's brake has brought the estimate to rest: zero wheel speed held
  posture = 1u << 9,              ///< the reference is at rest: the posture-stabilising law ran (kanayama.hpp)
};

/// The union of two sets of status flags.
constexpr Status operator|(Status a, Status b) noexcept {
  return static_cast<Status>(static_cast<std::uint16_t>(a) | static_cast<std::uint16_t>(b));
}
/// Adds the flags of b to a.
constexpr Status& operator|=(Status& a, Status b) noexcept { return a = a | b; }
/// True when s has the bit of flag set.
constexpr bool has(Status s, Status flag) noexcept {
  return (static_cast<std::uint16_t>(s) & static_cast<std::uint16_t>(flag)) != 0;
}
/// True when the step produced its safe fallback instead of a command.
constexpr bool is_fault(Status s) noexcept {
  return has(s, Status::fault_invalid_input) || has(s, Status::fault_invalid_dt);
}

/// sin a and cos a. For |a| < 0.1, the common case of a heading error or a
/// heading change over one step, Taylor series to a⁹ and a⁸ (the next terms
/// are below 3e-17 relative) with constant coefficients, no libm call;
/// std::sin/cos beyond. Agrees with std::sin/cos to an ulp or two.
/// For |a| < 1e-3 (a plant substage: δ = h ω / 2 ≈ 1e-4) the series to a⁵
/// and a⁴ is as exact (next terms below 2e-22) and half the work.
template <class Scalar>
EIGEN_ALWAYS_INLINE void sin_cos(Scalar a, Scalar& sin_a, Scalar& cos_a) noexcept {
  if (std::abs(a) < Scalar(1e-3)) {
    const Scalar a2 = a * a;
    cos_a = Scalar(1) - a2 * (Scalar(1.0 / 2) - a2 * Scalar(1.0 / 24));
    sin_a = a * (Scalar(1) - a2 * (Scalar(1.0 / 6) - a2 * Scalar(1.0 / 120)));
  } else if (std::abs(a) < Scalar(0.1)) {
    const Scalar a2 = a * a;
    cos_a = Scalar(1) -
            a2 * (Scalar(1.0 / 2) - a2 * (Scalar(1.0 / 24) - a2 * (Scalar(1.0 / 720) - a2 * Scalar(1.0 / 40320))));
    sin_a = a * (Scalar(1) -
                 a2 * (Scalar(1.0 / 6) - a2 * (Scalar(1.0 / 120) - a2 * (Scalar(1.0 / 5040) - a2 * Scalar(1.0 / 362880)))));
  } else {
    sin_a = std::sin(a);
    cos_a = std::cos(a);
  }
}

/// Wrap an angle to (−π, π].
template <class Scalar>
Scalar wrap_angle(Scalar a) noexcept {
  const Scalar pi = Scalar(EIGEN_PI);
  const Scalar two_pi = Scalar(2) * pi;
  if (a > -pi && a <= pi) return a;  // the common case, no libm call
  a = std::fmod(a + pi, two_pi);
  if (a <= Scalar(0)) a += two_pi;
  return a - pi;
}

/// True when a is neither NaN nor infinite.
template <class Scalar>
bool is_finite(Scalar a) noexcept {
  return std::isfinite(a);
}

/// True when every entry of m is finite (one vectorised reduction, no branch per entry).
template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) noexcept {
  // (m − m) is zero only for finite entries, NaN and Inf give NaN, so the
  // sum is zero exactly when all are finite: one branch-free, vectorised
  // reduction (.all() would branch per entry).
  return (m.derived().array() - m.derived().array()).sum() == 0;
}

/// True when dt can be a time step: finite and > 0.
template <class Scalar>
bool valid_dt(Scalar dt) noexcept {
  return std::isfinite(dt) && dt > Scalar(0);
}

/// A construction-time validation failure: the key, the offending value and
/// what was expected. `key == nullptr` means valid. Kept free of std::string
/// so the core can validate in builds without exceptions or heap.
struct ParamError {
  /// The failing parameter's name, or nullptr when valid.
  const char* key = nullptr;
  /// The value it had.
  double value = 0.0;
  /// What it should have been, e.g. "a finite value > 0".
  const char* expected = nullptr;

  /// True when no check failed.
  constexpr bool ok() const noexcept { return key == nullptr; }
  /// "key = value: expected what", the text of the exception and of the loader's errors.
  std::string message() const {
    return std::string(key) + " = " + format_value(value) + ": expected " + expected;
  }

 private:
  static std::string format_value(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
  }
};

/// An error naming key unless v is finite and > 0 (the validators chain these
/// helpers and return the first failure).
template <class Scalar>
inline ParamError check_positive(const char* key, Scalar v) noexcept {
  return (std::isfinite(v) && v > Scalar(0)) ? ParamError{}
                                             : ParamError{key, double(v), "a finite value > 0"};
}
/// An error naming key unless v is finite and >= 0.
template <class Scalar>
inline ParamError check_nonnegative(const char* key, Scalar v) noexcept {
  return (std::isfinite(v) && v >= Scalar(0)) ? ParamError{}
                                              : ParamError{key, double(v), "a finite value >= 0"};
}
/// An error naming key unless v is finite and not zero.
template <class Scalar>
inline ParamError check_nonzero(const char* key, Scalar v) noexcept {
  return (std::isfinite(v) && v != Scalar(0)) ? ParamError{}
                                              : ParamError{key, double(v), "a finite value != 0 (negative: backwards)"};
}
/// An error naming key unless v is finite.
template <class Scalar>
inline ParamError check_finite(const char* key, Scalar v) noexcept {
  return std::isfinite(v) ? ParamError{} : ParamError{key, double(v), "a finite number"};
}

/// Thrown at construction when parameters are invalid (never from a step).
class InvalidParameter : public std::invalid_argument {
 public:
  /// The exception for the failure e; what() is e.message().
  explicit InvalidParameter(const ParamError& e)
      : std::invalid_argument(e.message()), key_(e.key) {}
  /// The name of the parameter that failed (e.g. "robot.wheel_radius").
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// Construction-time guard. Without exceptions (firmware builds) an invalid
/// parameter set is a programming error: validate() first, or this aborts.
inline void throw_if_invalid(const ParamError& e) {
  if (e.ok()) return;
#if BACKSTEP_HAS_EXCEPTIONS
  throw InvalidParameter(e);
#else
  std::abort();
#endif
}

}  // namespace backstep
