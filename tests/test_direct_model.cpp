#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "test_support.hpp"

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

// The plant's true one-period sensitivity T_e ∂Δq/∂[v_c, ω_c] with the PD
// loop in between, by central differences, from a steady state.
Mat32<double> true_sensitivity(const ScenarioConfig& s, const Vec2<double>& nu) {
  const Plant<double> plant(plant_params<double>(s));
  const BacksteppingParams<double> b = backstepping_params<double>(s);
  Mat32<double> G;
  for (int j = 0; j < 2; ++j) {
    Vec3<double> d[2];
    for (int sign = 0; sign < 2; ++sign) {
      Vec2<double> cmd = nu;
      cmd[j] += sign ? -1e-4 : 1e-4;
      WheelPd<double> pd(b.wheel_pd);
      WheelPdOutput<double> out;
      PlantState<double> st;
      st << 0, 0, 0, nu[0], nu[1];
      pd.step(body_to_wheel(b.geometry, nu), body_to_wheel(b.geometry, nu), 0.01, out);  // steady history
      pd.step(body_to_wheel(b.geometry, cmd), body_to_wheel(b.geometry, nu), 0.01, out);
      plant.step(st, out.torque, 0.0, 0.01, 10);
      d[sign] = tracking_error(Vec3<double>(st.head<3>()), Vec3<double>(Vec3<double>::Zero()));
    }
    G.col(j) = (d[0] - d[1]) / 2e-4;
  }
  return G;
}

TEST(DirectModel, OnlineTrainingCutsThePredictionErrorTenfold) {
  // Closed loop on the sinusoid with adaptation off: the network learns
  // from random weights, nothing else changes.
  ScenarioConfig s = paper_scenario("sinusoidal");
  s.controller.pretrain = false;
  s.controller.nn_learning_rate.setZero();
  ScenarioRun<double> run(s, "adaptive-nn");
  auto& c = dynamic_cast<AdaptiveNnController<double>&>(run.controller());
  double first = 0, last = 0;
  const int window = 100, periods = 2000;  // 20 s
  for (int k = 0; k < periods; ++k) {
    run.simulation().step();
    const double e = c.source().last_prediction_error();
    if (k >= 1 && k <= window) first += e / window;
    if (k >= periods - window) last += e / window;
  }
  std::printf("one-step prediction error (normalised): first second %.4f, last second %.5f, ratio %.1f\n", first,
              last, first / last);
  EXPECT_GT(first / last, 10.0);
}

TEST(DirectModel, IdentificationLearnsTheCommandSensitivity) {
  ScenarioConfig s = paper_scenario("linear");
  IdentificationReport r;
  DirectModel<double> m = make_direct_model<double>(s, &r);
  std::printf("identification: %ld samples, mse %.3g -> %.3g\n", r.samples, r.mse_initial, r.mse_final);
  EXPECT_EQ(r.samples, 12000);
  EXPECT_LT(r.mse_final, r.mse_initial / 50);
  // The learned Jacobian against the plant's own, straight at 0.5 m/s.
  const Vec2<double> nu(0.5, 0.0);
  PlantState<double> st;
  st << 0, 0, 0, nu[0], nu[1];
  m.reset();
  m.record_command(nu, st);
  PlantState<double> next = st;
  next[0] = 0.005;
  m.observe(next, 0.01);
  const Mat32<double> G = m.sensitivity(0.01), Gt = true_sensitivity(s, nu);
  std::printf("dx/dv_c learned %.4f true %.4f, dth/dw_c learned %.4f true %.4f (x T)\n", G(0, 0) / 0.01,
              Gt(0, 0) / 0.01, G(2, 1) / 0.01, Gt(2, 1) / 0.01);
  EXPECT_GT(G(0, 0), 0.0);
  EXPECT_GT(G(2, 1), 0.0);
  // README: "about 0.15× the plant's local one-period response" (measured
  // 0.152 and 0.145). The data confound it: at steady turning the Coriolis
  // term m_c d ω² leaves a standing v_c − v with no acceleration, which a
  // 10-unit network (and a linear least-squares fit of the same data:
  // 0.049, 0.077) attributes partly to v. Held to the README's figure ±10 %;
  // that the identification itself recovers a known sensitivity is
  // IdentifiedSensitivityOfAKnownPlantIsWithinTenPercent.
  EXPECT_NEAR(G(0, 0) / Gt(0, 0), 0.15, 0.015);
  EXPECT_NEAR(G(2, 1) / Gt(2, 1), 0.15, 0.015);
  EXPECT_LT(std::abs(G(2, 0)), 0.5 * G(2, 1));  // cross terms small
  EXPECT_LT(std::abs(G(0, 1)), 0.5 * G(0, 0));
}

// sensitivity() is the derivative of the model's own prediction in the
// commands, through the input scaling (1/v_s, 1/ω_s) and the output
// scaling (v_s T, v_s ω_s T²/2, ω_s T): non-default scales and periods, and
// weights large enough that the network is far from linear.
TEST(DirectModel, SensitivityIsTheDerivativeOfItsOwnPrediction) {
  DirectModelParams<double> p;
  p.warmup_periods = 0;
  p.online = false;
  p.speed_scale = 2.0;
  p.turn_scale = 3.0;
  p.init_scale = 1.5;
  test::Rng rng(8);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    p.seed = std::uint64_t(trial + 1);
    DirectModel<double> m(p);
    const double dt = trial % 2 ? 0.01 : 0.025;
    const Vec2<double> cmd(rng.uniform(-2, 2), rng.uniform(-3, 3));
    PlantState<double> st;
    st << rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-3, 3);
    m.record_command(cmd, st);
    PlantState<double> next = st;
    next.head<3>() = integrate_arc(Vec3<double>(st.head<3>()), cmd, dt);
    ASSERT_EQ(m.evaluate(next, dt), Status::ok);
    const Mat32<double> G = m.sensitivity(dt);
    Mat32<double> fd;
    for (int j = 0; j < 2; ++j) {
      const double h = 1e-6 * (j == 0 ? p.speed_scale : p.turn_scale);
      Vec2<double> a = cmd, b = cmd;
      a[j] += h;
      b[j] -= h;
      fd.col(j) = (m.predict(a, st.tail<2>(), dt) - m.predict(b, st.tail<2>(), dt)) / (2 * h);
    }
    for (int i = 0; i < 3; ++i) {
      // Each row relative to its own output scale: rows differ by a factor T.
      const double scale = m.output_scale(dt)[i] / std::min(p.speed_scale, p.turn_scale);
      for (int j = 0; j < 2; ++j) worst = std::max(worst, std::abs(G(i, j) - fd(i, j)) / scale);
    }
  }
  std::printf("direct model sensitivity vs finite differences of predict(): worst %.2e (per output scale)\n", worst);
  EXPECT_LT(worst, 1e-8);
}

// Identification recovers a sensitivity known in closed form: the plant
// tracks velocity perfectly, so one period is the arc of the command and
// T_e ∂Δq/∂[v_c, ω_c] is arc_sensitivity. A fresh command every period
// makes the measured velocity (the previous command) independent of the
// current one, so the data determine which input moves the robot. The
// training is identify()'s: 12 000 samples, 30 shuffled SGD epochs.
TEST(DirectModel, IdentifiedSensitivityOfAKnownPlantIsWithinTenPercent) {
  const double T = 0.01;
  DirectModelParams<double> p;
  DirectModel<double> m(p);
  detail::SplitMix64 rng{11};
  std::vector<IdentificationSample<double>> data;
  Vec3<double> pose = Vec3<double>::Zero();
  Vec2<double> velocity = Vec2<double>::Zero();
  for (int k = 0; k < 12000; ++k) {
    const Vec2<double> cmd(0.8 * p.speed_scale * rng.symmetric(), 0.8 * p.turn_scale * rng.symmetric());
    IdentificationSample<double> d;
    d.input << cmd[0] / p.speed_scale, cmd[1] / p.turn_scale, velocity[0] / p.speed_scale, velocity[1] / p.turn_scale;
    const Vec3<double> next = integrate_arc(pose, cmd, T);
    d.target = m.normalised_increment(pose, next, T);
    data.push_back(d);
    pose = next;
    velocity = cmd;
  }
  DirectModel<double>::Net net = m.net();
  for (int epoch = 0; epoch < 30; ++epoch) {
    for (std::size_t i = data.size(); i > 1; --i) std::swap(data[i - 1], data[std::size_t(rng.next() % i)]);
    for (const auto& d : data) {
      net.forward(d.input);
      net.train(d.target, 0.02);
    }
  }
  m.set_initial_weights(net);
  double worst = 0;
  for (const Vec2<double>& nu : {Vec2<double>(0.5, 0.0), Vec2<double>(0.3, 1.0), Vec2<double>(-0.6, -1.5),
                                Vec2<double>(1.0, 2.0)}) {
    PlantState<double> st;
    st << 0.3, -0.2, 0.4, nu[0], nu[1];
    m.reset();
    m.record_command(nu, st);
    PlantState<double> next = st;
    next.head<3>() = integrate_arc(Vec3<double>(st.head<3>()), nu, T);
    m.observe(next, T);
    const Mat32<double> G = m.sensitivity(T), Gt = arc_sensitivity(nu, T);
    std::printf("known plant at v %.1f w %.1f: dx/dv_c %.4f (true %.4f), dy/dw_c %.3g (%.3g), dth/dw_c %.4f (%.4f) x T\n",
                nu[0], nu[1], G(0, 0) / T, Gt(0, 0) / T, G(1, 1) / T, Gt(1, 1) / T, G(2, 1) / T, Gt(2, 1) / T);
    // The entries the tuner uses: Δx in v_c, Δθ in ω_c (both T), Δy in ω_c (v T²/2).
    worst = std::max({worst, std::abs(G(0, 0) / Gt(0, 0) - 1), std::abs(G(2, 1) / Gt(2, 1) - 1)});
    EXPECT_NEAR(G(0, 0) / Gt(0, 0), 1.0, 0.10) << nu.transpose();
    EXPECT_NEAR(G(2, 1) / Gt(2, 1), 1.0, 0.10) << nu.transpose();
    // The rest within 10 % of the larger entry of its column.
    EXPECT_NEAR(G(1, 0), Gt(1, 0), 0.10 * Gt(0, 0)) << nu.transpose();
    EXPECT_NEAR(G(2, 0), Gt(2, 0), 0.10 * Gt(0, 0)) << nu.transpose();
    EXPECT_NEAR(G(0, 1), Gt(0, 1), 0.10 * Gt(2, 1)) << nu.transpose();
    EXPECT_NEAR(G(1, 1), Gt(1, 1), 0.10 * Gt(2, 1)) << nu.transpose();
  }
  std::printf("known plant: worst relative error of the main entries %.3f\n", worst);
}

// A model's weights and parameters as text: equal texts, equal models.
std::string signature(const DirectModel<double>& m) {
  std::ostringstream o;
  o.precision(17);
  const DirectModelParams<double>& p = m.params();
  o << m.net().V() << '\n'
    << m.net().W() << '\n'
    << p.seed << ' ' << p.init_scale << ' ' << p.training.learning_rate << ' ' << p.training.momentum << ' '
    << p.training.weight_decay << ' ' << p.training.gradient_clip << ' ' << p.speed_scale << ' ' << p.turn_scale
    << ' ' << p.online << ' ' << p.warmup_periods << ' ' << p.dead_zone.transpose();
  return o.str();
}

// A short pre-training (1 s of excitation, 2 epochs), for the cache tests.
ScenarioConfig quick_pretraining() {
  ScenarioConfig s = paper_scenario("circular");
  s.controller.excitation.duration = 1.0;
  s.controller.excitation.epochs = 2;
  return s;
}

// The kept models are keyed on everything the training reads: a scenario
// that differs from one already kept in any one of those inputs gets the
// model its own training gives, not the kept one. A key missing a field
// fails here for that field (each change is checked to change the model).
TEST(PretrainedModels, AChangeOfAnyTrainingInputIsANewModel) {
  using Change = std::function<void(ScenarioConfig&)>;
  const std::vector<std::pair<const char*, Change>> changes = {
      {"direct_model.seed", [](ScenarioConfig& s) { s.controller.direct_model.seed = 5; }},
      {"direct_model.init_scale", [](ScenarioConfig& s) { s.controller.direct_model.init_scale = 0.7; }},
      {"direct_model.learning_rate", [](ScenarioConfig& s) { s.controller.direct_model.training.learning_rate = 0.2; }},
      {"direct_model.momentum", [](ScenarioConfig& s) { s.controller.direct_model.training.momentum = 0.5; }},
      {"direct_model.weight_decay", [](ScenarioConfig& s) { s.controller.direct_model.training.weight_decay = 1e-3; }},
      {"direct_model.gradient_clip", [](ScenarioConfig& s) { s.controller.direct_model.training.gradient_clip = 0.1; }},
      {"direct_model.speed_scale", [](ScenarioConfig& s) { s.controller.direct_model.speed_scale = 1.2; }},
      {"direct_model.turn_scale", [](ScenarioConfig& s) { s.controller.direct_model.turn_scale = 3.0; }},
      {"direct_model.online", [](ScenarioConfig& s) { s.controller.direct_model.online = false; }},
      {"direct_model.warmup_periods", [](ScenarioConfig& s) { s.controller.direct_model.warmup_periods = 7; }},
      {"direct_model.dead_zone", [](ScenarioConfig& s) { s.controller.direct_model.dead_zone[1] = 0.01; }},
      {"plant.robot.chassis_mass", [](ScenarioConfig& s) { s.plant.robot.chassis_mass *= 1.3; }},
      {"plant.robot.chassis_inertia", [](ScenarioConfig& s) { s.plant.robot.chassis_inertia *= 1.3; }},
      {"plant.robot.wheel_mass", [](ScenarioConfig& s) { s.plant.robot.wheel_mass *= 1.3; }},
      {"plant.robot.wheel_spin_inertia", [](ScenarioConfig& s) { s.plant.robot.wheel_spin_inertia *= 0.7; }},
      {"plant.robot.wheel_diameter_inertia", [](ScenarioConfig& s) { s.plant.robot.wheel_diameter_inertia *= 1.3; }},
      {"plant.robot.wheel_radius", [](ScenarioConfig& s) { s.plant.robot.wheel_radius *= 1.1; }},
      {"plant.robot.half_track", [](ScenarioConfig& s) { s.plant.robot.half_track *= 1.1; }},
      {"plant.robot.com_offset", [](ScenarioConfig& s) { s.plant.robot.com_offset += 0.05; }},
      {"plant.friction.viscous", [](ScenarioConfig& s) { s.plant.friction.viscous += 0.2; }},
      {"plant.disturbance.bias", [](ScenarioConfig& s) { s.plant.disturbance.bias[0] += 0.3; }},
      // The terms that act only together: each change on top of the one before (+).
      {"plant.disturbance.amplitude", [](ScenarioConfig& s) {
         s.plant.disturbance.amplitude[1] = 0.3;
         s.plant.disturbance.frequency = 1.0;
       }},
      {"+plant.disturbance.frequency", [](ScenarioConfig& s) { s.plant.disturbance.frequency = 2.0; }},
      {"+plant.disturbance.amplitude", [](ScenarioConfig& s) { s.plant.disturbance.amplitude[1] = 0.5; }},
      {"+plant.disturbance.phase", [](ScenarioConfig& s) { s.plant.disturbance.phase[1] = 1.0; }},
      {"plant.disturbance.noise", [](ScenarioConfig& s) { s.plant.disturbance.noise[0] = 0.2; }},
      {"+plant.disturbance.noise_seed", [](ScenarioConfig& s) { s.plant.disturbance.noise_seed += 1; }},
      {"plant.disturbance.step", [](ScenarioConfig& s) {
         s.plant.disturbance.step_time = 0.3;
         s.plant.disturbance.step_duration = 0.2;
         s.plant.disturbance.step_torque << 1.0, -1.0;
       }},
      {"+plant.disturbance.step_time", [](ScenarioConfig& s) { s.plant.disturbance.step_time = 0.4; }},
      {"+plant.disturbance.step_duration", [](ScenarioConfig& s) { s.plant.disturbance.step_duration = 0.3; }},
      {"+plant.disturbance.step_torque", [](ScenarioConfig& s) { s.plant.disturbance.step_torque[0] = 0.5; }},
      {"plant.actuator.time_constant", [](ScenarioConfig& s) { s.plant.actuator.time_constant = 0.02; }},
      {"plant.actuator.stall_torque", [](ScenarioConfig& s) {
         s.plant.actuator.stall_torque = 3;
         s.plant.actuator.no_load_speed = 15;
       }},
      {"+plant.actuator.stall_torque", [](ScenarioConfig& s) { s.plant.actuator.stall_torque = 4; }},
      {"+plant.actuator.no_load_speed", [](ScenarioConfig& s) { s.plant.actuator.no_load_speed = 12; }},
      {"wheel_pd.kp", [](ScenarioConfig& s) { s.controller.backstepping.wheel_pd.kp[0] *= 0.5; }},
      {"wheel_pd.kd", [](ScenarioConfig& s) { s.controller.backstepping.wheel_pd.kd[1] += 0.5; }},
      {"wheel_pd.derivative_filter", [](ScenarioConfig& s) {
         s.controller.backstepping.wheel_pd.derivative_filter = 0.05;
       }},
      {"wheel_pd.torque_max", [](ScenarioConfig& s) { s.controller.backstepping.wheel_pd.torque_max = 0.5; }},
      {"+wheel_pd.curvature_keeping", [](ScenarioConfig& s) {
         s.controller.backstepping.wheel_pd.curvature_keeping = !s.controller.backstepping.wheel_pd.curvature_keeping;
       }},
      {"robot.wheel_radius", [](ScenarioConfig& s) { s.robot.wheel_radius *= 1.1; }},
      {"robot.half_track", [](ScenarioConfig& s) { s.robot.half_track *= 1.1; }},
      {"control_period", [](ScenarioConfig& s) { s.control_period = 0.02; }},
      {"substeps", [](ScenarioConfig& s) { s.substeps = 3; }},
      {"excitation.duration", [](ScenarioConfig& s) { s.controller.excitation.duration = 1.5; }},
      {"excitation.speed_amplitude", [](ScenarioConfig& s) { s.controller.excitation.speed_amplitude = 0.5; }},
      {"excitation.turn_amplitude", [](ScenarioConfig& s) { s.controller.excitation.turn_amplitude = 0.5; }},
      {"excitation.hold_min", [](ScenarioConfig& s) { s.controller.excitation.hold_min = 0.2; }},
      {"excitation.hold_max", [](ScenarioConfig& s) { s.controller.excitation.hold_max = 0.3; }},
      {"excitation.seed", [](ScenarioConfig& s) { s.controller.excitation.seed += 1; }},
      {"excitation.epochs", [](ScenarioConfig& s) { s.controller.excitation.epochs = 3; }},
      {"excitation.learning_rate", [](ScenarioConfig& s) { s.controller.excitation.learning_rate = 0.05; }},
  };
  const ScenarioConfig base = quick_pretraining();
  const std::string base_model = signature(make_direct_model<double>(base));  // kept now
  ScenarioConfig previous = base;
  std::string previous_model = base_model;
  for (const auto& [name, change] : changes) {
    const bool on_previous = name[0] == '+';
    ScenarioConfig s = on_previous ? previous : base;
    change(s);
    const std::string trained = signature(train_direct_model<double>(s));
    ASSERT_NE(trained, on_previous ? previous_model : base_model)
        << name << " does not change the trained model: the check proves nothing";
    EXPECT_EQ(signature(make_direct_model<double>(s)), trained) << name << " is missing from pretraining_key()";
    previous = s;
    previous_model = trained;
  }
}

TEST(PretrainedModels, OneTrainingAKeyAndTheReportKept) {
  ScenarioConfig s = quick_pretraining();
  s.controller.excitation.seed = 1234;  // a key no other test keeps
  const long before = pretrained_models<double>().trainings();
  IdentificationReport fresh, first, second;
  const DirectModel<double> trained = train_direct_model<double>(s, &fresh);
  const DirectModel<double> a = make_direct_model<double>(s, &first);
  const DirectModel<double> b = make_direct_model<double>(s, &second);
  EXPECT_EQ(pretrained_models<double>().trainings() - before, 1);
  EXPECT_EQ(signature(a), signature(trained));
  EXPECT_EQ(signature(b), signature(trained));
  for (const IdentificationReport* r : {&first, &second}) {
    EXPECT_EQ(r->samples, fresh.samples);
    EXPECT_EQ(r->epochs, fresh.epochs);
    EXPECT_EQ(r->mse_initial, fresh.mse_initial);
    EXPECT_EQ(r->mse_final, fresh.mse_final);
  }
  EXPECT_GT(first.samples, 0);
  // Float has a cache of its own: its training is float arithmetic.
  const long float_before = pretrained_models<float>().trainings();
  (void)make_direct_model<float>(s);
  EXPECT_EQ(pretrained_models<float>().trainings() - float_before, 1);
  EXPECT_EQ(pretrained_models<double>().trainings() - before, 1);
  // No pre-training, nothing kept: the given weights and the random ones are made each time.
  s.controller.pretrain = false;
  (void)make_direct_model<double>(s);
  EXPECT_EQ(pretrained_models<double>().trainings() - before, 1);
}

TEST(PretrainedModels, TheLeastRecentlyUsedIsDroppedFirst) {
  PretrainedModelCache<double> cache(2);
  int trained = 0;
  const auto train = [&trained] {
    ++trained;
    return PretrainedModel<double>{DirectModel<double>{}, IdentificationReport{}};
  };
  const auto a = cache.get("a", train);
  cache.get("b", train);
  EXPECT_EQ(cache.get("a", train), a);  // kept; now the most recent
  cache.get("c", train);                // drops b
  EXPECT_EQ(trained, 3);
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_EQ(cache.get("a", train), a);
  cache.get("b", train);
  EXPECT_EQ(trained, 4);
  EXPECT_EQ(cache.trainings(), 4);
  cache.clear();
  EXPECT_EQ(cache.size(), 0u);
  EXPECT_NE(cache.get("a", train), a);  // trained again; the old entry still valid for its holder
  EXPECT_EQ(a->report.samples, 0);
}

TEST(DirectModel, NoAdaptationDuringWarmUpAndFaultsKeepTheWeights) {
  DirectModelParams<double> p;
  p.warmup_periods = 5;
  DirectModel<double> m(p);
  PlantState<double> st;
  st << 0, 0, 0, 0.5, 0.1;
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(m.sensitivity(0.01), Mat32<double>::Zero()) << k;
    m.record_command(Vec2<double>(0.5, 0.1), st);
    st[0] += 0.005;
    m.observe(st, 0.01);
  }
  EXPECT_NE(m.sensitivity(0.01), Mat32<double>::Zero());
  const auto V = m.net().V();
  const auto W = m.net().W();
  m.record_command(Vec2<double>(0.5, 0.1), st);
  PlantState<double> bad = st;
  bad[1] = NAN;
  EXPECT_TRUE(is_fault(m.observe(bad, 0.01)));
  EXPECT_TRUE(is_fault(m.observe(st, -1.0)));
  EXPECT_EQ(m.net().V(), V);
  EXPECT_EQ(m.net().W(), W);
}

// The adaptive controller splits observe() around its core step; the halves
// must be observe() exactly, and evaluate() alone must not move a weight.
TEST(DirectModel, EvaluateThenLearnIsObserveAndEvaluateAloneKeepsTheWeights) {
  DirectModelParams<double> p;
  p.warmup_periods = 3;
  DirectModel<double> whole(p), halves(p), evaluated(p);
  test::Rng rng(5);
  PlantState<double> st;
  st << 0.2, -0.1, 0.3, 0.5, 0.1;
  for (int k = 0; k < 50; ++k) {
    const Vec2<double> cmd(rng.uniform(-1, 1), rng.uniform(-2, 2));
    for (DirectModel<double>* m : {&whole, &halves, &evaluated}) m->record_command(cmd, st);
    PlantState<double> next = st;
    next.head<3>() = integrate_arc(Vec3<double>(st.head<3>()), cmd, 0.01);
    next.tail<2>() = cmd;
    const auto V = evaluated.net().V();
    const auto W = evaluated.net().W();
    ASSERT_EQ(unsigned(whole.observe(next, 0.01)), unsigned(halves.evaluate(next, 0.01)));
    ASSERT_EQ(unsigned(evaluated.evaluate(next, 0.01)), unsigned(Status::ok));
    // G is read between the halves: it must be what observe() gives.
    ASSERT_EQ(whole.sensitivity(0.01), halves.sensitivity(0.01)) << k;
    halves.learn();
    ASSERT_EQ(whole.net().V(), halves.net().V()) << k;
    ASSERT_EQ(whole.net().W(), halves.net().W()) << k;
    ASSERT_EQ(whole.trained_periods(), halves.trained_periods());
    EXPECT_EQ(evaluated.net().V(), V);  // never learns
    EXPECT_EQ(evaluated.net().W(), W);
    EXPECT_EQ(evaluated.trained_periods(), 0);
    st = next;
  }
  EXPECT_EQ(whole.trained_periods(), 50);
  EXPECT_NE(whole.sensitivity(0.01), Mat32<double>::Zero());
  // A second learn() without a new evaluate() does nothing.
  const auto V = halves.net().V();
  halves.learn();
  EXPECT_EQ(halves.net().V(), V);
}

}  // namespace
}  // namespace backstep
