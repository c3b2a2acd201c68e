// Floor 3: what the controller sees of the robot: the measurement chain of
// a real base, simulated. All of it is off by default (the controller sees
// the true state, the paper's ideal loop) and none of it is inside a
// controller: the simulation puts it between the plant and the controller.
//
// One period k (at t_k = k T) of the chain, in order:
//  1. encoders: the true wheel angles, quantised to `encoder_ticks_per_rev`
//     (0: exact); the wheel speeds are the tick differences over the period
//     (with exact angles, the true body velocity is used instead);
//  2. feedback: the true pose, or odometry: the pose integrated from the
//     encoders' angle increments by exact-arc dead reckoning with the
//     robot's nominal R and L, as a robot does (so it drifts with the
//     quantisation, the noise and any error in R and L);
//  3. noise: Gaussian, on the pose [σx, σy, σθ] and the velocity [σv, σω];
//  4. delay: the controller gets at t_k the measurement of t_k − delay (a
//     whole number of periods; before t = delay, the first one);
//  5. loss: with probability `dropout` per period, and throughout
//     `blackout` [t_start, t_end), the measurement is missing: the
//     controller gets NaN, so its fault path runs.
// Every random draw is counter-based (random.hpp): a run is reproducible
// and independent of any other run. `measure` is real-time safe; the
// delay line is allocated at construction.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "backstep/kinematics.hpp"
#include "backstep/plant.hpp"
#include "backstep/random.hpp"

namespace backstep {

/// Where the controller's pose comes from.
enum class Feedback : std::uint8_t {
  truth,     ///< the true pose (with the noise and delay configured)
  odometry,  ///< dead reckoning from the wheel encoders
};

/// The measurement chain's settings (the `sensors.*` keys); the defaults are the ideal loop.
template <class Scalar>
struct SensorParams {
  /// Where the pose comes from: the truth or the encoders' odometry.
  Feedback feedback = Feedback::truth;
  int encoder_ticks_per_rev = 0;                        ///< 0 = exact wheel angles
  Vec3<Scalar> pose_noise = Vec3<Scalar>::Zero();       ///< [σx, σy, σθ] [m, m, rad]
  Vec2<Scalar> velocity_noise = Vec2<Scalar>::Zero();   ///< [σv, σω] [m/s, rad/s]
  Scalar delay = Scalar(0);                             ///< [s], a whole number of control periods
  Scalar dropout = Scalar(0);                           ///< probability per period that a measurement is lost
  Vec2<Scalar> blackout = Vec2<Scalar>::Constant(std::numeric_limits<Scalar>::infinity());  ///< [t_start, t_end) [s]
  std::uint64_t seed = 1;                               ///< of the noise and the dropouts
  WheelGeometry<Scalar> odometry_geometry;              ///< the robot's nominal R, L (odometry's, not the plant's)

  /// True when the controller sees the true state: nothing to simulate.
  bool ideal() const noexcept {
    return feedback == Feedback::truth && encoder_ticks_per_rev == 0 && (pose_noise.array() == 0).all() &&
           (velocity_noise.array() == 0).all() && delay == Scalar(0) && dropout == Scalar(0) && !has_blackout();
  }
  /// True when a blackout interval [t_start, t_end) is set.
  bool has_blackout() const noexcept { return blackout[0] < blackout[1]; }

  /// The delay in control periods (valid only after validate(period)).
  long delay_periods(Scalar period) const noexcept { return long(std::llround(double(delay) / double(period))); }

  /// The first setting out of range (the delay must be a whole number of periods of length period), or
  /// no error.
  ParamError validate(Scalar period) const noexcept {
    ParamError e;
    if (encoder_ticks_per_rev < 0 || encoder_ticks_per_rev > (1 << 24))
      return {"sensors.encoder_ticks_per_rev", double(encoder_ticks_per_rev), "an integer in [0, 16777216] (0 = exact)"};
    const char* pn[3] = {"sensors.pose_noise[0]", "sensors.pose_noise[1]", "sensors.pose_noise[2]"};
    for (int i = 0; i < 3; ++i)
      if (!(e = check_nonnegative(pn[i], pose_noise[i])).ok()) return e;
    if (!(e = check_nonnegative("sensors.velocity_noise[0]", velocity_noise[0])).ok()) return e;
    if (!(e = check_nonnegative("sensors.velocity_noise[1]", velocity_noise[1])).ok()) return e;
    if (!(e = check_nonnegative("sensors.delay", delay)).ok()) return e;
    const double periods = double(delay) / double(period);
    if (std::abs(periods - std::round(periods)) > 1e-6 * std::max(1.0, periods))
      return {"sensors.delay", double(delay), "a whole number of control periods (simulation.control_period)"};
    if (periods > 100000) return {"sensors.delay", double(delay), "at most 100000 control periods"};
    if (!(dropout >= Scalar(0) && dropout <= Scalar(1))) return {"sensors.dropout", double(dropout), "in [0, 1]"};
    if (std::isnan(blackout[0]) || std::isnan(blackout[1]) || (has_blackout() && !std::isfinite(blackout[0])))
      return {"sensors.blackout", double(blackout[0]), "[t_start, t_end] with t_start finite and <= t_end"};
    return odometry_geometry.validate();
  }
};

/// The measurement chain of the file comment, one period at a time.
template <class Scalar>
class SensorModel {
 public:
  /// Validates (throws InvalidParameter); allocates the delay line.
  SensorModel(const SensorParams<Scalar>& p, Scalar period)
      : p_((throw_if_invalid(p.validate(period)), p)), period_(period), delay_(p.delay_periods(period)) {
    line_.resize(std::size_t(delay_ + 1));
  }

  /// Start over at the true state at t = 0. Real-time safe.
  void reset(const PlantState<Scalar>& truth) noexcept {
    odometry_ = truth.template head<3>();
    angle_.setZero();
    ticks_.setZero();
    for (auto& m : line_) m = truth;
    written_ = 0;
  }

  /// The measurement the controller gets at period k (t_k = k T), from the
  /// true state at t_k and the true wheel angle change over the period that
  /// just ended (zero at k = 0). NaN when the measurement is missing.
  /// Real-time safe.
  PlantState<Scalar> measure(long k, const PlantState<Scalar>& truth, const Vec2<Scalar>& wheel_angle_change) noexcept {
    const WheelGeometry<Scalar>& g = p_.odometry_geometry;
    // 1. Encoders: the angle change the robot's encoders report.
    Vec2<Scalar> measured_change = wheel_angle_change;
    if (p_.encoder_ticks_per_rev > 0) {
      const double tick = 2 * EIGEN_PI / double(p_.encoder_ticks_per_rev);
      angle_ += wheel_angle_change.template cast<double>();
      const Eigen::Matrix<double, 2, 1> ticks((angle_ / tick).array().floor());
      measured_change = ((ticks - ticks_) * tick).template cast<Scalar>();
      ticks_ = ticks;
    }
    PlantState<Scalar> m = truth;
    if (p_.encoder_ticks_per_rev > 0 && k > 0) m.template tail<2>() = wheel_to_body(g, Vec2<Scalar>(measured_change / period_));
    // 2. Odometry: the arc of the period's mean velocity from the encoders.
    if (p_.feedback == Feedback::odometry) {
      if (k > 0) odometry_ = integrate_arc(odometry_, wheel_to_body(g, Vec2<Scalar>(measured_change / period_)), period_);
      m.template head<3>() = odometry_;
    }
    // 3. Noise.
    const std::uint64_t counter = std::uint64_t(k);
    if ((p_.pose_noise.array() != 0).any()) {
      m.template head<3>() += p_.pose_noise.cwiseProduct(
          gaussian_triple<Scalar>(p_.seed, RandomStream::pose_noise, counter));
      m[2] = wrap_angle(m[2]);
    }
    if ((p_.velocity_noise.array() != 0).any())
      m.template tail<2>() += p_.velocity_noise.cwiseProduct(
          gaussian_pair<Scalar>(p_.seed, RandomStream::velocity_noise, counter));
    // 4. Delay: a ring of delay + 1 measurements; period k gets period
    // k − delay's, and before that the first one (index 0, not yet overwritten).
    const long size = long(line_.size());
    line_[std::size_t(written_ % size)] = m;
    const long source = std::max(0L, written_ - delay_);
    ++written_;
    PlantState<Scalar> out = line_[std::size_t(source % size)];
    // 5. Loss.
    const Scalar t = Scalar(double(k) * double(period_));
    const bool lost = (p_.dropout > Scalar(0) && bernoulli(double(p_.dropout), p_.seed, RandomStream::dropout, counter)) ||
                      (p_.has_blackout() && t >= p_.blackout[0] && t < p_.blackout[1]);
    if (lost) out.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return out;
  }

  /// The settings it was built with.
  const SensorParams<Scalar>& params() const noexcept { return p_; }
  /// The odometry pose estimate (the robot's dead reckoning), before noise.
  const Vec3<Scalar>& odometry() const noexcept { return odometry_; }

 private:
  SensorParams<Scalar> p_;
  Scalar period_;
  long delay_;
  std::vector<PlantState<Scalar>, Eigen::aligned_allocator<PlantState<Scalar>>> line_;
  long written_ = 0;
  Vec3<Scalar> odometry_ = Vec3<Scalar>::Zero();
  Eigen::Matrix<double, 2, 1> angle_ = Eigen::Matrix<double, 2, 1>::Zero();  ///< true wheel angles (double: no drift)
  Eigen::Matrix<double, 2, 1> ticks_ = Eigen::Matrix<double, 2, 1>::Zero();  ///< tick counts at the last period
};

}  // namespace backstep
