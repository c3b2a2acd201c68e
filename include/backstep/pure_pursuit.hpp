// Floor 4: Regulated Pure Pursuit ("pure-pursuit"), the geometric tracker
// most differential-drive bases run today, written from its published
// description: S. Macenski, S. Singh, F. Martín, J. Ginés, "Regulated Pure
// Pursuit for Robot Path Tracking", Autonomous Robots 47, 2023, as Nav2's
// nav2_regulated_pure_pursuit_controller implements it. Its command
// [v_c, ω_c] goes through the same speed and acceleration limits and the
// same PD wheel loop as the back-stepping controllers (BacksteppingCore):
// only the kinematic law differs.
//
// Each period, with the robot at p, heading θ, speed v:
//   L     = clamp(|v| t_L, L_min, L_max)               lookahead scaled with speed
//   j0    = the path point closest to p, among those within L_max of the
//           reference now
//   carrot = where the circle of radius L about p leaves the path after j0
//            (interpolated on the segment that crosses it; the last point if
//            none does)
//   κ     = 2 y_c / (x_c² + y_c²)                       the arc through the carrot,
//                                                        carrot in the robot frame
//   speed = |v_r| + k_s e_x                             the reference's speed, and a
//                                                        timing term (below)
//   speed *= R / R_min when R = 1/|κ| < R_min,  not below v_reg,min
//                                                        curvature regulation
//   speed *= d_end / d_app near the end of the path,  not below v_app,min
//                                                        approach slow-down
//   v_c = ±speed, ω_c = v_c κ                           (− driving backwards)
// and, as Nav2's rotate-to-heading, a turn on the spot (v_c = 0,
// ω_c = ±min(ω_rot, √(2 α_max |φ|))) while the carrot's bearing φ exceeds
// φ_min, and a stop within the goal tolerance of the path's end.
//
// Reversing: the reference's sign of v_r gives the direction. The path ends
// where the reference stops or reverses (a cusp), as Nav2 cuts its path at
// the next cusp, so the approach slow-down brings the robot to the cusp;
// the arc law is the same backwards (the carrot behind, v_c < 0).
//
// Where the geometry ahead comes from. The controller interface hands a
// step one ReferenceSample (the reference now), not the path, so the
// controller holds the trajectory itself (the same one the reference comes
// from) and a clock: the sum of the dt of its valid steps since reset(), so
// the reference passed in must be path.sample(clock) (Simulation's is). The
// path ahead is the reference sampled on a fixed time grid, τ_i = i Δτ,
// Δτ = horizon / M, the M grid points after now, in a ring buffer of fixed
// capacity: a step samples only the grid points that entered the window
// since the last (on average dt / Δτ of them, one every few periods), so
// the step's cost does not grow with the path and it allocates nothing;
// after a reset or a jump it samples at most M. The first point of the
// window is the reference now. A time-parameterised reference, not a
// path: the along-track term k_s e_x (e_x the reference's distance ahead in
// the robot frame, Kanayama's) keeps the robot on schedule, because the
// metrics (and a robot that has to be somewhere at some time) measure the
// error to where the reference is *now*; with k_s = 0 the law is a pure
// path follower at the reference's speed.
//
// Not carried over from Nav2 (no costmap here): the obstacle-cost speed
// regulation and the collision check; and the final turn to the goal
// heading (the robot stops at the goal).
//
// A faulted step (NaN/Inf input, bad dt) outputs zero torque and changes
// no state, the clock included. The caller's time goes on meanwhile (a lost
// measurement, a blackout), so each valid step first checks that the
// reference it is handed is the path at its clock, and when it is not,
// finds the whole number of periods the reference is ahead (at most
// kMaxCatchUp, one path sample each) and moves the clock there: the window
// follows the reference's time, and the robot catches up with where the
// path is now instead of trailing it by every lost period.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "backstep/controller.hpp"
#include "backstep/trajectory.hpp"

namespace backstep {

/// The law's settings (config: controller.pure_pursuit.*). Defaults are
/// Nav2's (whose desired speed, 0.5 m/s, is the paper scenarios' too)
/// except the lookahead, tuned for this robot on the paper's four
/// scenarios (docs/guide/peers.md): Nav2's t_L = 1.5 s, L in [0.3, 0.9] m
/// gives a 2.3× larger position IAE here, from the corner cutting of a
/// long lookahead and a slow approach to the path from the start offsets.
template <class Scalar>
struct PurePursuitParams {
  static constexpr int kMaxPathSamples = 128;  ///< capacity of the path window

  Scalar lookahead_time = Scalar(0.3);           ///< t_L [s]: L = |v| t_L, clamped (Nav2: 1.5)
  Scalar min_lookahead_distance = Scalar(0.1);   ///< L_min [m] (Nav2: 0.3)
  Scalar max_lookahead_distance = Scalar(0.5);   ///< L_max [m] (Nav2: 0.9)
  Scalar regulation_min_radius = Scalar(0.9);    ///< R_min [m]: slow down on tighter arcs (0 = off)
  Scalar regulation_min_speed = Scalar(0.25);    ///< v_reg,min [m/s]: the regulation stops there
  Scalar approach_distance = Scalar(0.6);        ///< d_app [m]: slow down this close to the end (0 = off)
  Scalar approach_min_speed = Scalar(0.05);      ///< v_app,min [m/s]
  Scalar goal_tolerance = Scalar(0.05);          ///< [m]: stop this close to the end (Nav2's goal checker)
  bool rotate_to_heading = true;                 ///< turn on the spot towards a carrot far off the heading
  Scalar rotate_min_angle = Scalar(0.785);       ///< φ_min [rad]
  Scalar rotate_speed = Scalar(1.8);             ///< ω_rot [rad/s]
  /// k_s [1/s], not Nav2's: speed += k_s e_x keeps a time-parameterised
  /// reference's schedule. Kanayama's K_x plays the same part, and the
  /// default is the paper's K_x, so the comparison is one of the steering
  /// laws at the same longitudinal stiffness. 0: a pure path follower.
  Scalar along_track_gain = Scalar(1);
  /// [s] of the reference sampled ahead: the closest point may lie L_max
  /// ahead of the reference and the carrot L_max beyond it, 2 L_max = 1 m,
  /// which 4 s hold down to |v_r| = 0.25 m/s.
  Scalar path_horizon = Scalar(4);
  int path_samples = 64;            ///< M grid points in the horizon (Δτ = horizon / M), at most kMaxPathSamples

  /// The first invalid setting, naming its key (ok() when all are valid).
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_nonnegative("controller.pure_pursuit.lookahead_time", lookahead_time)).ok()) return e;
    if (!(e = check_positive("controller.pure_pursuit.min_lookahead_distance", min_lookahead_distance)).ok()) return e;
    if (!(std::isfinite(max_lookahead_distance) && max_lookahead_distance >= min_lookahead_distance))
      return {"controller.pure_pursuit.max_lookahead_distance", double(max_lookahead_distance),
              "a finite value >= controller.pure_pursuit.min_lookahead_distance"};
    if (!(e = check_nonnegative("controller.pure_pursuit.regulation_min_radius", regulation_min_radius)).ok()) return e;
    if (!(e = check_nonnegative("controller.pure_pursuit.regulation_min_speed", regulation_min_speed)).ok()) return e;
    if (!(e = check_nonnegative("controller.pure_pursuit.approach_distance", approach_distance)).ok()) return e;
    if (!(e = check_nonnegative("controller.pure_pursuit.approach_min_speed", approach_min_speed)).ok()) return e;
    if (!(e = check_nonnegative("controller.pure_pursuit.goal_tolerance", goal_tolerance)).ok()) return e;
    if (!(rotate_min_angle > Scalar(0) && rotate_min_angle <= Scalar(EIGEN_PI)))
      return {"controller.pure_pursuit.rotate_min_angle", double(rotate_min_angle), "in (0, pi]"};
    if (!(e = check_positive("controller.pure_pursuit.rotate_speed", rotate_speed)).ok()) return e;
    if (!(e = check_nonnegative("controller.pure_pursuit.along_track_gain", along_track_gain)).ok()) return e;
    if (!(e = check_positive("controller.pure_pursuit.path_horizon", path_horizon)).ok()) return e;
    if (path_samples < 2 || path_samples > kMaxPathSamples)
      return {"controller.pure_pursuit.path_samples", double(path_samples), "an integer in [2, 128]"};
    return {};
  }

  /// The same settings in another scalar.
  template <class To>
  PurePursuitParams<To> cast() const {
    return {To(lookahead_time),     To(min_lookahead_distance), To(max_lookahead_distance),
            To(regulation_min_radius), To(regulation_min_speed), To(approach_distance),
            To(approach_min_speed), To(goal_tolerance),         rotate_to_heading,
            To(rotate_min_angle),   To(rotate_speed),           To(along_track_gain),
            To(path_horizon),       path_samples};
  }
};

// ---------------------------------------------------------------------------
// The geometry (free functions, so each can be checked by hand)

/// L = clamp(|v| t_L, L_min, L_max).
template <class Scalar>
Scalar lookahead_distance(Scalar speed, const PurePursuitParams<Scalar>& p) noexcept {
  return std::min(std::max(std::abs(speed) * p.lookahead_time, p.min_lookahead_distance), p.max_lookahead_distance);
}

/// Curvature of the arc that leaves the robot along its heading and passes
/// through the carrot (x_c, y_c), given in the robot frame: κ = 2 y_c / d².
/// The arc's centre is at (0, 1/κ); the carrot on it satisfies
/// x_c² + (y_c − 1/κ)² = 1/κ². Zero (straight on) for a carrot closer than
/// 1 mm, where the arc is undefined.
template <class Scalar>
Scalar pure_pursuit_curvature(const Vec2<Scalar>& carrot) noexcept {
  const Scalar d2 = carrot.squaredNorm();
  return d2 > Scalar(1e-6) ? Scalar(2) * carrot[1] / d2 : Scalar(0);
}

/// Where the circle of radius r about `centre` leaves the segment from
/// `inside` (|inside − centre| ≤ r) to `outside` (|outside − centre| ≥ r):
/// the larger root s ∈ [0, 1] of |inside + s (outside − inside) − centre|² = r²,
/// in the form without cancellation.
template <class Scalar>
Vec2<Scalar> circle_segment_exit(const Vec2<Scalar>& centre, const Vec2<Scalar>& inside, const Vec2<Scalar>& outside,
                                 Scalar r) noexcept {
  const Vec2<Scalar> d = outside - inside, f = inside - centre;
  const Scalar a = d.squaredNorm();
  if (!(a > Scalar(0))) return outside;
  const Scalar b = f.dot(d);                   // half the linear coefficient
  const Scalar c = f.squaredNorm() - r * r;    // <= 0: `inside` is inside
  const Scalar root = std::sqrt(std::max(b * b - a * c, Scalar(0)));
  const Scalar s = b >= Scalar(0) ? (root > Scalar(0) ? -c / (b + root) : Scalar(0)) : (root - b) / a;
  return inside + std::min(std::max(s, Scalar(0)), Scalar(1)) * d;
}

/// Nav2's curvature regulation: on an arc tighter than R_min the speed
/// scales with R / R_min (R = 1/|κ|); R_min = 0 turns it off.
template <class Scalar>
Scalar curvature_regulated_speed(Scalar speed, Scalar curvature, Scalar min_radius) noexcept {
  const Scalar k = std::abs(curvature);
  if (!(min_radius > Scalar(0)) || !(k * min_radius > Scalar(1))) return speed;  // R >= R_min
  return speed / (k * min_radius);                                                // speed · R / R_min
}

/// Nav2's approach slow-down: within d_app of the path's end (measured
/// along the path) the speed scales with the straight distance to the end
/// over d_app, not below v_app,min and never above the speed itself.
template <class Scalar>
Scalar approach_speed(Scalar speed, Scalar remaining_length, Scalar distance_to_end,
                      const PurePursuitParams<Scalar>& p) noexcept {
  if (!(p.approach_distance > Scalar(0)) || !(remaining_length < p.approach_distance)) return speed;
  const Scalar scaled = std::max(speed * distance_to_end / p.approach_distance, p.approach_min_speed);
  return std::min(speed, scaled);
}

// ---------------------------------------------------------------------------
// The path ahead

/// The reference on the grid τ_i = i Δτ: the M points after a time t, in a
/// ring buffer of fixed capacity; `update` samples only the points not
/// already held. Real-time safe (no allocation; at most M samples a call).
template <class Scalar>
class PathWindow {
 public:
  /// One grid point of the path: where the reference is then and how fast it goes.
  struct Point {
    Scalar x;  ///< position [m]
    Scalar y;  ///< position [m]
    Scalar v;  ///< signed speed v_r [m/s]
  };

  /// A window of `samples` grid points over the next `horizon` seconds of the reference.
  PathWindow(Scalar horizon, int samples) noexcept
      : m_(samples), spacing_(horizon / Scalar(samples)) {}

  /// Forget the window: the next update samples every point again.
  void invalidate() noexcept { have_ = false; }

  /// Hold the grid points i0 + 1 … i0 + M, i0 = ⌊t / Δτ⌋. False (nothing
  /// changed) when t is negative, not finite or beyond 1e15 grid steps.
  bool update(const Trajectory<Scalar>& path, Scalar t) noexcept {
    const Scalar g = std::floor(t / spacing_);
    if (!(g >= Scalar(0) && g < Scalar(1e15))) return false;
    const std::int64_t lo = std::int64_t(g) + 1, hi = lo + m_ - 1;
    // Keep what is held when the window moved forwards by less than its length.
    std::int64_t from = (have_ && lo >= lo_ && lo <= hi_ + 1) ? hi_ + 1 : lo;
    if (from <= hi) {
      int slot = int(from % m_);
      for (std::int64_t i = from; i <= hi; ++i) {
        const ReferenceSample<Scalar> r = path.sample(Scalar(i) * spacing_);
        points_[std::size_t(slot)] = {r.pose[0], r.pose[1], r.v};
        if (++slot == m_) slot = 0;
      }
    }
    lo_ = lo;
    hi_ = hi;
    first_ = int(lo % m_);
    have_ = true;
    return true;
  }

  /// Grid point j = 1 … M after t (the last update's).
  const Point& operator[](int j) const noexcept {
    int slot = first_ + j - 1;
    if (slot >= m_) slot -= m_;
    return points_[std::size_t(slot)];
  }

  /// Grid points in the window.
  int size() const noexcept { return m_; }
  /// Time between two grid points [s].
  Scalar spacing() const noexcept { return spacing_; }

 private:
  std::array<Point, PurePursuitParams<Scalar>::kMaxPathSamples> points_{};
  int m_;
  Scalar spacing_;
  std::int64_t lo_ = 0, hi_ = -1;
  int first_ = 0;
  bool have_ = false;
};

/// The carrot found in a window: the point on the polyline points[j0 …
/// end] where the circle of radius L about the robot leaves it after the
/// closest point j0; the last point if none is L away. `d2` holds each
/// point's squared distance to the robot. Real-time safe.
template <class Scalar, class Points>
Vec2<Scalar> find_carrot(const Points& points, const Scalar* d2, int j0, int end, const Vec2<Scalar>& robot,
                         Scalar lookahead) noexcept {
  const Scalar l2 = lookahead * lookahead;
  for (int j = j0; j <= end; ++j) {
    if (d2[j] >= l2) {
      const Vec2<Scalar> pj(points(j).x, points(j).y);
      if (j == j0) return pj;  // the closest point is already L away (the robot is off the path)
      return circle_segment_exit(robot, Vec2<Scalar>(points(j - 1).x, points(j - 1).y), pj, lookahead);
    }
  }
  return Vec2<Scalar>(points(end).x, points(end).y);
}

/// What one step of the law decided, for logs and tests.
template <class Scalar>
struct PursuitState {
  Vec2<Scalar> carrot = Vec2<Scalar>::Zero();  ///< the lookahead point in the robot frame [m]
  Scalar lookahead = Scalar(0);                ///< L [m]
  Scalar curvature = Scalar(0);                ///< κ [1/m]
  Scalar speed = Scalar(0);                    ///< |v_c| before the limits [m/s]
  Scalar direction = Scalar(1);                ///< +1 forwards, −1 backwards
  int closest = 0;                             ///< j0: 0 is the reference now, j the j-th grid point
  bool path_ends = false;                      ///< the reference stops or reverses within the window
  bool rotating = false;                       ///< turning on the spot towards the carrot
  bool stopped = false;                        ///< within the goal tolerance of the end
};

/// Regulated Pure Pursuit + the limits and wheel loop of the back-stepping
/// baseline ("pure-pursuit").
template <class Scalar>
class PurePursuitController final : public Controller<Scalar> {
 public:
  /// `loop`: limits, wheel PD and geometry (its gains are not used); `path`:
  /// the trajectory the reference is sampled from. Validates (throws
  /// InvalidParameter); allocates nothing after this.
  PurePursuitController(const PurePursuitParams<Scalar>& pursuit, const BacksteppingParams<Scalar>& loop,
                        std::shared_ptr<const Trajectory<Scalar>> path)
      : p_((throw_if_invalid(pursuit.validate()), pursuit)),
        core_(loop),
        path_((throw_if_invalid(path ? ParamError{} : ParamError{"trajectory", 0.0, "a trajectory to follow"}),
               std::move(path))),
        window_(p_.path_horizon, p_.path_samples) {
    reset(PlantState<Scalar>::Zero());
  }

  /// One control period: the carrot, the arc and the regulated speed, then the limits and the wheel loop.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    if (!valid_dt(dt)) return fault_output(out, Status::fault_invalid_dt);
    if (!all_finite(measured) || !all_finite(ref.pose) || !is_finite(ref.v) || !is_finite(ref.omega))
      return fault_output(out, Status::fault_invalid_input);
    // The window is a cache of path samples on a fixed grid: filling it is
    // not a change of state (a later step at the same time reads the same).
    const Scalar clock = caught_up(ref, dt);
    if (!window_.update(*path_, clock)) return fault_output(out, Status::fault_invalid_input);
    const HeadingRotation<Scalar> heading = HeadingRotation<Scalar>::of(measured[2]);
    const Vec3<Scalar> e = tracking_error(ref.pose, Vec3<Scalar>(measured.template head<3>()), heading);
    PursuitState<Scalar> st;
    const Vec2<Scalar> unlimited = law(ref, measured, heading, e, st);
    const Status s = core_.step_from_command(unlimited, e, measured, Vec3<Scalar>::Zero(), dt, out);
    if (is_fault(s)) return s;
    state_ = st;
    if (clock != clock_) clock_ = clock, clock_carry_ = Scalar(0);
    advance_clock(dt);
    return s;
  }

  /// How many periods past its clock a step looks for the reference's time (20 s at 100 Hz).
  static constexpr int kMaxCatchUp = 2000;

  /// Back to the start: the clock at 0, the window sampled again, the wheel loop from `measured`.
  void reset(const PlantState<Scalar>& measured) noexcept override {
    core_.reset(measured);
    clock_ = Scalar(0);
    clock_carry_ = Scalar(0);
    state_ = {};
    window_.update(*path_, clock_);  // sampled here, so the first step costs no more than the others
  }
  /// "pure-pursuit".
  const char* name() const noexcept override { return "pure-pursuit"; }

  /// The law's settings.
  const PurePursuitParams<Scalar>& params() const noexcept { return p_; }
  /// What the last step computed (lookahead, carrot, curvature, speed, mode).
  const PursuitState<Scalar>& pursuit_state() const noexcept { return state_; }
  /// The limits and wheel loop the command goes through.
  const BacksteppingCore<Scalar>& core() const noexcept { return core_; }
  /// The path ahead the last step saw.
  const PathWindow<Scalar>& window() const noexcept { return window_; }
  /// The controller's time: the sum of its valid steps' dt since reset [s].
  Scalar clock() const noexcept { return clock_; }

 private:
  // The unlimited [v_c, ω_c] of the file comment's law.
  Vec2<Scalar> law(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured,
                   const HeadingRotation<Scalar>& heading, const Vec3<Scalar>& e,
                   PursuitState<Scalar>& st) const noexcept {
    const int m = window_.size();
    const auto point = [&](int j) -> typename PathWindow<Scalar>::Point {
      return j == 0 ? typename PathWindow<Scalar>::Point{ref.pose[0], ref.pose[1], ref.v} : window_[j];
    };
    // Direction: the sign of the first moving point. The path ends at the
    // first later point that is at rest or moves the other way.
    int first_moving = 0;
    while (first_moving <= m && point(first_moving).v == Scalar(0)) ++first_moving;
    const Scalar dir = (first_moving <= m && point(first_moving).v < Scalar(0)) ? Scalar(-1) : Scalar(1);
    int end = m;
    st.path_ends = first_moving > m;
    if (st.path_ends) end = 0;
    const Vec2<Scalar> robot(measured[0], measured[1]);
    std::array<Scalar, PurePursuitParams<Scalar>::kMaxPathSamples + 1> d2;
    // The closest point is searched among the points within L_max of the
    // reference now (Nav2 bounds its search too), and a later point
    // replaces an earlier one only if clearly closer: with the robot at a
    // circle's centre every point is as close, and the reference now is
    // the one to go to, not one picked by round-off 4 s ahead.
    const Scalar search2 = p_.max_lookahead_distance * p_.max_lookahead_distance;
    const Scalar clearly = Scalar(1) - Scalar(1e-4);
    bool searching = true;
    int j0 = 0;
    for (int j = 0; j <= end; ++j) {
      const auto pj = point(j);
      const Scalar dx = pj.x - robot[0], dy = pj.y - robot[1];
      d2[std::size_t(j)] = dx * dx + dy * dy;
      if (searching) {
        const Scalar rx = pj.x - ref.pose[0], ry = pj.y - ref.pose[1];
        searching = rx * rx + ry * ry <= search2;
        if (searching && d2[std::size_t(j)] < clearly * d2[std::size_t(j0)]) j0 = j;
      }
      if (j > 0 && !(pj.v * dir > Scalar(0))) {
        end = j;
        st.path_ends = true;
      }
    }
    st.closest = j0;
    st.direction = dir;
    st.lookahead = lookahead_distance(measured[3], p_);
    const Vec2<Scalar> carrot = find_carrot<Scalar>(point, d2.data(), j0, end, robot, st.lookahead);
    const Vec2<Scalar> to_carrot = carrot - robot;
    st.carrot = Vec2<Scalar>(heading.c * to_carrot[0] + heading.s * to_carrot[1],
                             -heading.s * to_carrot[0] + heading.c * to_carrot[1]);
    st.curvature = pure_pursuit_curvature(st.carrot);

    const Scalar to_end = std::sqrt(d2[std::size_t(end)]);
    if (st.path_ends && to_end <= p_.goal_tolerance) {
      st.stopped = true;
      return Vec2<Scalar>::Zero();
    }
    // The carrot's bearing from the direction of travel.
    Scalar bearing = std::atan2(st.carrot[1], st.carrot[0]);
    if (dir < Scalar(0)) bearing = wrap_angle(bearing + Scalar(EIGEN_PI));
    if (p_.rotate_to_heading && std::abs(bearing) > p_.rotate_min_angle) {
      st.rotating = true;
      // Nav2 caps the turn rate so it can stop at the heading: √(2 α_max |φ|).
      const Scalar rate = std::min(p_.rotate_speed, std::sqrt(Scalar(2) * core_.params().limits.alpha_max * std::abs(bearing)));
      return Vec2<Scalar>(Scalar(0), bearing > Scalar(0) ? rate : -rate);
    }
    Scalar speed = std::max(std::abs(ref.v) + p_.along_track_gain * dir * e[0], Scalar(0));
    const Scalar regulated = curvature_regulated_speed(speed, st.curvature, p_.regulation_min_radius);
    speed = std::max(regulated, std::min(p_.regulation_min_speed, speed));
    if (st.path_ends) {
      Scalar remaining = Scalar(0);
      for (int j = j0; j < end; ++j) {
        const auto a = point(j), b = point(j + 1);
        remaining += std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y));
      }
      speed = approach_speed(speed, remaining, to_end, p_);
    }
    st.speed = speed;
    const Scalar v = dir * speed;
    return Vec2<Scalar>(v, v * st.curvature);
  }

  // The time of the reference the step is handed: the clock, or the clock plus the whole number of
  // periods the caller's time has moved on past it (a lost measurement faults a step, which leaves the
  // clock where it was). A reference matches a path sample to the rounding a clock of summed periods
  // has (a few ulp of t, times the speed); when none within kMaxCatchUp does, the clock as it is.
  Scalar caught_up(const ReferenceSample<Scalar>& ref, Scalar dt) const noexcept {
    if (matches(path_->sample(clock_), ref)) return clock_;
    for (int k = 1; k <= kMaxCatchUp; ++k) {
      const Scalar t = clock_ + Scalar(k) * dt;
      if (matches(path_->sample(t), ref)) return t;
    }
    return clock_;
  }
  bool matches(const ReferenceSample<Scalar>& a, const ReferenceSample<Scalar>& b) const noexcept {
    const Scalar eps = std::numeric_limits<Scalar>::epsilon();
    const Scalar scale = Scalar(1) + std::abs(b.pose[0]) + std::abs(b.pose[1]) + std::abs(b.v) * (Scalar(1) + clock_);
    const Scalar tol = Scalar(64) * eps * scale;
    return std::abs(a.pose[0] - b.pose[0]) <= tol && std::abs(a.pose[1] - b.pose[1]) <= tol &&
           std::abs(a.v - b.v) <= tol * (Scalar(1) + std::abs(b.v_dot));
  }

  // Compensated (Kahan) sum: the clock stays within an ulp of Σ dt, in float too.
  void advance_clock(Scalar dt) noexcept {
    const Scalar y = dt - clock_carry_;
    const Scalar t = clock_ + y;
    clock_carry_ = (t - clock_) - y;
    clock_ = t;
  }

  PurePursuitParams<Scalar> p_;
  BacksteppingCore<Scalar> core_;
  std::shared_ptr<const Trajectory<Scalar>> path_;
  PathWindow<Scalar> window_;
  PursuitState<Scalar> state_;
  Scalar clock_ = Scalar(0), clock_carry_ = Scalar(0);
};

}  // namespace backstep
