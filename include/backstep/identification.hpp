// Floor 5: offline pre-training of the direct model from an identification
// run (what `backstep identify` does, and what adaptive-nn does at
// construction unless it is given weights).
//
// Why: in closed loop the commands and the measured velocities are nearly
// equal, so online data alone cannot tell the network which of its inputs
// moves the robot; its Jacobian in the commands, the very thing the gain
// tuner needs, stays undetermined. The excitation below breaks that tie.
//
// Excitation signal: the wheel PD loop alone tracks random steps of
// [v_c, ω_c]. Every hold time, drawn uniformly from [hold_min, hold_max],
// a new command is drawn uniformly from
// [−a_v v_s, a_v v_s] × [−a_ω ω_s, a_ω ω_s] (v_s, ω_s the model's speed
// scales). The robot starts at rest. Random numbers are splitmix64 from
// `seed`, so the run is the same on every platform.
//
// Not real-time: it allocates the data set. Deterministic.
#pragma once

#include <vector>

#include "backstep/direct_model.hpp"
#include "backstep/wheel_pd.hpp"

namespace backstep {

/// The identification run before adaptive-nn starts: random piecewise-constant
/// commands, then offline SGD (the keys controller.direct_model.pretrain.*).
template <class Scalar>
struct ExcitationParams {
  Scalar duration = Scalar(120);        ///< [s] of excitation
  Scalar speed_amplitude = Scalar(0.8); ///< a_v, fraction of the model's speed scale
  Scalar turn_amplitude = Scalar(0.8);  ///< a_ω, fraction of the model's turn scale
  Scalar hold_min = Scalar(0.05);       ///< [s]
  Scalar hold_max = Scalar(0.6);        ///< [s]
  /// of the random commands and the shuffle
  std::uint64_t seed = 7;
  int epochs = 30;                       ///< passes of SGD over the shuffled data
  Scalar learning_rate = Scalar(0.02);   ///< offline SGD step

  /// The first parameter out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.direct_model.pretrain.duration", duration)).ok()) return e;
    if (!(e = check_positive("controller.direct_model.pretrain.speed_amplitude", speed_amplitude)).ok()) return e;
    if (!(e = check_positive("controller.direct_model.pretrain.turn_amplitude", turn_amplitude)).ok()) return e;
    if (!(e = check_positive("controller.direct_model.pretrain.hold_min", hold_min)).ok()) return e;
    if (!(hold_max >= hold_min))
      return {"controller.direct_model.pretrain.hold_max", double(hold_max), ">= controller.direct_model.pretrain.hold_min"};
    if (epochs < 0 || epochs > 10000)
      return {"controller.direct_model.pretrain.epochs", double(epochs), "an integer in [0, 10000]"};
    return check_positive("controller.direct_model.pretrain.learning_rate", learning_rate);
  }
};

/// What an identification run did.
struct IdentificationReport {
  /// samples collected (one per control period)
  long samples = 0;
  double mse_initial = 0;  ///< mean ‖ỹ − target‖² over the data before training (normalised units)
  double mse_final = 0;    ///< the same after training
  /// passes of SGD made
  int epochs = 0;
};

/// One identification sample: network input and normalised target.
template <class Scalar>
struct IdentificationSample {
  /// [v_c/v_s, ω_c/ω_s, v/v_s, ω/ω_s], the network's input
  Eigen::Matrix<Scalar, 4, 1> input;
  /// ỹ, the one-period increment in the robot frame, normalised
  Eigen::Matrix<Scalar, 3, 1> target;
};

/// Run the excitation on `plant` with the PD loop, collect the samples.
template <class Scalar, int Hidden>
std::vector<IdentificationSample<Scalar>> excitation_data(const Plant<Scalar>& plant, const WheelPdParams<Scalar>& pd_params,
                                                          const WheelGeometry<Scalar>& geometry, Scalar period, int substeps,
                                                          const DirectModel<Scalar, Hidden>& model,
                                                          const ExcitationParams<Scalar>& ex) {
  throw_if_invalid(ex.validate());
  throw_if_invalid(check_positive("simulation.control_period", period));
  const DirectModelParams<Scalar>& mp = model.params();
  WheelPd<Scalar> pd(pd_params);
  detail::SplitMix64 rng{ex.seed};
  const auto uniform01 = [&rng]() { return Scalar(0.5 * (rng.symmetric() + 1.0)); };
  const long n = long(double(ex.duration) / double(period));
  std::vector<IdentificationSample<Scalar>> data;
  data.reserve(std::size_t(n));
  PlantState<Scalar> s = PlantState<Scalar>::Zero();
  Vec2<Scalar> command = Vec2<Scalar>::Zero();
  Scalar hold = Scalar(0);
  WheelPdOutput<Scalar> out;
  ActuatorState<Scalar> motors;  // the motors' lag carries over from period to period, as in the closed loop
  for (long k = 0; k < n; ++k) {
    if (hold <= Scalar(0)) {
      command << ex.speed_amplitude * mp.speed_scale * Scalar(rng.symmetric()),
          ex.turn_amplitude * mp.turn_scale * Scalar(rng.symmetric());
      hold = ex.hold_min + (ex.hold_max - ex.hold_min) * uniform01();
    }
    hold -= period;
    IdentificationSample<Scalar> d;
    d.input << command[0] / mp.speed_scale, command[1] / mp.turn_scale, s[3] / mp.speed_scale, s[4] / mp.turn_scale;
    pd.step(body_to_wheel(geometry, command), body_to_wheel(geometry, Vec2<Scalar>(s.template tail<2>())), period, out);
    const Vec3<Scalar> start = s.template head<3>();
    plant.step(s, motors, out.torque, Scalar(double(k) * double(period)), period, substeps);
    d.target = model.normalised_increment(start, s.template head<3>(), period);
    data.push_back(d);
  }
  return data;
}

/// Train `model`'s network on the excitation run and make the result its
/// initial weights. Returns the fit before and after.
template <class Scalar, int Hidden>
IdentificationReport identify(const Plant<Scalar>& plant, const WheelPdParams<Scalar>& pd_params,
                              const WheelGeometry<Scalar>& geometry, Scalar period, int substeps,
                              DirectModel<Scalar, Hidden>& model, const ExcitationParams<Scalar>& ex) {
  std::vector<IdentificationSample<Scalar>> data =
      excitation_data(plant, pd_params, geometry, period, substeps, model, ex);
  typename DirectModel<Scalar, Hidden>::Net net = model.net();
  const auto mse = [&]() {
    double sum = 0;
    for (const auto& d : data) {
      net.forward(d.input);
      sum += double((net.output() - d.target).squaredNorm());
    }
    return data.empty() ? 0.0 : sum / double(data.size());
  };
  IdentificationReport r;
  r.samples = long(data.size());
  r.mse_initial = mse();
  detail::SplitMix64 rng{ex.seed ^ 0x5eedULL};
  for (int epoch = 0; epoch < ex.epochs; ++epoch) {
    for (std::size_t i = data.size(); i > 1; --i) std::swap(data[i - 1], data[std::size_t(rng.next() % i)]);
    for (const auto& d : data) {
      net.forward(d.input);
      net.train(d.target, ex.learning_rate);
    }
  }
  r.epochs = ex.epochs;
  r.mse_final = mse();
  model.set_initial_weights(net);
  return r;
}

}  // namespace backstep
