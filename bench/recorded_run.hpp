// A realistic input sequence for the per-step benchmarks: the first
// `periods` control periods of the circular paper scenario under the fixed
// controller (the initial transient from the circle's centre, then tracking).
#pragma once

#include <vector>

#include "backstep/scenario.hpp"

namespace backstep_bench {

template <class Scalar>
struct RecordedPeriod {
  backstep::ReferenceSample<Scalar> ref;
  backstep::PlantState<Scalar> state;  ///< measured at the start of the period
  backstep::Vec2<Scalar> command;      ///< [v_c, ω_c] of the fixed controller
  backstep::Vec2<Scalar> torque;       ///< applied over the period
  backstep::Vec3<Scalar> error;        ///< e_p
};

template <class Scalar>
using Recording = std::vector<RecordedPeriod<Scalar>, Eigen::aligned_allocator<RecordedPeriod<Scalar>>>;

template <class Scalar>
Recording<Scalar> record_circular(int periods = 1000) {
  const backstep::ScenarioConfig cfg = backstep::paper_scenario("circular");
  backstep::ScenarioRun<Scalar> run(cfg, "fixed");
  auto& sim = run.simulation();
  const Scalar T = Scalar(cfg.control_period);
  Recording<Scalar> rec;
  rec.reserve(std::size_t(periods));
  for (int k = 0; k < periods && !sim.done(); ++k) {
    RecordedPeriod<Scalar> p;
    p.ref = run.trajectory().sample(Scalar(double(k) * double(T)));
    p.state = sim.state();
    sim.step();
    const auto& row = sim.log().back();
    p.command << row.v_c, row.omega_c;
    p.torque << row.tau_r, row.tau_l;
    p.error << row.e_x, row.e_y, row.e_theta;
    rec.push_back(p);
  }
  return rec;
}

}  // namespace backstep_bench
