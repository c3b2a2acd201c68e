// Floor 2: reference trajectories behind one interface (docs/theory.md
// section 4).
//
// A trajectory answers `sample(t)` with the reference pose q_r, v_r, ω_r and
// their rates, analytic where the shape allows. θ_r = atan2(ẏ_r, ẋ_r),
// v_r = |ṗ_r|, ω_r = (ẋ ÿ − ẏ ẍ)/(ẋ² + ẏ²) driving forwards; backwards
// θ_r is the robot's heading, opposite to the direction of travel:
// θ_r = atan2(ẏ_r, ẋ_r) + π, v_r = −|ṗ_r| (ω_r unchanged). Sampling is real-time safe;
// constructing a WaypointTrajectory allocates (configure time only), a
// FixedWaypointTrajectory (fixed capacity, for a firmware) does not.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <initializer_list>
#include <vector>

#include "backstep/types.hpp"

namespace backstep {

/// The reference at one instant: pose, velocities and their rates.
template <class Scalar>
struct ReferenceSample {
  Vec3<Scalar> pose = Vec3<Scalar>::Zero();  ///< q_r = [x_r, y_r, θ_r]
  Scalar v = Scalar(0);                      ///< v_r [m/s]
  Scalar omega = Scalar(0);                  ///< ω_r [rad/s]
  Scalar v_dot = Scalar(0);                  ///< v̇_r [m/s²]
  Scalar omega_dot = Scalar(0);              ///< ω̇_r [rad/s²]
  /// The reference holds this pose (the end of a path, a stop), not just
  /// passing through v_r = 0: the controllers stabilise the posture.
  bool at_rest = false;
};

/// The common interface. Implementations are immutable after construction,
/// so one trajectory may be sampled from several threads.
template <class Scalar>
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// The reference at time t [s]. Real-time safe.
  virtual ReferenceSample<Scalar> sample(Scalar t) const noexcept = 0;
};

/// Reference from position derivatives (ṗ, p̈, p⃛) of a planar curve.
template <class Scalar>
ReferenceSample<Scalar> sample_from_derivatives(Scalar x, Scalar y, Scalar dx, Scalar dy, Scalar ddx, Scalar ddy,
                                                Scalar dddx, Scalar dddy, Scalar fallback_heading) noexcept {
  ReferenceSample<Scalar> r;
  const Scalar speed2 = dx * dx + dy * dy;
  r.v = std::sqrt(speed2);
  const Scalar tiny = std::numeric_limits<Scalar>::epsilon() * Scalar(16);
  if (r.v > tiny) {
    const Scalar cross = dx * ddy - dy * ddx;
    r.pose << x, y, std::atan2(dy, dx);
    r.omega = cross / speed2;
    r.v_dot = (dx * ddx + dy * ddy) / r.v;
    // d/dt (cross / speed²)
    const Scalar dcross = dx * dddy - dy * dddx;
    const Scalar dspeed2 = Scalar(2) * (dx * ddx + dy * ddy);
    r.omega_dot = (dcross * speed2 - cross * dspeed2) / (speed2 * speed2);
  } else {
    r.pose << x, y, wrap_angle(fallback_heading);
  }
  return r;
}

/// Straight line from `start` with heading ψ at constant speed; a negative
/// speed drives backwards (the robot faces ψ and travels towards ψ + π).
template <class Scalar>
class LinearTrajectory final : public Trajectory<Scalar> {
 public:
  /// A line from start with the given heading [rad] and speed [m/s] (validated: throws InvalidParameter).
  LinearTrajectory(Vec2<Scalar> start = Vec2<Scalar>::Zero(), Scalar heading = Scalar(EIGEN_PI / 4),
                   Scalar speed = Scalar(0.5))
      : start_(start), heading_(heading), speed_(speed) {
    throw_if_invalid(check_finite("trajectory.start[0]", start[0]));
    throw_if_invalid(check_finite("trajectory.start[1]", start[1]));
    throw_if_invalid(check_finite("trajectory.heading", heading));
    throw_if_invalid(check_nonzero("trajectory.speed", speed));
  }
  ReferenceSample<Scalar> sample(Scalar t) const noexcept override {
    ReferenceSample<Scalar> r;
    const Scalar c = std::cos(heading_), s = std::sin(heading_);
    r.pose << start_[0] + speed_ * t * c, start_[1] + speed_ * t * s, wrap_angle(heading_);
    r.v = speed_;
    return r;
  }

 private:
  Vec2<Scalar> start_;
  Scalar heading_, speed_;
};

/// x_r = x0 + u t, y_r = y0 + A sin(ω_s t).
template <class Scalar>
class SinusoidalTrajectory final : public Trajectory<Scalar> {
 public:
  /// x = start_x + forward_speed t, y = start_y + amplitude sin(angular_frequency t) (validated: throws
  /// InvalidParameter).
  SinusoidalTrajectory(Scalar forward_speed = Scalar(0.5), Scalar amplitude = Scalar(1),
                       Scalar angular_frequency = Scalar(0.5), Vec2<Scalar> start = Vec2<Scalar>::Zero())
      : u_(forward_speed), a_(amplitude), w_(angular_frequency), start_(start) {
    throw_if_invalid(check_positive("trajectory.forward_speed", forward_speed));
    throw_if_invalid(check_finite("trajectory.amplitude", amplitude));
    throw_if_invalid(check_nonnegative("trajectory.angular_frequency", angular_frequency));
    throw_if_invalid(check_finite("trajectory.start[0]", start[0]));
    throw_if_invalid(check_finite("trajectory.start[1]", start[1]));
  }
  ReferenceSample<Scalar> sample(Scalar t) const noexcept override {
    const Scalar s = std::sin(w_ * t), c = std::cos(w_ * t);
    return sample_from_derivatives(start_[0] + u_ * t, start_[1] + a_ * s, u_, a_ * w_ * c, Scalar(0),
                                   -a_ * w_ * w_ * s, Scalar(0), -a_ * w_ * w_ * w_ * c, Scalar(0));
  }

 private:
  Scalar u_, a_, w_;
  Vec2<Scalar> start_;
};

/// Circle of radius r about `centre` at constant speed, counter-clockwise
/// (direction +1) or clockwise (−1), starting at polar angle φ0. A negative
/// speed drives the same circle backwards: the robot faces the heading of
/// `direction` and travels the other way round.
template <class Scalar>
class CircularTrajectory final : public Trajectory<Scalar> {
 public:
  /// A circle of radius about centre from start_angle, counter-clockwise (direction >= 0) or clockwise,
  /// at speed (validated: throws InvalidParameter).
  CircularTrajectory(Vec2<Scalar> centre = Vec2<Scalar>::Zero(), Scalar radius = Scalar(1.5),
                     Scalar speed = Scalar(0.5), Scalar start_angle = Scalar(-EIGEN_PI / 2), int direction = 1)
      : centre_(centre), r_(radius), speed_(speed), phi0_(start_angle), dir_(direction >= 0 ? 1 : -1) {
    throw_if_invalid(check_finite("trajectory.centre[0]", centre[0]));
    throw_if_invalid(check_finite("trajectory.centre[1]", centre[1]));
    throw_if_invalid(check_positive("trajectory.radius", radius));
    throw_if_invalid(check_nonzero("trajectory.speed", speed));
    throw_if_invalid(check_finite("trajectory.start_angle", start_angle));
  }
  ReferenceSample<Scalar> sample(Scalar t) const noexcept override {
    ReferenceSample<Scalar> r;
    const Scalar rate = Scalar(dir_) * speed_ / r_;
    const Scalar phi = phi0_ + rate * t;
    r.pose << centre_[0] + r_ * std::cos(phi), centre_[1] + r_ * std::sin(phi),
        wrap_angle(phi + Scalar(dir_) * Scalar(EIGEN_PI / 2));
    r.v = speed_;
    r.omega = rate;
    return r;
  }

 private:
  Vec2<Scalar> centre_;
  Scalar r_, speed_, phi0_;
  int dir_;
};

/// A timed waypoint: the robot should be at (x, y) at time t.
template <class Scalar>
struct Waypoint {
  Scalar t;  ///< [s]
  Scalar x;  ///< [m]
  Scalar y;  ///< [m]
};

/// Which way the robot faces along a waypoint path (trajectory.motion).
enum class Motion : std::uint8_t {
  forward,  ///< every segment forwards (the paper's)
  reverse,  ///< every segment backwards
  /// forwards first, and the direction flips at every cusp (a waypoint where
  /// the direction of travel turns by more than 90°), so the heading stays
  /// continuous; a cubic path comes to rest at a cusp (zero tangent there)
  autodetect,
};

/// How waypoints are joined: straight segments or a C¹ cubic spline
/// (WaypointTrajectory<S>::Interpolation and FixedWaypointTrajectory's are this type).
enum class WaypointInterpolation { linear, cubic };

/// One segment of a waypoint path (waypoint i to i + 1), fixed at construction.
template <class Scalar>
struct WaypointSegment {
  Scalar heading = Scalar(0);  ///< direction of travel [rad]; a zero-length segment inherits its predecessor's
  bool reverse = false;        ///< driven backwards
  bool after_cusp = false;     ///< it leaves a cusp (motion auto): the direction flipped at its start
  /// A quintic Hermite curve, not the cubic: the segment starts or ends at a
  /// cusp, where its acceleration is set (accel0, accel1) so that the robot
  /// arrives and leaves along one axis (BasicWaypointTrajectory::shape_cusps).
  bool quintic = false;
  Scalar accel0[2] = {Scalar(0), Scalar(0)};  ///< d²p/ds² at the segment's start (s ∈ [0, 1]) [m]
  Scalar accel1[2] = {Scalar(0), Scalar(0)};  ///< d²p/ds² at its end [m]
  Scalar rest_heading = Scalar(0);  ///< the travel direction [rad] where the curve's speed is 0 (at a cusp)
};

/// Through timed waypoints, either piecewise linear (constant speed per
/// segment, heading jumps at the corners, ω_r = 0: the paper's rectangle) or
/// a C¹ cubic Hermite spline with Catmull–Rom tangents (analytic v_r, ω_r).
/// Before the first and after the last time the reference rests at the end
/// point with the heading it arrived with (at_rest, after the last; also
/// between two waypoints at the same place, where the tangents are zero).
///
/// The one implementation of the waypoint path, over its storage: `Points`,
/// `Tangents` and `Segments` are sequences of Waypoint, Vec2 and
/// WaypointSegment (size, operator[], begin/end, front/back, resize). WaypointTrajectory
/// keeps them in std::vector, FixedWaypointTrajectory in fixed-capacity
/// arrays; the arithmetic is this class's, so the two sample alike to the bit.
template <class Scalar, class Points, class Tangents, class Segments>
class BasicWaypointTrajectory : public Trajectory<Scalar> {
 public:
  /// How the waypoints are joined: straight segments or a C¹ cubic spline.
  using Interpolation = WaypointInterpolation;

  /// The first waypoint's time [s].
  Scalar start_time() const noexcept { return pts_.front().t; }
  /// The last waypoint's time [s].
  Scalar end_time() const noexcept { return pts_.back().t; }
  /// The waypoints, as given.
  const Points& waypoints() const noexcept { return pts_; }
  /// How the waypoints are joined (as constructed).
  Interpolation interpolation() const noexcept { return interp_; }
  /// Which way the robot faces (as constructed).
  Motion motion() const noexcept { return motion_; }
  /// Whether segment i (from waypoint i to i + 1) is driven backwards.
  bool reversed(std::size_t i) const noexcept { return i < segments_.size() && segments_[i].reverse; }

  /// The reference at time t [s]: on the path, or at rest before its start and after its end. Real-time safe.
  ReferenceSample<Scalar> sample(Scalar t) const noexcept override {
    ReferenceSample<Scalar> r;
    if (!(t > pts_.front().t)) {
      r.pose << pts_.front().x, pts_.front().y, start_heading_;
      r.at_rest = t < pts_.front().t;  // at the start time itself it departs
      return r;
    }
    if (!(t < pts_.back().t)) {
      r.pose << pts_.back().x, pts_.back().y, end_heading_;
      r.at_rest = true;
      return r;
    }
    // Binary search for the segment [t_i, t_{i+1}) holding t.
    const auto it = std::upper_bound(pts_.begin(), pts_.end(), t,
                                     [](Scalar tt, const Waypoint<Scalar>& w) { return tt < w.t; });
    const std::size_t i = std::size_t(it - pts_.begin()) - 1;
    const Waypoint<Scalar>& p0 = pts_[i];
    const Waypoint<Scalar>& p1 = pts_[i + 1];
    const Scalar h = p1.t - p0.t;
    const Scalar s = (t - p0.t) / h;
    if (segment_length2(i) == Scalar(0)) {  // a hold
      r.pose << p0.x, p0.y, facing(i, segments_[i].heading);
      r.at_rest = true;
      return r;
    }
    if (interp_ == Interpolation::linear) {
      const Scalar dx = (p1.x - p0.x) / h, dy = (p1.y - p0.y) / h;
      r.pose << p0.x + s * (p1.x - p0.x), p0.y + s * (p1.y - p0.y), segments_[i].heading;
      r.v = std::sqrt(dx * dx + dy * dy);
      return segments_[i].reverse ? backwards(r) : r;
    }
    // Cubic Hermite on s ∈ [0, 1] with tangents scaled by h: position and
    // its first three derivatives, each a weighted sum of P0, M0, P1, M1 per
    // coordinate (scalar code: on a Cortex-M at -Os, Eigen's expression
    // objects for these sums cost stack here and in every other user).
    const Scalar s2 = s * s, s3 = s2 * s;
    const Scalar w_pos[4] = {2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2};
    const Scalar w_d1[4] = {6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s};
    const Scalar w_d2[4] = {12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2};
    const Scalar w_d3[4] = {Scalar(12), Scalar(6), Scalar(-12), Scalar(6)};
    const Scalar h2 = h * h, h3 = h * h * h;
    Scalar pos[2], d1[2], d2[2], d3[2];
    if (segments_[i].quintic) {
      const WaypointSegment<Scalar>& seg = segments_[i];
      for (int k = 0; k < 2; ++k) {
        const Scalar P[6] = {k == 0 ? p0.x : p0.y, tangents_[i][k] * h,      seg.accel0[k],
                             seg.accel1[k],        tangents_[i + 1][k] * h, k == 0 ? p1.x : p1.y};
        Scalar q[4];
        quintic_hermite(s, P, q);
        pos[k] = q[0], d1[k] = q[1] / h, d2[k] = q[2] / h2, d3[k] = q[3] / h3;
      }
      r = sample_from_derivatives(pos[0], pos[1], d1[0], d1[1], d2[0], d2[1], d3[0], d3[1], seg.rest_heading);
      return seg.reverse ? backwards(r) : r;
    }
    for (int k = 0; k < 2; ++k) {
      const Scalar P[4] = {k == 0 ? p0.x : p0.y, tangents_[i][k] * h, k == 0 ? p1.x : p1.y, tangents_[i + 1][k] * h};
      pos[k] = hermite_sum(w_pos, P);
      d1[k] = hermite_sum(w_d1, P) / h;
      d2[k] = hermite_sum(w_d2, P) / h2;
      d3[k] = hermite_sum(w_d3, P) / h3;
    }
    r = sample_from_derivatives(pos[0], pos[1], d1[0], d1[1], d2[0], d2[1], d3[0], d3[1],
                                segments_[i].heading);
    return segments_[i].reverse ? backwards(r) : r;
  }

 protected:
  /// Empty storage: the derived class fills pts_, checks it and calls prepare().
  BasicWaypointTrajectory(Interpolation interpolation, Motion motion) noexcept
      : interp_(interpolation), motion_(motion) {}
  /// The waypoints moved in: the derived class checks them and calls prepare().
  BasicWaypointTrajectory(Points points, Interpolation interpolation, Motion motion)
      : pts_(std::move(points)), interp_(interpolation), motion_(motion) {}

  /// The checks of every waypoint path: at least 2 waypoints, finite, with
  /// strictly increasing times. Reports the first failure, never throws.
  static ParamError check_waypoints(const Waypoint<Scalar>* points, std::size_t count) noexcept {
    if (count < 2) return {"trajectory.waypoints", double(count), "at least 2 waypoints"};
    for (std::size_t i = 0; i < count; ++i) {
      ParamError e = check_finite("trajectory.waypoints[].t", points[i].t);
      if (e.ok()) e = check_finite("trajectory.waypoints[].x", points[i].x);
      if (e.ok()) e = check_finite("trajectory.waypoints[].y", points[i].y);
      if (!e.ok()) return e;
      if (i > 0 && !(points[i].t > points[i - 1].t))
        return {"trajectory.waypoints[].t", double(points[i].t), "strictly increasing times"};
    }
    return {};
  }

  /// Tangents, every segment's heading and direction, the end headings, once
  /// pts_ holds valid waypoints (check_waypoints). Allocates only if the
  /// storage does (resize).
  void prepare() {
    const std::size_t n = pts_.size();
    tangents_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t a = (i == 0) ? 0 : i - 1, b = (i + 1 == n) ? n - 1 : i + 1;
      const Scalar dt = pts_[b].t - pts_[a].t;
      tangents_[i] = Vec2<Scalar>((pts_[b].x - pts_[a].x) / dt, (pts_[b].y - pts_[a].y) / dt);
    }
    // Direction per segment, and zero tangents where the path stops: at a
    // cusp (autodetect) and at both ends of a hold (a zero-length segment).
    segments_.resize(n - 1);
    bool driving_backwards = motion_ == Motion::reverse;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      segments_[i] = WaypointSegment<Scalar>{};
      if (segment_length2(i) == Scalar(0)) {
        tangents_[i].setZero();
        tangents_[i + 1].setZero();
      } else if (motion_ == Motion::autodetect && i > 0 && is_cusp(i)) {
        driving_backwards = !driving_backwards;
        tangents_[i].setZero();
        segments_[i].after_cusp = true;
      }
      segments_[i].heading = segment_heading(i, Scalar(0));
      segments_[i].rest_heading = segments_[i].heading;
      segments_[i].reverse = driving_backwards;
    }
    if (interp_ == Interpolation::cubic) shape_cusps();
    // The heading held at rest before the start and after the end.
    start_heading_ = facing(0, segments_[0].heading);
    end_heading_ = facing(n - 2, segments_[n - 2].heading);
  }

  Points pts_;  ///< the waypoints, as given

 private:
  // w0 P0 + w1 M0 + w2 P1 + w3 M1, summed left to right.
  static Scalar hermite_sum(const Scalar (&w)[4], const Scalar (&p)[4]) noexcept {
    return w[0] * p[0] + w[1] * p[1] + w[2] * p[2] + w[3] * p[3];
  }
  // The quintic Hermite curve of P = [p0, v0, a0, a1, v1, p1] (derivatives in s) at s ∈ [0, 1]:
  // q = [p, dp/ds, d²p/ds², d³p/ds³].
  static void quintic_hermite(Scalar s, const Scalar (&P)[6], Scalar (&q)[4]) noexcept {
    // Each basis polynomial's coefficients of s^0 .. s^5, in P's order.
    static constexpr Scalar kBasis[6][6] = {
        {1, 0, 0, -10, 15, -6},           {0, 1, 0, -6, 8, -3},
        {0, 0, Scalar(0.5), Scalar(-1.5), Scalar(1.5), Scalar(-0.5)},
        {0, 0, 0, Scalar(0.5), -1, Scalar(0.5)}, {0, 0, 0, -4, 7, -3}, {0, 0, 0, 10, -15, 6}};
    Scalar c[6] = {};  // the curve's coefficients
    for (int b = 0; b < 6; ++b)
      for (int n = 0; n < 6; ++n) c[n] += kBasis[b][n] * P[b];
    for (int k = 0; k < 4; ++k) {  // the k-th derivative by Horner's rule
      Scalar v = Scalar(0);
      for (int n = 5; n >= k; --n) {
        Scalar f = Scalar(1);  // n! / (n - k)!
        for (int j = 0; j < k; ++j) f *= Scalar(n - j);
        v = v * s + f * c[n];
      }
      q[k] = v;
    }
  }

  // At a cusp the cubic comes to rest (zero tangent), arriving along −p''(1)
  // of the segment before and leaving along p''(0) of the one after: opposite
  // directions only when the legs are collinear, so elsewhere the heading
  // (the travel direction, turned by π when backing) would jump at the cusp
  // by the angle between them. Both segments become quintic Hermite curves,
  // their positions and tangents as the cubic's, the acceleration at their
  // far ends the cubic's too, and at the cusp one acceleration a·(−d) along
  // the cusp's axis d (the bisector of the arrival direction and the
  // reversed departure; a the mean of the two cubics' there): the robot
  // arrives along d and leaves along −d facing the same way, and the
  // acceleration is continuous through the cusp.
  void shape_cusps() noexcept {
    const std::size_t n = pts_.size();
    // Every segment's own cubic accelerations at its ends, d²p/ds² (kept where no cusp sets them).
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const Scalar h = pts_[i + 1].t - pts_[i].t;
      for (int k = 0; k < 2; ++k) {
        const Scalar P0 = k == 0 ? pts_[i].x : pts_[i].y, P1 = k == 0 ? pts_[i + 1].x : pts_[i + 1].y;
        const Scalar M0 = tangents_[i][k] * h, M1 = tangents_[i + 1][k] * h;
        segments_[i].accel0[k] = -6 * P0 - 4 * M0 + 6 * P1 - 2 * M1;
        segments_[i].accel1[k] = 6 * P0 + 2 * M0 - 6 * P1 + 4 * M1;
      }
    }
    for (std::size_t c = 1; c + 1 < n; ++c) {
      if (!segments_[c].after_cusp || segment_length2(c - 1) == Scalar(0)) continue;
      WaypointSegment<Scalar>& in = segments_[c - 1];
      WaypointSegment<Scalar>& out = segments_[c];
      const Scalar h_in = pts_[c].t - pts_[c - 1].t, h_out = pts_[c + 1].t - pts_[c].t;
      const Scalar a_in = std::hypot(in.accel1[0], in.accel1[1]), a_out = std::hypot(out.accel0[0], out.accel0[1]);
      if (!(a_in > Scalar(0)) || !(a_out > Scalar(0))) continue;
      Scalar d[2] = {-in.accel1[0] / a_in - out.accel0[0] / a_out, -in.accel1[1] / a_in - out.accel0[1] / a_out};
      const Scalar norm = std::hypot(d[0], d[1]);
      if (!(norm > Scalar(1e-6))) continue;  // arrival and departure the same way: no axis (not a cusp)
      d[0] /= norm, d[1] /= norm;
      const Scalar a = (a_in / (h_in * h_in) + a_out / (h_out * h_out)) / 2;  // [m/s²]
      for (int k = 0; k < 2; ++k) {
        in.accel1[k] = -a * h_in * h_in * d[k];
        out.accel0[k] = -a * h_out * h_out * d[k];
      }
      in.quintic = out.quintic = true;
      in.rest_heading = std::atan2(d[1], d[0]);
      out.rest_heading = std::atan2(-d[1], -d[0]);
    }
  }

  // The same motion seen by a robot that drives it backwards.
  static ReferenceSample<Scalar> backwards(ReferenceSample<Scalar> r) noexcept {
    r.pose[2] = wrap_angle(r.pose[2] + Scalar(EIGEN_PI));
    r.v = -r.v;
    r.v_dot = -r.v_dot;
    return r;
  }
  Scalar facing(std::size_t i, Scalar travel_heading) const noexcept {
    return segments_[i].reverse ? wrap_angle(travel_heading + Scalar(EIGEN_PI)) : travel_heading;
  }
  Scalar segment_length2(std::size_t i) const noexcept {
    const Scalar dx = pts_[i + 1].x - pts_[i].x, dy = pts_[i + 1].y - pts_[i].y;
    return dx * dx + dy * dy;
  }
  // Waypoint i is a cusp when the travel direction into it (the last
  // non-zero segment before) and out of it turn by more than 90°.
  bool is_cusp(std::size_t i) const noexcept {
    const Scalar dx = pts_[i + 1].x - pts_[i].x, dy = pts_[i + 1].y - pts_[i].y;
    for (std::size_t k = i; k-- > 0;) {
      const Scalar px = pts_[k + 1].x - pts_[k].x, py = pts_[k + 1].y - pts_[k].y;
      if (px != Scalar(0) || py != Scalar(0)) return px * dx + py * dy < Scalar(0);
    }
    return false;
  }

  // Heading of segment i; a zero-length segment inherits its predecessor's.
  Scalar segment_heading(std::size_t i, Scalar fallback) const noexcept {
    for (std::size_t k = i + 1; k-- > 0;) {
      const Scalar dx = pts_[k + 1].x - pts_[k].x, dy = pts_[k + 1].y - pts_[k].y;
      if (dx != Scalar(0) || dy != Scalar(0)) return std::atan2(dy, dx);
    }
    return fallback;
  }

  Tangents tangents_;
  Interpolation interp_;
  Motion motion_;
  Segments segments_;  ///< from waypoint i to i + 1
  Scalar start_heading_ = Scalar(0), end_heading_ = Scalar(0);
};

/// A waypoint path in std::vector storage: any number of waypoints;
/// constructing it allocates (configure time only).
template <class Scalar>
class WaypointTrajectory final
    : public BasicWaypointTrajectory<Scalar, std::vector<Waypoint<Scalar>>,
                                     std::vector<Vec2<Scalar>, Eigen::aligned_allocator<Vec2<Scalar>>>,
                                     std::vector<WaypointSegment<Scalar>>> {
  using Base = BasicWaypointTrajectory<Scalar, std::vector<Waypoint<Scalar>>,
                                       std::vector<Vec2<Scalar>, Eigen::aligned_allocator<Vec2<Scalar>>>,
                                       std::vector<WaypointSegment<Scalar>>>;

 public:
  using typename Base::Interpolation;

  /// At least two waypoints with strictly increasing times (throws InvalidParameter otherwise);
  /// `motion`: which way the robot faces (Motion).
  WaypointTrajectory(std::vector<Waypoint<Scalar>> points, Interpolation interpolation,
                     Motion motion = Motion::forward)
      : Base(std::move(points), interpolation, motion) {
    throw_if_invalid(Base::check_waypoints(this->pts_.data(), this->pts_.size()));
    Base::prepare();
  }
};

namespace detail {

/// A sequence of at most Capacity elements in a std::array (no heap): the
/// storage of FixedWaypointTrajectory.
template <class T, std::size_t Capacity>
class FixedVector {
 public:
  std::size_t size() const noexcept { return size_; }
  /// Sets the size; n <= Capacity (the caller checks).
  void resize(std::size_t n) noexcept { size_ = n; }
  T& operator[](std::size_t i) noexcept { return items_[i]; }
  const T& operator[](std::size_t i) const noexcept { return items_[i]; }
  const T* begin() const noexcept { return items_.data(); }
  const T* end() const noexcept { return items_.data() + size_; }
  const T& front() const noexcept { return items_[0]; }
  const T& back() const noexcept { return items_[size_ - 1]; }

 private:
  std::array<T, Capacity> items_{};
  std::size_t size_ = 0;
};

template <std::size_t N>
constexpr std::size_t decimal_digits() noexcept {
  std::size_t d = 1;
  for (std::size_t v = N; v >= 10; v /= 10) ++d;
  return d;
}

/// "at most N waypoints", a constant string for ParamError::expected.
template <std::size_t N>
struct AtMostWaypoints {
  char text[sizeof("at most ") - 1 + decimal_digits<N>() + sizeof(" waypoints")];
};

template <std::size_t N>
constexpr AtMostWaypoints<N> make_at_most_waypoints() noexcept {
  AtMostWaypoints<N> s{};
  const char head[] = "at most ", tail[] = " waypoints";
  std::size_t k = 0;
  for (std::size_t i = 0; head[i] != '\0'; ++i) s.text[k++] = head[i];
  std::size_t v = N;
  for (std::size_t i = decimal_digits<N>(); i-- > 0; v /= 10) s.text[k + i] = char('0' + v % 10);
  k += decimal_digits<N>();
  for (std::size_t i = 0; tail[i] != '\0'; ++i) s.text[k++] = tail[i];
  s.text[k] = '\0';
  return s;
}

template <std::size_t N>
inline constexpr AtMostWaypoints<N> kAtMostWaypoints = make_at_most_waypoints<N>();

}  // namespace detail

/// A waypoint path of at most `Capacity` waypoints in fixed storage (no heap,
/// for a firmware): the samples of WaypointTrajectory for the same points,
/// interpolation and motion, to the bit (the same implementation). Neither
/// constructing nor sampling allocates. Without exceptions an invalid set
/// aborts in the constructor, so a firmware checks validate() first.
template <class Scalar, std::size_t Capacity>
class FixedWaypointTrajectory final
    : public BasicWaypointTrajectory<Scalar, detail::FixedVector<Waypoint<Scalar>, Capacity>,
                                     detail::FixedVector<Vec2<Scalar>, Capacity>,
                                     detail::FixedVector<WaypointSegment<Scalar>, Capacity>> {
  static_assert(Capacity >= 2, "a waypoint path has at least 2 waypoints");
  using Base = BasicWaypointTrajectory<Scalar, detail::FixedVector<Waypoint<Scalar>, Capacity>,
                                       detail::FixedVector<Vec2<Scalar>, Capacity>,
                                       detail::FixedVector<WaypointSegment<Scalar>, Capacity>>;

 public:
  using typename Base::Interpolation;

  /// The most waypoints it holds.
  static constexpr std::size_t capacity() noexcept { return Capacity; }

  /// The constructor's checks without constructing or throwing: `count`
  /// waypoints at `points`, at least 2 and at most Capacity (key
  /// trajectory.waypoints), finite, with strictly increasing times (the
  /// keys and messages of WaypointTrajectory).
  static ParamError validate(const Waypoint<Scalar>* points, std::size_t count) noexcept {
    if (count > Capacity) return {"trajectory.waypoints", double(count), detail::kAtMostWaypoints<Capacity>.text};
    if (points == nullptr && count > 0)
      return {"trajectory.waypoints", double(count), "a pointer to the waypoints, not null"};
    return Base::check_waypoints(points, count);
  }
  /// validate() for a braced list of waypoints.
  static ParamError validate(std::initializer_list<Waypoint<Scalar>> points) noexcept {
    return validate(points.begin(), points.size());
  }

  /// Copies `count` waypoints from `points` (validate(): throws InvalidParameter, aborts without exceptions);
  /// `motion`: which way the robot faces (Motion).
  FixedWaypointTrajectory(const Waypoint<Scalar>* points, std::size_t count, Interpolation interpolation,
                          Motion motion = Motion::forward)
      : Base(interpolation, motion) {
    throw_if_invalid(validate(points, count));
    this->pts_.resize(count);
    for (std::size_t i = 0; i < count; ++i) this->pts_[i] = points[i];
    Base::prepare();
  }
  /// From a braced list of waypoints (as the pointer-and-count constructor).
  FixedWaypointTrajectory(std::initializer_list<Waypoint<Scalar>> points, Interpolation interpolation,
                          Motion motion = Motion::forward)
      : FixedWaypointTrajectory(points.begin(), points.size(), interpolation, motion) {}
};

/// The paper's rectangle: corners visited in order at constant speed, closed
/// back to the first corner, starting at time 0.
template <class Scalar>
std::vector<Waypoint<Scalar>> polygon_waypoints(const std::vector<Vec2<Scalar>, Eigen::aligned_allocator<Vec2<Scalar>>>& corners,
                                                Scalar speed, bool closed) {
  throw_if_invalid(check_positive("trajectory.speed", speed));
  if (corners.size() < 2)
    throw_if_invalid({"trajectory.corners", double(corners.size()), "at least 2 corners"});
  std::vector<Waypoint<Scalar>> w;
  w.reserve(corners.size() + 1);
  Scalar t = Scalar(0);
  w.push_back({t, corners[0][0], corners[0][1]});
  const std::size_t n = corners.size() + (closed ? 1 : 0);
  for (std::size_t i = 1; i < n; ++i) {
    const Vec2<Scalar>& p = corners[i % corners.size()];
    const Vec2<Scalar> q(w.back().x, w.back().y);
    const Scalar len = (p - q).norm();
    if (!(len > Scalar(0)))
      throw_if_invalid({"trajectory.corners", double(i), "distinct consecutive corners (index shown)"});
    t += len / speed;
    w.push_back({t, p[0], p[1]});
  }
  return w;
}

}  // namespace backstep
