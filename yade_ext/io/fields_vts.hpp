// fields.vts: the time-averaged coarse-grained fields as a VTK structured grid for ParaView.
//
// The grid is the (r, z) half-plane at φ = 0, with points (x, y, z) = (r, 0, z) and dimensions
// (nr, 1, nz); at φ = 0 the cylindrical basis (e_r, e_φ, e_z) coincides with (e_x, e_y, e_z), so
// vectors and tensors stored in (r, φ, z) components are displayed correctly. Point-data arrays are
// named with their unit, e.g. "p [Pa]", "sigma [Pa]" (9 components, row-major), "velocity [m/s]"
// (v_r, v_φ, v_z); metadata go to the field data. Appended binary, written atomically by
// vtk_io::write_atomically (temporary file in the same directory, then rename).
#pragma once
#include <string>

#include "yade_ext/averaging/fields.hpp"

namespace yade_ext {

/// Writes `fields` to `path` (ParameterError if an array does not match the grid; vtk_io::WriteError
/// if the file cannot be written).
void write_fields_vts(const std::string& path, const averaging::FieldSet& fields);

}  // namespace yade_ext
