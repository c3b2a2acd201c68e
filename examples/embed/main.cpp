// The smallest robot loop: the gains and limits of a scenario file, the
// fixed-gain back-stepping controller, and a sensor callback that turns each
// measurement into wheel torques. The "robot" here is the simulated plant;
// on hardware, read_sensor and write_motors talk to the drivers.
// Usage: embed SCENARIO.yaml    (exits 0 when the robot tracks to within 1 cm)
#include <backstep/controller.hpp>
#include <backstep_io/config_loader.hpp>

#include <cmath>
#include <cstdio>

using namespace backstep;

struct FakeRobot {  // stands in for the motor drivers and the odometry
  Plant<double> plant;
  PlantState<double> state;  // [x, y, θ, v, ω]
  double t = 0;
  PlantState<double> read_sensor() const { return state; }
  void write_motors(const Vec2<double>& torque, double dt) {
    plant.step(state, torque, t, dt, 10);
    t += dt;
  }
};

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: embed SCENARIO.yaml\n");
    return 2;
  }
  const ScenarioConfig cfg = io::load_scenario(argv[1]);  // or throws io::ConfigError "FILE:LINE: KEY: ..."
  FixedGainController<double> controller(backstepping_params<double>(cfg));  // validated here, once
  const auto reference = make_trajectory<double>(cfg.trajectory);
  const double dt = cfg.control_period;
  FakeRobot robot{Plant<double>(plant_params<double>(cfg)), cfg.simulation_params<double>().initial_state};
  controller.reset(robot.read_sensor());

  // The real-time part: noexcept, no allocation, no clock; a fault gives zero torque.
  ControlOutput<double> out;
  const auto on_sensor = [&](double t, const PlantState<double>& measured) noexcept -> Vec2<double> {
    const Status s = controller.step(reference->sample(t), measured, dt, out);
    return is_fault(s) ? Vec2<double>::Zero() : out.torque;
  };
  for (long k = 0; k * dt < cfg.duration; ++k) robot.write_motors(on_sensor(k * dt, robot.read_sensor()), dt);

  const double error = std::hypot(out.error[0], out.error[1]);
  std::printf("embed: %s with K_x %g, K_y %g, K_theta %g: final position error %.1e m\n", cfg.name.c_str(),
              out.gains[0], out.gains[1], out.gains[2], error);
  return error < 0.01 ? 0 : 1;
}
