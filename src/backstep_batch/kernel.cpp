// The batch kernel: the closed loop of backstep::Simulation (reference,
// controller, log row, plant) for a block of runs at once, one run per lane.
// Compiled once per instruction set (src/backstep_batch/CMakeLists.txt):
// BACKSTEP_BATCH_NS names the unit's namespace, BACKSTEP_BATCH_ENTRY its
// entry point (kernel_api.hpp), BACKSTEP_BATCH_LANES the lanes per block.
//
// Each function mirrors one of the core, operation for operation, in the
// order the core evaluates it (Eigen's, for its products and reductions;
// the comments give the core's expression). The scalar core is built for
// the x86-64 baseline (SSE2, two doubles a packet), and the order of Eigen's
// reductions below is that packet size's. Tests compare every log column of
// every lane with the scalar Simulation bit for bit (tests/test_batch.cpp).
//
// What the kernel does not reproduce it flags (`exotic`): any non-finite
// number (the core's fault paths), an angle beyond the exact range of
// wrap_angle, a network step large enough to approach the core's overflow
// guard. The driver then runs that run with the scalar core.
#include <math.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <new>

#include "kernel_api.hpp"
#include "lane_math.hpp"

#ifndef BACKSTEP_BATCH_LANES
#error "kernel.cpp: BACKSTEP_BATCH_LANES (lanes per block) is set by CMake"
#endif

namespace backstep::batch::BACKSTEP_BATCH_NS {
namespace {

constexpr int kLanes = BACKSTEP_BATCH_LANES;
using D = Lanes<kLanes>::D;
using I = Lanes<kLanes>::I;
constexpr int H = kNetHidden;   // hidden units
constexpr int kIn = 4, kOut = 3;

// Status bits (backstep::Status).
constexpr double kCommandLimited = 1, kTorqueSaturated = 2, kGainsClipped = 4;

D bit(I mask, double value) { return (D)(mask & (I)splat<kLanes>(value)); }

template <class Get>
D gather(Get get) {
  D v;
  for (int i = 0; i < kLanes; ++i) v[i] = get(i);
  return v;
}

I mask_of(const LaneParams* const* p, bool LaneParams::*flag) {
  I m;
  for (int i = 0; i < kLanes; ++i) m[i] = (p[i]->*flag) ? -1 : 0;
  return m;
}

struct HeadingLanes {
  D c, s;
  /// HeadingRotation::plus: {c cos δ − s sin δ, s cos δ + c sin δ}.
  BACKSTEP_LANE_INLINE HeadingLanes plus(D delta) const {
    D sd, cd;
    sin_cos<kLanes>(delta, sd, cd);
    return {c * cd - s * sd, s * cd + c * sd};
  }
  /// HeadingRotation::minus: {c f.c + s f.s, s f.c − c f.s}.
  BACKSTEP_LANE_INLINE HeadingLanes minus(const HeadingLanes& f) const { return {c * f.c + s * f.s, s * f.c - c * f.s}; }
};

struct Block {
  KernelController controller;
  int substeps;
  bool any_disturbed, has_last, has_previous;
  I bad;       // lanes that left the exact path (wrap range, network step size)
  D nonfinite;  // Σ (x − x) over the checked values: NaN in a lane that saw NaN or ±∞

  // ---- constants per lane
  D T, h, half, sixth;
  D input_acc[4], coriolis_acc[4], friction_acc[4];  // row-major 2 × 2
  D dist_bias[2], dist_amplitude[2], dist_phase[2], dist_omega, dist_step_s, dist_step_c;
  D nominal[3];
  D v_max, omega_max, max_step_v, max_step_w;
  D kp[2], kd[2], filter, filter_plus_dt, torque_max;
  I keep_ratio;
  D R, L;
  D cost_weights[3], learning_rate[3], k_min[3], k_max[3];
  I adapt[3], full_gradient, normalised, damped;
  D gradient_scale, leakage_dt, min_damping;
  D speed_scale, turn_scale, in_scale[2], out_scale[3], net_rate, warmup;
  I online;

  // ---- state per lane
  D x, y, theta, v, omega;
  D last_command[2];         // KanayamaController::last_
  D pd_rate[2], pd_last_error[2];
  D gains[3];                // GainTuner::gains_ (fixed: the configured gains)
  D prev_dvc[2][3];          // ∂v_c/∂α of the last command
  HeadingLanes prev_heading;
  D arc_command[2];          // KinematicSensitivity::command_
  // DirectModel
  D netV[(kIn + 1) * H];     // column-major: netV[c * H + h] = V(h, c)
  D netW[kOut * (H + 1)];    // row-major: netW[o * (H + 1) + c] = W(o, c)
  D input[kIn], start_pose[3];
  HeadingLanes start_heading;
  D trained, bound_V, bound_W;
  D target[3], y_out[3], xbar[kIn + 1], zbar[H + 1], dsig[H], jac[3][2];
  bool have_jacobian;
  I pending;

  // ---- metrics: MetricsAccumulator's sums (metrics.hpp), per lane
  D steady_from, reach_threshold;
  D m_position_iae, m_position_ise, m_position_max, m_position_steady_max;
  D m_heading_iae, m_heading_ise, m_heading_max;
  D m_angular_accel, m_linear_accel, m_omega_c_variation, m_effort, m_torque_max;
  D m_steady_pos, m_steady_head, m_steady_n, m_saturated, m_samples;
  I m_above;
  D m_last_above_t, m_first_t, m_last_t, m_last_omega, m_last_v, m_last_omega_c;
};

void init(Block& b, KernelController controller, int substeps, const LaneParams* const* p) {
  b.controller = controller;
  b.substeps = substeps;
  b.has_last = b.has_previous = b.have_jacobian = false;
  b.bad = I{};
  b.nonfinite = D{};
  auto g = [&](auto member) { return gather([&](int i) { return p[i]->*member; }); };
  auto ga = [&](auto member, int k) { return gather([&](int i) { return (p[i]->*member)[k]; }); };
  b.T = g(&LaneParams::period);
  b.h = b.T / double(substeps);   // Plant::step: h = dt / substeps, half = h / 2, sixth = h / 6
  b.half = b.h / 2.0;
  b.sixth = b.h / 6.0;
  for (int k = 0; k < 4; ++k) {
    b.input_acc[k] = ga(&LaneParams::input_acc, k);
    b.coriolis_acc[k] = ga(&LaneParams::coriolis_acc, k);
    b.friction_acc[k] = ga(&LaneParams::friction_acc, k);
  }
  b.any_disturbed = false;
  for (int i = 0; i < kLanes; ++i) b.any_disturbed |= p[i]->disturbed;
  for (int k = 0; k < 2; ++k) {
    b.dist_bias[k] = ga(&LaneParams::dist_bias, k);
    b.dist_amplitude[k] = ga(&LaneParams::dist_amplitude, k);
    b.dist_phase[k] = ga(&LaneParams::dist_phase, k);
    b.kp[k] = ga(&LaneParams::kp, k);
    b.kd[k] = ga(&LaneParams::kd, k);
  }
  b.dist_omega = g(&LaneParams::dist_omega);
  b.dist_step_s = g(&LaneParams::dist_step_sin);
  b.dist_step_c = g(&LaneParams::dist_step_cos);
  b.v_max = g(&LaneParams::v_max);
  b.omega_max = g(&LaneParams::omega_max);
  b.max_step_v = g(&LaneParams::accel_max) * b.T;  // limits_.accel_max * dt
  b.max_step_w = g(&LaneParams::alpha_max) * b.T;
  b.filter = g(&LaneParams::derivative_filter);
  b.filter_plus_dt = b.filter + b.T;
  b.torque_max = g(&LaneParams::torque_max);
  b.keep_ratio = mask_of(p, &LaneParams::curvature_keeping);
  b.R = g(&LaneParams::wheel_radius);
  b.L = g(&LaneParams::half_track);
  for (int k = 0; k < 3; ++k) {
    b.nominal[k] = b.gains[k] = ga(&LaneParams::gains, k);
    b.cost_weights[k] = ga(&LaneParams::cost_weights, k);
    b.learning_rate[k] = ga(&LaneParams::learning_rate, k);
    b.k_min[k] = ga(&LaneParams::k_min, k);
    b.k_max[k] = ga(&LaneParams::k_max, k);
    for (int i = 0; i < kLanes; ++i) b.adapt[k][i] = p[i]->adapt[k] ? -1 : 0;
  }
  b.full_gradient = mask_of(p, &LaneParams::full_gradient);
  b.gradient_scale = g(&LaneParams::gradient_scale);
  b.normalised = b.gradient_scale > 0.0;
  b.leakage_dt = g(&LaneParams::leakage) * b.T;  // p_.leakage * dt
  b.min_damping = g(&LaneParams::min_damping);
  b.damped = b.min_damping > 0.0;
  b.speed_scale = g(&LaneParams::speed_scale);
  b.turn_scale = g(&LaneParams::turn_scale);
  b.in_scale[0] = 1.0 / b.speed_scale;  // DirectModel::sensitivity
  b.in_scale[1] = 1.0 / b.turn_scale;
  // DirectModel::output_scale: (v_s dt, v_s ω_s dt dt / 2, ω_s dt)
  b.out_scale[0] = b.speed_scale * b.T;
  b.out_scale[1] = b.speed_scale * b.turn_scale * b.T * b.T / 2.0;
  b.out_scale[2] = b.turn_scale * b.T;
  b.net_rate = g(&LaneParams::net_learning_rate);
  b.online = mask_of(p, &LaneParams::online);
  b.trained = g(&LaneParams::trained_periods);
  b.warmup = g(&LaneParams::warmup_periods);
  for (int k = 0; k < (kIn + 1) * H; ++k) {
    const int h = k % H, c = k / H;
    b.netV[k] = gather([&](int i) { return p[i]->net_V[h * (kIn + 1) + c]; });
  }
  for (int k = 0; k < kOut * (H + 1); ++k) b.netW[k] = ga(&LaneParams::net_W, k);
  b.bound_V = b.bound_W = D{};
  b.pending = I{};

  // Simulation::reset: the initial state; the controller's reset.
  b.x = ga(&LaneParams::initial_state, 0);
  b.y = ga(&LaneParams::initial_state, 1);
  b.theta = ga(&LaneParams::initial_state, 2);
  b.v = ga(&LaneParams::initial_state, 3);
  b.omega = ga(&LaneParams::initial_state, 4);
  b.last_command[0] = b.v;  // kinematic_.reset(measured.tail<2>())
  b.last_command[1] = b.omega;
  b.pd_rate[0] = b.pd_rate[1] = b.pd_last_error[0] = b.pd_last_error[1] = D{};
  for (auto& row : b.prev_dvc)
    for (D& d : row) d = D{};
  b.arc_command[0] = b.arc_command[1] = D{};
  b.prev_heading = {splat<kLanes>(1.0), D{}};
  b.start_heading = {splat<kLanes>(1.0), D{}};
  for (D& d : b.input) d = D{};
  for (D& d : b.start_pose) d = D{};

  b.steady_from = g(&LaneParams::steady_from);
  b.reach_threshold = g(&LaneParams::reach_threshold);
  for (D* d : {&b.m_position_iae, &b.m_position_ise, &b.m_position_max, &b.m_position_steady_max, &b.m_heading_iae,
               &b.m_heading_ise, &b.m_heading_max, &b.m_angular_accel, &b.m_linear_accel, &b.m_omega_c_variation,
               &b.m_effort, &b.m_torque_max, &b.m_steady_pos, &b.m_steady_head, &b.m_steady_n, &b.m_saturated,
               &b.m_samples, &b.m_last_above_t, &b.m_first_t, &b.m_last_t, &b.m_last_omega, &b.m_last_v,
               &b.m_last_omega_c})
    *d = D{};
  b.m_above = I{};
}

// ------------------------------------------------------------ controller

struct Reference {
  D x, y, theta, v, omega;
};

/// What a controller step puts in the log.
struct StepOutput {
  D error[3], command[2], torque[2], gains[3], velocity_error[2], status;
  I saturated;  // a wheel's torque was at its limit (the status bit)
};

/// Kanayama's law with its limits and the PD wheel loop with saturation
/// (BacksteppingCore::step_from_error) for the gains in b.gains.
/// Returns the masks of limited v_c and ω_c (for ∂v_c/∂α).
BACKSTEP_LANE_INLINE void backstepping_core(Block& b, const Reference& r, const D e[3], D sin_e, D cos_e,
                                            StepOutput& out, I limited[2]) {
  // kanayama_law: (v_r cos e_θ + K_x e_x, ω_r + v_r (K_y e_y + K_θ sin e_θ))
  const D unlimited[2] = {r.v * cos_e + b.gains[0] * e[0], r.omega + r.v * (b.gains[1] * e[1] + b.gains[2] * sin_e)};
  b.nonfinite += nonfinite_marker(unlimited[0]) + nonfinite_marker(unlimited[1]);
  const D max_speed[2] = {b.v_max, b.omega_max}, max_step[2] = {b.max_step_v, b.max_step_w};
  D command[2];
  for (int i = 0; i < 2; ++i) {
    const D lo = lane_max(-max_speed[i], b.last_command[i] - max_step[i]);
    const D hi = lane_min(max_speed[i], b.last_command[i] + max_step[i]);
    command[i] = lane_min(lane_max(unlimited[i], lo), hi);
    limited[i] = command[i] != unlimited[i];
  }
  D status = bit(limited[0] | limited[1], kCommandLimited);
  b.last_command[0] = command[0];
  b.last_command[1] = command[1];
  // body_to_wheel: ((v + L ω) / R, (v − L ω) / R)
  const D lw_c = b.L * command[1], lw_m = b.L * b.omega;
  const D wheel_cmd[2] = {(command[0] + lw_c) / b.R, (command[0] - lw_c) / b.R};
  const D wheel_meas[2] = {(b.v + lw_m) / b.R, (b.v - lw_m) / b.R};
  // WheelPd::step
  D raw[2];
  for (int i = 0; i < 2; ++i) {
    const D e_c = wheel_cmd[i] - wheel_meas[i];
    if (b.has_last) b.pd_rate[i] = (b.filter * b.pd_rate[i] + (e_c - b.pd_last_error[i])) / b.filter_plus_dt;
    b.pd_last_error[i] = e_c;
    raw[i] = b.kp[i] * e_c + b.kd[i] * b.pd_rate[i];
    b.nonfinite += nonfinite_marker(raw[i]) + nonfinite_marker(b.pd_rate[i]);
  }
  // saturate_torque
  const D peak = lane_max(lane_abs(raw[0]), lane_abs(raw[1]));
  const auto saturated = peak > b.torque_max;
  const D scale = b.torque_max / peak;
  for (int i = 0; i < 2; ++i) {
    const D kept = lane_min(lane_max(raw[i] * scale, -b.torque_max), b.torque_max);
    const D clamped = lane_min(lane_max(raw[i], -b.torque_max), b.torque_max);
    out.torque[i] = saturated ? (b.keep_ratio ? kept : clamped) : raw[i];
  }
  status += bit(saturated, kTorqueSaturated);
  out.saturated = saturated;
  for (int i = 0; i < 3; ++i) {
    out.error[i] = e[i];
    out.gains[i] = b.gains[i];
  }
  out.command[0] = command[0];
  out.command[1] = command[1];
  out.velocity_error[0] = command[0] - b.v;
  out.velocity_error[1] = command[1] - b.omega;
  out.status += status;
}

/// arc_sensitivity(command, dt) (kinematics.hpp): row-major 3 × 2.
BACKSTEP_LANE_INLINE void arc_sensitivity(const Block& b, D G[3][2]) {
  const D v = b.arc_command[0], phi = b.arc_command[1] * b.T, dt = b.T;
  const auto small = lane_abs(phi) < 1e-3;
  const D p2 = phi * phi;
  D a = 1.0 - p2 / 6.0;
  D bb = phi / 2.0 - phi * p2 / 24.0;
  D c = -phi / 3.0 + phi * p2 / 30.0;
  D d = 0.5 - p2 / 8.0;
  if (any(~small)) {
    D sn = D{}, cs = D{};
    for (int i = 0; i < kLanes; ++i)
      if (!small[i]) {
        sn[i] = ::sin(phi[i]);
        cs[i] = ::cos(phi[i]);
      }
    a = small ? a : sn / phi;
    bb = small ? bb : (1.0 - cs) / phi;
    c = small ? c : (phi * cs - sn) / (phi * phi);
    d = small ? d : (phi * sn - 1.0 + cs) / (phi * phi);
  }
  const D vdt2 = v * dt * dt;
  G[0][0] = dt * a;
  G[0][1] = vdt2 * c;
  G[1][0] = dt * bb;
  G[1][1] = vdt2 * d;
  G[2][0] = D{};
  G[2][1] = dt;
}

/// Σ_k q[k] in Eigen's order for a reduction of n = 10 or 11 products with
/// two-double packets: packets (q0,q1) … (q8,q9) summed as a tree
/// (P0+P1) + (P2 + (P3+P4)), then its two halves, then q10.
BACKSTEP_LANE_INLINE D eigen_sum_10(const D q[10]) {
  const D s0 = (q[0] + q[2]) + (q[4] + (q[6] + q[8]));
  const D s1 = (q[1] + q[3]) + (q[5] + (q[7] + q[9]));
  return s0 + s1;
}

/// DirectModel::evaluate: the target of the period that ended, a forward
/// pass at that period's input, the Jacobian in its first two inputs.
BACKSTEP_LANE_INLINE void net_evaluate(Block& b) {
  // tracking_error(measured, start_pose, start_heading) ⊘ output_scale(dt)
  const D dx = b.x - b.start_pose[0], dy = b.y - b.start_pose[1];
  const D inc[3] = {b.start_heading.c * dx + b.start_heading.s * dy,
                    -b.start_heading.s * dx + b.start_heading.c * dy, wrap_angle<kLanes>(b.theta - b.start_pose[2], b.bad)};
  for (int i = 0; i < 3; ++i) {
    b.target[i] = inc[i] / b.out_scale[i];
    b.nonfinite += nonfinite_marker(b.target[i]);
  }
  // SigmoidNet::forward. b = V x̄: Eigen's column-major lazy product,
  // res = V.col(0) x̄0, then res = V.col(k) x̄k + res.
  b.xbar[0] = splat<kLanes>(1.0);
  for (int k = 0; k < kIn; ++k) b.xbar[k + 1] = b.input[k];
  b.zbar[0] = splat<kLanes>(1.0);
  for (int h = 0; h < H; ++h) {
    D acc = b.netV[h] * b.xbar[0];
    for (int c = 1; c <= kIn; ++c) acc = b.netV[c * H + h] * b.xbar[c] + acc;
    // sigmoid_layer: z = (1 + e^(−b))⁻¹, σ' = z (1 − z)
    const D z = 1.0 / (1.0 + exp_negated<kLanes>(acc));
    b.zbar[h + 1] = z;
    b.dsig[h] = z * (1.0 - z);
  }
  // a = W z̄: W is row-major, so each output is a reduction of 11 products.
  for (int o = 0; o < kOut; ++o) {
    D q[H + 1];
    for (int c = 0; c <= H; ++c) q[c] = b.netW[o * (H + 1) + c] * b.zbar[c];
    b.y_out[o] = eigen_sum_10(q) + q[H];
    b.nonfinite += nonfinite_marker(b.y_out[o]);
  }
  // jacobian_columns<0, 2>: M = W[:, 1:] diag(σ'), J = M V[:, 1:3], each
  // entry a reduction of 10 products.
  for (int o = 0; o < kOut; ++o) {
    D m[H];
    for (int h = 0; h < H; ++h) m[h] = b.netW[o * (H + 1) + 1 + h] * b.dsig[h];
    for (int j = 0; j < 2; ++j) {
      D q[H];
      for (int h = 0; h < H; ++h) q[h] = m[h] * b.netV[(1 + j) * H + h];
      b.jac[o][j] = eigen_sum_10(q);
    }
  }
  b.have_jacobian = true;
  b.pending = b.online;
}

/// DirectModel::sensitivity: diag(out_scale) J diag(in_scale), zero during the warm-up.
BACKSTEP_LANE_INLINE void net_sensitivity(const Block& b, D G[3][2]) {
  const auto ready = (b.trained + bit(b.pending, 1.0)) >= b.warmup;
  for (int o = 0; o < 3; ++o)
    for (int j = 0; j < 2; ++j) G[o][j] = (b.have_jacobian ? ready : I{}) ? (b.out_scale[o] * b.jac[o][j]) * b.in_scale[j] : D{};
}

/// DirectModel::learn → SigmoidNet::train(target) with plain SGD (no
/// momentum, decay or clipping: the driver sends other options to the scalar core).
BACKSTEP_LANE_INLINE void net_learn(Block& b) {
  if (!any(b.pending)) return;
  D d_out[kOut];
  for (int o = 0; o < kOut; ++o) {
    d_out[o] = 1.0 * (b.y_out[o] - b.target[o]);  // out_weight ⊙ (y − t)
    b.nonfinite += nonfinite_marker(d_out[o]);
  }
  D d_h[H];
  D max_dh = D{};
  for (int h = 0; h < H; ++h) {
    D acc = d_out[0] * b.netW[0 * (H + 1) + 1 + h];
    for (int o = 1; o < kOut; ++o) acc = acc + d_out[o] * b.netW[o * (H + 1) + 1 + h];
    d_h[h] = acc * b.dsig[h];
    b.nonfinite += nonfinite_marker(d_h[h]);
    max_dh = lane_max(max_dh, lane_abs(d_h[h]));
  }
  // The core's overflow guard (bound + step ≤ max/8) never acts while the
  // steps summed over the run stay far below it; a lane that comes within
  // 1e300 goes to the scalar core.
  D max_x = D{};
  for (int c = 0; c <= kIn; ++c) max_x = lane_max(max_x, lane_abs(b.xbar[c]));
  D max_do = D{};
  for (int o = 0; o < kOut; ++o) max_do = lane_max(max_do, lane_abs(d_out[o]));
  const D eta = b.net_rate;
  b.bound_V += eta * (max_dh * max_x);
  b.bound_W += eta * max_do;
  b.bad |= b.pending & ((b.bound_V > 1e300) | (b.bound_W > 1e300));
  // V += (−η δ_h) x̄ᵀ, W += (−η δ_out) z̄ᵀ
  const D minus_eta = -eta;
  for (int h = 0; h < H; ++h) {
    const D s_h = minus_eta * d_h[h];
    for (int c = 0; c <= kIn; ++c) {
      D& w = b.netV[c * H + h];
      w = b.pending ? w + s_h * b.xbar[c] : w;
    }
  }
  for (int o = 0; o < kOut; ++o) {
    const D s_o = minus_eta * d_out[o];
    for (int c = 0; c <= H; ++c) {
      D& w = b.netW[o * (H + 1) + c];
      w = b.pending ? w + s_o * b.zbar[c] : w;
    }
  }
  b.trained += bit(b.pending, 1.0);
  b.pending = I{};
}

/// GainTuner::step(e, G, ∂v_c/∂α of the last command, dt).
BACKSTEP_LANE_INLINE D tuner_step(Block& b, const D e[3], const D G[3][2]) {
  // cost_gradient: de = −G (+ d G.row(2), d = [e_y, −e_x, 0], full form)
  const D d[3] = {e[1], -e[0], D{}};
  D de[3][2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) {
      const D m = -G[i][j];
      de[i][j] = b.full_gradient ? m + G[2][j] * d[i] : m;
    }
  const D w[3] = {e[0] * b.cost_weights[0], e[1] * b.cost_weights[1], e[2] * b.cost_weights[2]};
  // (wᵀ de) is a reduction of 3: (a0 + a1) + a2; then (· D) of 2.
  D t[2];
  for (int j = 0; j < 2; ++j) t[j] = (w[0] * de[0][j] + w[1] * de[1][j]) + w[2] * de[2][j];
  D g[3];
  for (int k = 0; k < 3; ++k) g[k] = t[0] * b.prev_dvc[0][k] + t[1] * b.prev_dvc[1][k];
  for (int k = 0; k < 3; ++k) b.nonfinite += nonfinite_marker(g[k]);
  if (any(b.normalised)) {
    const D norm = lane_sqrt<kLanes>((g[0] * g[0] + g[1] * g[1]) + g[2] * g[2]);
    const D divisor = 1.0 + norm / b.gradient_scale;
    for (D& gk : g) gk = b.normalised ? gk / divisor : gk;
  }
  I clipped = I{};
  for (int i = 0; i < 3; ++i) {
    const D step = b.learning_rate[i] * g[i] + b.leakage_dt * (b.gains[i] - b.nominal[i]);
    const D next = b.gains[i] - step;
    const D c = lane_min(lane_max(next, b.k_min[i]), b.k_max[i]);
    clipped |= b.adapt[i] & (c != next);
    b.gains[i] = b.adapt[i] ? c : b.gains[i];
  }
  // project_damping: K_θ ≥ 2 ζ_min √K_y
  if (any(b.damped)) {
    const D need = (2.0 * b.min_damping) * lane_sqrt<kLanes>(b.gains[1]);
    const I active = b.damped & ~(b.gains[2] >= need);
    const D raised = b.adapt[2] ? lane_min(need, b.k_max[2]) : b.gains[2];
    const I enough = b.adapt[2] & (raised >= need);
    const D r = raised / (2.0 * b.min_damping);
    const D capped = lane_max(lane_min(b.gains[1], r * r), b.k_min[1]);
    b.gains[1] = (active & ~enough & b.adapt[1]) ? capped : b.gains[1];
    b.gains[2] = active ? raised : b.gains[2];
    clipped |= active;
  }
  return bit(clipped, kGainsClipped);
}

/// One control period of the block's controller at the measured state.
BACKSTEP_LANE_INLINE void controller_step(Block& b, const Reference& r, const HeadingLanes& heading,
                                          StepOutput& out) {
  // tracking_error(ref.pose, pose, heading)
  const D dx = r.x - b.x, dy = r.y - b.y;
  const D e[3] = {heading.c * dx + heading.s * dy, -heading.s * dx + heading.c * dy,
                  wrap_angle<kLanes>(r.theta - b.theta, b.bad)};
  D sin_e, cos_e;
  sin_cos<kLanes>(e[2], sin_e, cos_e);  // kanayama_law and command_gain_sensitivity
  out.status = D{};
  const bool adaptive = b.controller != KernelController::fixed;
  if (adaptive && b.has_previous) {
    D G0[3][2];
    if (b.controller == KernelController::adaptive_nn) {
      net_evaluate(b);
      net_sensitivity(b, G0);
    } else {
      arc_sensitivity(b, G0);
    }
    // rotate_sensitivity(G, heading.minus(previous))
    const HeadingLanes turn = heading.minus(b.prev_heading);
    D G[3][2];
    for (int j = 0; j < 2; ++j) {
      G[0][j] = turn.c * G0[0][j] + turn.s * G0[1][j];
      G[1][j] = -turn.s * G0[0][j] + turn.c * G0[1][j];
      G[2][j] = G0[2][j];
    }
    out.status += tuner_step(b, e, G);
  }
  I limited[2];
  backstepping_core(b, r, e, sin_e, cos_e, out, limited);
  b.has_last = true;
  if (!adaptive) return;
  if (b.controller == KernelController::adaptive_nn) net_learn(b);
  // command_gain_sensitivity(e, v_r), rows times 0 where a limit clipped
  // (row(i) *= share with share 0: −0 where the entry is negative, as there)
  b.prev_dvc[0][0] = limited[0] ? e[0] * 0.0 : e[0];
  b.prev_dvc[0][1] = b.prev_dvc[0][2] = b.prev_dvc[1][0] = D{};
  b.prev_dvc[1][1] = limited[1] ? (r.v * e[1]) * 0.0 : r.v * e[1];
  b.prev_dvc[1][2] = limited[1] ? (r.v * sin_e) * 0.0 : r.v * sin_e;
  // the source's record_command
  if (b.controller == KernelController::adaptive_nn) {
    b.input[0] = out.command[0] / b.speed_scale;
    b.input[1] = out.command[1] / b.turn_scale;
    b.input[2] = b.v / b.speed_scale;
    b.input[3] = b.omega / b.turn_scale;
    b.start_pose[0] = b.x;
    b.start_pose[1] = b.y;
    b.start_pose[2] = b.theta;
    b.start_heading = heading;
  } else {
    b.arc_command[0] = out.command[0];
    b.arc_command[1] = out.command[1];
  }
  b.prev_heading = heading;
  b.has_previous = true;
}

// ----------------------------------------------------------------- plant

struct Input {
  D u[2];
};

/// ReducedDynamics::input_acceleration(τ): u = B_acc τ (Eigen: B.col(0) τ0, then B.col(1) τ1 + ·).
BACKSTEP_LANE_INLINE Input input_acceleration(const Block& b, const D tau[2]) {
  return {{b.input_acc[1] * tau[1] + b.input_acc[0] * tau[0], b.input_acc[3] * tau[1] + b.input_acc[2] * tau[0]}};
}

/// acceleration_from_input: u − (ω N + F) η.
BACKSTEP_LANE_INLINE void acceleration(const Block& b, const D eta[2], const Input& in, D a[2]) {
  const D m00 = eta[1] * b.coriolis_acc[0] + b.friction_acc[0], m01 = eta[1] * b.coriolis_acc[1] + b.friction_acc[1];
  const D m10 = eta[1] * b.coriolis_acc[2] + b.friction_acc[2], m11 = eta[1] * b.coriolis_acc[3] + b.friction_acc[3];
  a[0] = in.u[0] - (m01 * eta[1] + m00 * eta[0]);
  a[1] = in.u[1] - (m11 * eta[1] + m10 * eta[0]);
}

/// TorqueDisturbance::Sequence per lane (zero where the plant has none).
struct Disturbance {
  D s[2], c[2];
  BACKSTEP_LANE_INLINE void advance(const Block& b) {
    for (int i = 0; i < 2; ++i) {
      const D sn = s[i] * b.dist_step_c + c[i] * b.dist_step_s;
      c[i] = c[i] * b.dist_step_c - s[i] * b.dist_step_s;
      s[i] = sn;
    }
  }
  BACKSTEP_LANE_INLINE Input input(const Block& b, const D torque[2]) const {
    const D t[2] = {torque[0] + (b.dist_bias[0] + b.dist_amplitude[0] * s[0]),
                    torque[1] + (b.dist_bias[1] + b.dist_amplitude[1] * s[1])};
    return input_acceleration(b, t);
  }
};

/// Plant::step over [t, t + T] with the torque held, from the heading's
/// cos, sin already computed for the controller.
BACKSTEP_LANE_INLINE void plant_step(Block& b, const D torque[2], D t, HeadingLanes heading) {
  const D h = b.h, half = b.half, sixth = b.sixth;
  Disturbance dist{};  // zero where no lane is disturbed (never read then)
  Input u1;
  if (b.any_disturbed) {
    const D wt = b.dist_omega * t;
    for (int i = 0; i < 2; ++i) sin_cos<kLanes>(wt + b.dist_phase[i], dist.s[i], dist.c[i]);
    u1 = dist.input(b, torque);
  } else {
    const D t0[2] = {torque[0] + 0.0, torque[1] + 0.0};  // τ + (bias + amplitude ⊙ 0)
    u1 = input_acceleration(b, t0);
  }
  const Input held = u1;
  D px = b.x, py = b.y, theta = b.theta;
  D eta[2] = {b.v, b.omega};
  for (int k = 0; k < b.substeps; ++k) {
    Input u2 = held, u4 = held;
    if (b.any_disturbed) {
      dist.advance(b);
      u2 = dist.input(b, torque);
      dist.advance(b);
      u4 = dist.input(b, torque);
    }
    D a1[2], a2[2], a3[2], a4[2];
    acceleration(b, eta, u1, a1);
    const D eta2[2] = {eta[0] + half * a1[0], eta[1] + half * a1[1]};
    acceleration(b, eta2, u2, a2);
    const D eta3[2] = {eta[0] + half * a2[0], eta[1] + half * a2[1]};
    acceleration(b, eta3, u2, a3);
    const D eta4[2] = {eta[0] + h * a3[0], eta[1] + h * a3[1]};
    acceleration(b, eta4, u4, a4);
    const HeadingLanes h2 = heading.plus(half * eta[1]), h3 = heading.plus(half * eta2[1]),
                       h4 = heading.plus(h * eta3[1]);
    const D dtheta = sixth * (eta[1] + 2.0 * (eta2[1] + eta3[1]) + eta4[1]);
    px = px + sixth * (eta[0] * heading.c + 2.0 * (eta2[0] * h2.c + eta3[0] * h3.c) + eta4[0] * h4.c);
    py = py + sixth * (eta[0] * heading.s + 2.0 * (eta2[0] * h2.s + eta3[0] * h3.s) + eta4[0] * h4.s);
    for (int i = 0; i < 2; ++i) eta[i] = eta[i] + sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]);
    theta = theta + dtheta;
    heading = heading.plus(dtheta);
    u1 = u4;
  }
  b.x = px;
  b.y = py;
  b.theta = wrap_angle<kLanes>(theta, b.bad);
  b.v = eta[0];
  b.omega = eta[1];
  b.nonfinite += nonfinite_marker(b.x) + nonfinite_marker(b.y) + nonfinite_marker(b.theta) +
                 nonfinite_marker(b.v) + nonfinite_marker(b.omega);
}

// --------------------------------------------------------------- metrics

/// MetricsAccumulator::add of the period's sample {t, e, v, ω, ω_c, τ,
/// saturated} (Simulation's: the state measured at t, the step's outputs).
BACKSTEP_LANE_INLINE void add_metrics(Block& b, D t, const StepOutput& o) {
  D ep;
  for (int i = 0; i < kLanes; ++i) ep[i] = ::hypot(o.error[0][i], o.error[1][i]);  // std::hypot
  const D eh = lane_abs(o.error[2]);
  const D T = b.T;
  b.m_position_iae += ep * T;
  b.m_position_ise += ep * ep * T;
  b.m_position_max = lane_max(b.m_position_max, ep);
  b.m_heading_iae += eh * T;
  b.m_heading_ise += eh * eh * T;
  b.m_heading_max = lane_max(b.m_heading_max, eh);
  const auto steady = t >= b.steady_from;
  b.m_steady_pos = steady ? b.m_steady_pos + ep * ep : b.m_steady_pos;
  b.m_position_steady_max = steady ? lane_max(b.m_position_steady_max, ep) : b.m_position_steady_max;
  b.m_steady_head = steady ? b.m_steady_head + eh * eh : b.m_steady_head;
  b.m_steady_n = steady ? b.m_steady_n + 1.0 : b.m_steady_n;
  const auto above = ~(ep < b.reach_threshold);
  b.m_above |= above;
  b.m_last_above_t = above ? t : b.m_last_above_t;
  const auto later = b.m_samples > 0.0;
  const D w_dot = (b.omega - b.m_last_omega) / T, v_dot = (b.v - b.m_last_v) / T;
  b.m_angular_accel = later ? b.m_angular_accel + w_dot * w_dot * T : b.m_angular_accel;
  b.m_linear_accel = later ? b.m_linear_accel + v_dot * v_dot * T : b.m_linear_accel;
  b.m_omega_c_variation =
      later ? b.m_omega_c_variation + lane_abs(o.command[1] - b.m_last_omega_c) : b.m_omega_c_variation;
  b.m_last_omega = b.omega;
  b.m_last_v = b.v;
  b.m_last_omega_c = o.command[1];
  const D tr = o.torque[0], tl = o.torque[1];
  b.m_effort += (tr * tr + tl * tl) * T;
  b.m_torque_max = lane_max(lane_max(b.m_torque_max, lane_abs(tr)), lane_abs(tl));  // std::max({m, |τ_R|, |τ_L|})
  b.m_saturated = o.saturated ? b.m_saturated + 1.0 : b.m_saturated;
  b.m_first_t = later ? b.m_first_t : t;
  b.m_last_t = t;
  b.m_samples += 1.0;
}

// ------------------------------------------------------------ the loop

void advance(void* block, const ChunkIO& io, bool* exotic) {
  Block& b = *static_cast<Block*>(block);
  for (int k = 0; k < io.periods; ++k) {
    const long period = io.first_period + k;
    const D t = double(period) * b.T;  // Scalar(double(k) * double(T))
    Reference r;
    D* fields[5] = {&r.x, &r.y, &r.theta, &r.v, &r.omega};
    if (io.shared_reference) {
      const double* row = io.reference[0] + 5 * k;
      for (int f = 0; f < 5; ++f) *fields[f] = splat<kLanes>(row[f]);
    } else {
      for (int f = 0; f < 5; ++f) *fields[f] = gather([&](int i) { return io.reference[i][5 * k + f]; });
    }
    b.nonfinite += nonfinite_marker(r.x) + nonfinite_marker(r.y) + nonfinite_marker(r.theta) +
                   nonfinite_marker(r.v) + nonfinite_marker(r.omega);
    HeadingLanes heading;
    libm_sin_cos<kLanes>(b.theta, heading.s, heading.c);  // HeadingRotation::of(θ): controller and plant
    StepOutput o;
    controller_step(b, r, heading, o);
    // The log row (LogRow without t): the state measured at t_k, the reference, the outputs.
    const D row[kKernelColumns] = {b.x,          b.y,          b.theta,      r.x,          r.y,         r.theta,
                                   r.v,          r.omega,      o.error[0],   o.error[1],   o.error[2],  b.v,
                                   b.omega,      o.command[0], o.command[1], o.torque[0],  o.torque[1], o.gains[0],
                                   o.gains[1],   o.gains[2],   o.velocity_error[0], o.velocity_error[1], o.status};
    double* out = io.out + std::size_t(k) * kKernelColumns * kLanes;
    for (int c = 0; c < kKernelColumns; ++c) __builtin_memcpy(out + c * kLanes, &row[c], sizeof(D));
    add_metrics(b, t, o);
    plant_step(b, o.torque, t, heading);
  }
  for (int i = 0; i < kLanes; ++i)
    if (b.bad[i] != 0 || b.nonfinite[i] != 0) exotic[i] = true;
}

void* create(KernelController controller, int substeps, const LaneParams* const* params) {
  Block* b = new Block;
  init(*b, controller, substeps, params);
  return b;
}

void destroy(void* block) { delete static_cast<Block*>(block); }

void metrics(const void* block, LaneMetrics* out) {
  const Block& b = *static_cast<const Block*>(block);
  for (int i = 0; i < kLanes; ++i) {
    LaneMetrics& m = out[i];
    m.position_iae = b.m_position_iae[i], m.position_ise = b.m_position_ise[i];
    m.position_max = b.m_position_max[i], m.position_steady_max = b.m_position_steady_max[i];
    m.heading_iae = b.m_heading_iae[i], m.heading_ise = b.m_heading_ise[i], m.heading_max = b.m_heading_max[i];
    m.angular_accel_integral = b.m_angular_accel[i], m.linear_accel_integral = b.m_linear_accel[i];
    m.omega_command_variation = b.m_omega_c_variation[i], m.effort = b.m_effort[i];
    m.torque_max = b.m_torque_max[i];
    m.steady_pos = b.m_steady_pos[i], m.steady_head = b.m_steady_head[i];
    m.steady_n = b.m_steady_n[i], m.saturated = b.m_saturated[i], m.samples = b.m_samples[i];
    m.above = b.m_above[i] != 0;
    m.last_above_t = b.m_last_above_t[i], m.first_t = b.m_first_t[i], m.last_t = b.m_last_t[i];
    m.last_omega = b.m_last_omega[i], m.last_v = b.m_last_v[i], m.last_omega_c = b.m_last_omega_c[i];
  }
}

}  // namespace
}  // namespace backstep::batch::BACKSTEP_BATCH_NS

namespace backstep::batch {

const KernelOps& BACKSTEP_BATCH_ENTRY() {
  static const KernelOps ops{BACKSTEP_BATCH_NAME, BACKSTEP_BATCH_NS::kLanes, &BACKSTEP_BATCH_NS::create,
                             &BACKSTEP_BATCH_NS::destroy, &BACKSTEP_BATCH_NS::advance,
                             &BACKSTEP_BATCH_NS::metrics};
  return ops;
}

}  // namespace backstep::batch
