// Floor 3: the sensitivity the direct model learns, measured on the plant: how the
// pose increment over one control period responds to the command, through
// the closed wheel loop and the dynamics (docs/theory.md section 8.3).
//
//   G_cl = ∂Δq/∂[v_c, ω_c],   Δq = T_e(θ_k)(q_{k+1} − q_k)   (Δθ wrapped)
//
// by central differences: the wheel loop (a copy, with its derivative
// history at the period's start) turns the perturbed command into torques,
// and the plant moves under them for one period. The kinematic model's G
// (kinematic_sensitivity, gain_tuner.hpp) assumes the robot moves at the
// command at once; G_cl is what a perfect network would learn.
#pragma once

#include "backstep/kinematics.hpp"
#include "backstep/plant.hpp"
#include "backstep/wheel_pd.hpp"

namespace backstep {

/// G_cl at the start of a period: state `x` at time `t`, the applied
/// (limited) command `command`, the wheel loop `pd` as it is before the
/// period's step, `dt` the period and `substeps` the plant's RK4 substeps;
/// `h` the differences' step in both command units. A column whose
/// perturbed steps fault is zero and the status is that fault. Real-time
/// safe (no allocation), but two plant periods per column: an analysis tool.
template <class Scalar>
Status closed_loop_sensitivity(const Plant<Scalar>& plant, const WheelPd<Scalar>& pd, const WheelGeometry<Scalar>& geometry,
                               const PlantState<Scalar>& x, const Vec2<Scalar>& command, Scalar t, Scalar dt,
                               int substeps, Scalar h, Mat32<Scalar>& G) noexcept {
  G.setZero();
  if (!valid_dt(dt)) return Status::fault_invalid_dt;
  if (!(h > Scalar(0)) || !std::isfinite(h) || !all_finite(x) || !all_finite(command))
    return Status::fault_invalid_input;
  const Vec3<Scalar> start = x.template head<3>();
  const Vec2<Scalar> wheel_meas = body_to_wheel(geometry, Vec2<Scalar>(x.template tail<2>()));
  Status status = Status::ok;
  for (int j = 0; j < 2; ++j) {
    Vec3<Scalar> increment[2];
    bool ok = true;
    for (int side = 0; side < 2; ++side) {
      Vec2<Scalar> c = command;
      c[j] += side ? h : -h;
      WheelPd<Scalar> loop = pd;
      WheelPdOutput<Scalar> out;
      PlantState<Scalar> next = x;
      const Status sp = loop.step(body_to_wheel(geometry, c), wheel_meas, dt, out);
      const Status sq = is_fault(sp) ? sp : plant.step(next, out.torque, t, dt, substeps);
      if (is_fault(sp) || is_fault(sq)) {
        status = is_fault(sp) ? sp : sq;
        ok = false;
        break;
      }
      increment[side] = tracking_error(Vec3<Scalar>(next.template head<3>()), start);
    }
    if (ok) G.col(j) = (increment[1] - increment[0]) / (Scalar(2) * h);
  }
  return status;
}

}  // namespace backstep
