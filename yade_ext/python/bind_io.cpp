#include <pybind11/pybind11.h>
namespace py = pybind11;
namespace yade_ext {
void bind_io(py::module_& /*m*/) {}
}  // namespace yade_ext
