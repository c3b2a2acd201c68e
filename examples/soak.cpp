// Soak: SOAK_PERIODS (default 10^7, over 27 h simulated at T = 10 ms) control
// periods of adaptive-nn on circular_mismatch, driving the controller and the
// plant directly with a streaming MetricsAccumulator (no log). The circle is
// periodic, so the reference is valid for any t.
//
// Checks: no fault and no NaN, gains within [k_min, k_max], network weights
// bounded, position error bounded after the first 30 s. Prints the figures.
// Usage: backstep_soak [PERIODS]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "backstep/scenario.hpp"

int main(int argc, char** argv) {
  using namespace backstep;
  const long periods = argc > 1 ? std::atol(argv[1]) : 10000000L;
  const ScenarioConfig sc = paper_scenario("circular_mismatch");
  const double T = sc.control_period;
  const auto traj = make_trajectory<double>(sc.trajectory);
  const Plant<double> plant(plant_params<double>(sc));
  auto base = make_controller<double>(sc, "adaptive-nn");
  auto& ctrl = dynamic_cast<AdaptiveNnController<double>&>(*base);
  const GainTunerParams<double> tp = tuner_params<double>(sc);
  PlantState<double> x = sc.simulation_params<double>().initial_state;
  ctrl.reset(x);
  MetricsAccumulator<double> metrics(T, double(periods) * T);

  long faults = 0, non_finite = 0, gains_out = 0;
  double max_w = 0, max_err_settled = 0, max_tau = 0;
  Vec3<double> kmin = Vec3<double>::Constant(1e300), kmax = Vec3<double>::Constant(-1e300);
  const long settle = long(30.0 / T);
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < periods; ++k) {
    const double t = double(k) * T;
    const ReferenceSample<double> ref = traj->sample(t);
    ControlOutput<double> out;
    const Status s = ctrl.step(ref, x, T, out);
    if (is_fault(s)) ++faults;
    if (!all_finite(out.torque) || !all_finite(out.command) || !all_finite(x)) ++non_finite;
    const Vec3<double>& g = ctrl.tuner().gain_vector();
    for (int i = 0; i < 3; ++i) {
      if (!(g[i] >= tp.k_min[i] && g[i] <= tp.k_max[i])) ++gains_out;
      kmin[i] = std::min(kmin[i], g[i]);
      kmax[i] = std::max(kmax[i], g[i]);
    }
    const double ep = std::hypot(out.error[0], out.error[1]);
    if (k >= settle) max_err_settled = std::max(max_err_settled, ep);
    max_tau = std::max(max_tau, out.torque.cwiseAbs().maxCoeff());
    metrics.add({t, out.error[0], out.error[1], out.error[2], x[3], x[4], out.command[1], out.torque[0], out.torque[1],
                 has(s, Status::torque_saturated)});
    if ((k & 1023) == 0 || k + 1 == periods) {
      const auto& net = ctrl.source().net();
      max_w = std::max({max_w, net.V().cwiseAbs().maxCoeff(), net.W().cwiseAbs().maxCoeff()});
    }
    if (plant.step(x, out.torque, t, T, sc.substeps) != Status::ok) ++non_finite;
    if ((k + 1) % 1000000 == 0)
      std::printf("soak: %ld periods, e_pos %.4f m, gains [%.3f %.3f %.3f], max|w| %.3f\n", k + 1, ep, g[0], g[1],
                  g[2], max_w);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Metrics m = metrics.result();
  const Vec3<double>& g = ctrl.tuner().gain_vector();
  std::printf("soak: adaptive-nn on circular_mismatch, %ld periods = %.1f h simulated, wall %.1f s (%.2f us/period)\n",
              periods, double(periods) * T / 3600, wall, 1e6 * wall / double(periods));
  std::printf("soak: faults %ld, non-finite %ld, gains out of bounds %ld\n", faults, non_finite, gains_out);
  std::printf("soak: position error max %.4f m (after 30 s: %.4f m), RMS %.4f m, steady RMS %.4f m, max |tau| %.3f N m\n",
              m.position_max, max_err_settled, m.position_rms, m.position_steady_rms, max_tau);
  std::printf("soak: final gains [%.4f %.4f %.4f], range K_y [%.3f, %.3f], K_theta [%.3f, %.3f]\n", g[0], g[1], g[2],
              kmin[1], kmax[1], kmin[2], kmax[2]);
  std::printf("soak: network max |w| %.4f, last prediction error %.3g\n", max_w,
              double(ctrl.source().last_prediction_error()));
  const bool ok = faults == 0 && non_finite == 0 && gains_out == 0 && std::isfinite(max_w) && max_w < 1e3 &&
                  max_err_settled < 0.25;
  std::printf("soak: %s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
