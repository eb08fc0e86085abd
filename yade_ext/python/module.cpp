// The Python module `_yade_ext` (re-exported by the package `yade_ext`). Each topic binds itself in
// its own file; this file only registers the exceptions and calls them. Bindings are thin: no
// physics here.
#include <pybind11/pybind11.h>

#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/scene.hpp"

namespace py = pybind11;

namespace yade_ext {
void bind_contact(py::module_& m);       // bind_contact.cpp: materials, law kernel probes
void bind_linear(py::module_& m);        // bind_linear.cpp: the linear spring-dashpot material
void bind_core(py::module_& m);          // bind_core.cpp: Scene, engines
void bind_averaging(py::module_& m);     // bind_averaging.cpp: ToroidalAverager, NumPy host
void bind_io(py::module_& m);            // bind_io.cpp: VTK recorder and writers
void bind_periodic_box(py::module_& m);  // bind_periodic_box.cpp: Lees-Edwards box, its engines
}  // namespace yade_ext

PYBIND11_MODULE(_yade_ext, m) {
  m.doc() = "yade_ext: Luding's adhesive hysteretic DEM law, split-bottom engine and averaging";
  py::register_exception<yade_ext::ParameterError>(m, "ParameterError", PyExc_ValueError);
  py::register_exception<yade_ext::SimulationError>(m, "BlowUpError", PyExc_RuntimeError);
  yade_ext::bind_contact(m);
  yade_ext::bind_linear(m);
  yade_ext::bind_core(m);
  yade_ext::bind_averaging(m);
  yade_ext::bind_io(m);
  yade_ext::bind_periodic_box(m);
}
