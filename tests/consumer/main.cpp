// Closes the loop on the circular reference with only the installed headers
// and exits 0 when the robot converged.
#include <backstep/simulation.hpp>

#include <cstdio>

int main() {
  using namespace backstep;
  const CircularTrajectory<double> reference;
  const Plant<double> plant;
  FixedGainController<double> controller;
  SimulationParams<double> params;
  params.duration = 20;
  Simulation<double> sim(reference, plant, controller, params);
  sim.run();
  const Metrics m = sim.metrics();
  std::printf("consumer: position steady-state RMS %.3g m\n", m.position_steady_rms);
  return m.position_steady_rms < 0.01 ? 0 : 1;
}
