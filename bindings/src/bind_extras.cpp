// The two-layer sigmoid network of the "adaptive-nn" controller (SigmoidNet,
// at the sizes its DirectModel uses) and the direct model's parameters.
#include <string>

#include "common.hpp"

#include "backstep/direct_model.hpp"
#include "backstep/sigmoid_net.hpp"
#include "backstep/sigmoid_net_text.hpp"

namespace backstep::python {

namespace {

using S = double;

void bind_sigmoid_net(py::module_& m) {
  using O = TrainOptions<S>;
  const O d{};
  py::class_<O>(m, "TrainOptions", "SGD settings of a SigmoidNet.")
      .def(py::init([](S learning_rate, S momentum, S weight_decay, S gradient_clip) {
             O o{learning_rate, momentum, weight_decay, gradient_clip};
             check(o.validate());
             return o;
           }),
           py::arg("learning_rate") = d.learning_rate, py::arg("momentum") = d.momentum,
           py::arg("weight_decay") = d.weight_decay, py::arg("gradient_clip") = d.gradient_clip)
      .def_readwrite("learning_rate", &O::learning_rate, "eta > 0, the SGD step")
      .def_readwrite("momentum", &O::momentum, "beta in [0, 1)")
      .def_readwrite("weight_decay", &O::weight_decay, "lambda >= 0, L2 on the weights (not the biases)")
      .def_readwrite("gradient_clip", &O::gradient_clip, "max gradient norm; 0 = off")
      .def("validate", [](const O& o) { check(o.validate()); }, kValidateDoc);

  // The network the adaptive-nn controller's direct model uses.
  using N = typename DirectModel<S>::Net;
  py::class_<N> net(m, "SigmoidNet",
                    "Two-layer sigmoid network z = sigma(V [1, x]), y = W [1, z] (linear output) at the sizes of "
                    "the adaptive-nn direct model; weights as numpy arrays, one SGD step per train().");
  net.attr("inputs") = py::int_(N::kInputs);
  net.attr("hidden_units") = py::int_(N::kHidden);
  net.attr("outputs") = py::int_(N::kOutputs);
  net.def(py::init<const O&>(), py::arg_v("options", O{}, "TrainOptions()"))
      .def("initialize", &N::initialize, py::arg("seed"), py::arg("scale") = 0.0,
           "Deterministic uniform weights in [-scale, scale) (0: Xavier-like 1/sqrt(fan_in)).")
      .def_property("V", &N::V, &N::set_V, "hidden layer, hidden x (inputs + 1), bias first")
      .def_property("W", &N::W, &N::set_W, "output layer, outputs x (hidden + 1), bias first")
      .def_property("train_options", &N::train_options, &N::set_train_options, "the TrainOptions in use (validated when set)")
      .def("forward", &N::forward, py::arg("x"), "One forward pass; returns the Status (read `output` after).")
      .def_property_readonly("output", &N::output, "y of the last forward()")
      .def_property_readonly(
          "hidden", [](const N& n) { return typename N::HiddenVector(n.hidden()); }, "sigma of the last forward()")
      .def_property_readonly("has_forward", &N::has_forward, "True when the activations belong to the current weights (a forward() since the last change)")
      .def(
          "jacobian",
          [](const N& n) {
            typename N::Jacobian J;
            const Status s = n.jacobian(J);
            return py::make_tuple(J, s);
          },
          "dy/dx at the last forward pass: (outputs x inputs array, Status).")
      .def("loss", &N::loss, py::arg("target"), "Weighted squared error of the last output.")
      .def(
          "train", [](N& n, const typename N::Output& target) { return n.train(target); }, py::arg("target"),
          "One SGD step at the last forward pass's activations; returns the Status.")
      .def(
          "train", [](N& n, const typename N::Output& target, S learning_rate) { return n.train(target, learning_rate); },
          py::arg("target"), py::arg("learning_rate"))
      .def_property_readonly("last_step_clipped", &N::last_step_clipped, "True if the last training step's gradient was clipped")
      .def(
          "to_text", [](const N& n) { return to_text(n); }, "The weights in the text format `backstep identify` writes.")
      .def(
          "from_text",
          [](N& n, const std::string& text) {
            std::string error;
            if (!from_text(n, text, &error)) throw py::value_error("SigmoidNet.from_text: " + error);
          },
          py::arg("text"), "Load weights written by to_text(); raises ValueError and keeps the net on a problem.");

  using P = DirectModelParams<S>;
  py::class_<P>(m, "DirectModelParams", "The direct-model network of adaptive-nn (controller.direct_model).")
      .def(py::init<>())
      .def_readwrite("seed", &P::seed, "of the weight initialisation")
      .def_readwrite("init_scale", &P::init_scale, "uniform +-scale; 0 = Xavier-like 1/sqrt(fan_in)")
      .def_readwrite("training", &P::training, "TrainOptions of the online SGD")
      .def_readwrite("speed_scale", &P::speed_scale, "v_s [m/s]")
      .def_readwrite("turn_scale", &P::turn_scale, "omega_s [rad/s]")
      .def_readwrite("online", &P::online, "train every period (off: a frozen, pre-trained model)")
      .def_readwrite("warmup_periods", &P::warmup_periods, "periods before its Jacobian is used (the tuner holds the gains until then)")
      .def_readwrite("dead_zone", &P::dead_zone, "[dx m, dy m, dtheta rad] dead zone of online learning on the prediction error (0: off)")
      .def("validate", [](const P& p) { check(p.validate()); }, kValidateDoc);
}

}  // namespace

void bind_extras(py::module_& m) {
  bind_sigmoid_net(m);
}

}  // namespace backstep::python
