// backstep._core: the C++ core for Python. The package `backstep`
// (bindings/python/backstep/__init__.py) re-exports everything here and adds
// simulate(), the figures and the comparison report on top.
#include "common.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "backstep._core: real-time back-stepping control of a differential-drive robot (C++ core, double "
      "precision). Import `backstep`, which re-exports these names.";
  backstep::python::bind_model(m);
  backstep::python::bind_control(m);
  backstep::python::bind_extras(m);
  backstep::python::bind_scenario(m);
  backstep::python::bind_run_float(m);
  backstep::python::bind_peers(m);
  backstep::python::bind_recorded_run(m);
  backstep::python::bind_batch(m);
#ifdef BACKSTEP_VERSION
  m.attr("__version__") = BACKSTEP_VERSION;
#endif
}
