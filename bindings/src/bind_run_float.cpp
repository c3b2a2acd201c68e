// ScenarioRunFloat: the closed loop in single precision (its own translation
// unit: it instantiates every controller again, for float).
#include "run_handle.hpp"

namespace backstep::python {

void bind_run_float(py::module_& m) { bind_run<float>(m, "ScenarioRunFloat", "float"); }

}  // namespace backstep::python
