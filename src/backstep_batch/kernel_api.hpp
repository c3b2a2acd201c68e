// The interface between the batch driver (batch_simulation.cpp, built with
// the project's flags) and the SIMD kernel (kernel.cpp, built once per
// instruction set: SSE2, AVX2, AVX-512).
//
// Only plain data crosses it: a kernel unit includes no Eigen and no
// backstep header, so no inline function compiled with AVX-512 can be
// merged by the linker into code that runs on an SSE2 machine.
#pragma once

#include <cstdint>

namespace backstep::batch {

/// The controllers the kernel runs itself.
enum class KernelController : std::uint8_t { fixed, adaptive_exact, adaptive_nn };

/// Everything one run (one lane) is made of, as numbers. Matrices are
/// row-major, so m[2 * i + j] is row i, column j. The driver fills these
/// from the scalar core's own objects (batch_simulation.cpp).
struct LaneParams {
  // simulation
  double period;            ///< T [s]
  double initial_state[5];  ///< [x, y, θ, v, ω]
  // plant: η̇ = u − (ω N + F) η with u = B (τ + τ_d), all already multiplied by M̄⁻¹
  double input_acc[4], coriolis_acc[4], friction_acc[4];
  bool disturbed;
  double dist_bias[2], dist_amplitude[2], dist_phase[2];
  double dist_omega;                      ///< 2π f [rad/s]
  double dist_step_sin, dist_step_cos;    ///< sin, cos of 2π f h/2 (TorqueDisturbance::Sequence's turn)
  // Kanayama + wheel PD
  double gains[3];
  double v_max, omega_max, accel_max, alpha_max;
  double kp[2], kd[2], derivative_filter, torque_max;
  bool curvature_keeping;
  double wheel_radius, half_track;  ///< the controller's nominal geometry
  // gain tuner (adaptive-exact, adaptive-nn)
  double cost_weights[3], learning_rate[3], k_min[3], k_max[3];
  bool adapt[3];
  bool full_gradient;
  double gradient_scale, leakage, min_damping;
  // direct model (adaptive-nn): V is 10 × 5 (column 0 the biases), W is 3 × 11
  double net_V[10 * 5], net_W[3 * 11];
  double speed_scale, turn_scale, net_learning_rate;
  bool online;
  double trained_periods;  ///< DirectModel::trained_periods() after reset()
  double warmup_periods;
  // metrics (MetricsAccumulator)
  double steady_from;      ///< a sample from this time on is in the steady window [s]
  double reach_threshold;  ///< [m]
};

/// One lane's MetricsAccumulator::Sums (metrics.hpp), field for field, as
/// the kernel accumulates them: add()'s operations in add()'s order.
struct LaneMetrics {
  double position_iae, position_ise, position_max, position_steady_max;
  double heading_iae, heading_ise, heading_max;
  double angular_accel_integral, linear_accel_integral, omega_command_variation, effort, torque_max;
  double steady_pos, steady_head;
  double steady_n, saturated, samples;  ///< counts (exact below 2⁵³)
  bool above;
  double last_above_t, first_t, last_t, last_omega, last_v, last_omega_c;
};

constexpr int kNetHidden = 10;

/// The log columns the kernel writes per period, in LogRow order without t.
constexpr int kKernelColumns = 23;

/// One chunk of periods for one block of lanes.
struct ChunkIO {
  long first_period;  ///< k of the chunk's first period (t_k = k T per lane)
  int periods;        ///< periods in this chunk (≤ the kernel's chunk capacity)
  /// Per lane: the reference of each period of the chunk, 5 numbers a period
  /// [x_r, y_r, θ_r, v_r, ω_r]. Lanes on the same trajectory share a table.
  const double* const* reference;
  bool shared_reference;  ///< every lane's pointer is the same
  /// Out: [period][column][lane], kKernelColumns × lanes numbers a period.
  double* out;
};

/// One instruction set's kernel. A block advances `lanes` runs together;
/// lanes whose values leave what the kernel reproduces exactly (a fault, a
/// non-finite number, an angle beyond its exact wrap) are flagged in
/// `exotic` and the driver runs them again with the scalar core.
struct KernelOps {
  const char* name;  ///< "sse2", "avx2", "avx512"; on ARM64 "baseline", "neon"
  int lanes;         ///< runs per block
  /// A block in its initial state; `params[lane]` for every lane.
  void* (*create)(KernelController controller, int substeps, const LaneParams* const* params);
  void (*destroy)(void* block);
  /// Advance chunk.periods periods; exotic[lane] becomes true (never false again).
  void (*advance)(void* block, const ChunkIO& chunk, bool* exotic);
  /// The metrics' sums of every lane so far (out[lane], `lanes` of them).
  void (*metrics)(const void* block, LaneMetrics* out);
};

const KernelOps& kernel_sse2();
const KernelOps& kernel_avx2();
const KernelOps& kernel_avx512();
// ARM64's (src/backstep_batch/CMakeLists.txt): without SIMD, and NEON.
const KernelOps& kernel_baseline();
const KernelOps& kernel_neon();

}  // namespace backstep::batch
