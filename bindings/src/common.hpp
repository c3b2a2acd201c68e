// The `backstep._core` extension: shared helpers of the binding sources.
//
// The bindings translate and present: every number they return is computed
// by the core (include/backstep/) or the configuration library
// (src/backstep_io/). Nothing here does control mathematics.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <Eigen/Core>

#include <initializer_list>
#include <string>
#include <utility>

#include "backstep/types.hpp"

#if defined(PYBIND11_VERSION_MAJOR) && PYBIND11_VERSION_MAJOR >= 3
#include <pybind11/native_enum.h>
#define BACKSTEP_NATIVE_ENUM 1
#else
#define BACKSTEP_NATIVE_ENUM 0
#endif

namespace backstep::python {

namespace py = pybind11;

/// The docstring of every parameter struct's validate().
inline constexpr const char* kValidateDoc =
    "Raise ValueError (naming the key, the value and what was expected) if a parameter is out of range.";

/// A C++ enum as a Python enum: a real `enum.Enum` / `enum.IntFlag` with
/// pybind11 >= 3, a pybind11 enum (arithmetic for flags) before that.
template <class E>
void bind_enum(py::handle scope, const char* name, bool flags, const char* doc,
               std::initializer_list<std::pair<const char*, E>> values) {
#if BACKSTEP_NATIVE_ENUM
  py::native_enum<E> e(scope, name, flags ? "enum.IntFlag" : "enum.Enum", doc);
  for (const auto& v : values) e.value(v.first, v.second);
  e.finalize();
#else
  auto e = flags ? py::enum_<E>(scope, name, py::arithmetic(), doc) : py::enum_<E>(scope, name, doc);
  for (const auto& v : values) e.value(v.first, v.second);
#endif
}

/// Raise ValueError with the core's message when a parameter set is invalid.
inline void check(const ParamError& e) {
  if (!e.ok()) throw InvalidParameter(e);
}

/// A number as __repr__ and default-argument texts show it ("%.6g").
std::string repr_number(double v);

/// "[a, b]": the text a default vector argument shows in signatures and stubs
/// (kept alive for the module's lifetime, as py::arg_v needs).
const char* describe_vector(const Vec2<double>& v);

void bind_model(py::module_& m);     // Status, geometry, kinematics, robot, dynamics, plant
void bind_control(py::module_& m);   // trajectories, Kanayama, wheel PD, gain tuner, controllers, metrics
void bind_scenario(py::module_& m);  // ScenarioConfig, loader, ScenarioRun, log layout, errors
void bind_extras(py::module_& m);    // SigmoidNet and other optional parts
void bind_run_float(py::module_& m); // ScenarioRunFloat
void bind_peers(py::module_& m);     // pure pursuit, the NMPC's settings and its wheel loop (after bind_scenario)
void bind_recorded_run(py::module_& m);  // RecordedRun: a log from a loop outside the core
void bind_batch(py::module_& m);     // simulate_batch (src/backstep_batch/)

}  // namespace backstep::python
