#include "yade_ext/io/fields_vts.hpp"

#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkLongLongArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkStructuredGrid.h>
#include <vtkXMLStructuredGridWriter.h>

#include "yade_ext/core/parameter.hpp"
#include "yade_ext/io/vtk_writer.hpp"

namespace yade_ext {

namespace {
std::string array_label(const averaging::FieldArray& a) {
  const std::string unit = a.unit.empty() ? averaging::field_unit(a.name) : a.unit;
  return unit.empty() ? a.name : a.name + " [" + unit + "]";
}

/// Copies a (nr, nz, comps) C-order array into VTK point order (x = r fastest, then z).
vtkSmartPointer<vtkDoubleArray> to_vtk(const std::string& label, const std::vector<double>& data,
                                       std::size_t nr, std::size_t nz, int comps) {
  auto arr = vtkSmartPointer<vtkDoubleArray>::New();
  arr->SetName(label.c_str());
  arr->SetNumberOfComponents(comps);
  arr->SetNumberOfTuples(static_cast<vtkIdType>(nr * nz));
  for (std::size_t m = 0; m < nz; ++m)
    for (std::size_t i = 0; i < nr; ++i)
      for (int c = 0; c < comps; ++c)
        arr->SetComponent(static_cast<vtkIdType>(m * nr + i), c, data[(i * nz + m) * comps + c]);
  return arr;
}
}  // namespace

void write_fields_vts(const std::string& path, const averaging::FieldSet& fields) {
  const std::size_t nr = fields.nr(), nz = fields.nz();
  Violations e("write_fields_vts");
  if (nr < 1 || nz < 1) e.add_message("the grid is empty (r or z has no points)");
  for (const auto& a : fields.arrays)
    if (a.data.size() != nr * nz * a.n_components())
      e.add_message("array '" + a.name + "' has " + std::to_string(a.data.size()) + " values, expected " +
                    std::to_string(nr * nz * a.n_components()));
  e.throw_if_any();

  vtkNew<vtkStructuredGrid> grid;
  grid->SetDimensions(static_cast<int>(nr), 1, static_cast<int>(nz));
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(nr * nz));
  for (std::size_t m = 0; m < nz; ++m)
    for (std::size_t i = 0; i < nr; ++i)
      points->SetPoint(static_cast<vtkIdType>(m * nr + i), fields.r[i], 0.0, fields.z[m]);
  grid->SetPoints(points);

  vtkPointData* pd = grid->GetPointData();
  for (const auto& a : fields.arrays) {
    pd->AddArray(to_vtk(array_label(a), a.data, nr, nz, static_cast<int>(a.n_components())));
  }
  // A velocity vector for glyphs and stream lines, when the components are there.
  const auto *vr = fields.find("v_r"), *vp = fields.find("v_phi"), *vz = fields.find("v_z");
  if (vr && vp && vz && vr->components.empty() && vp->components.empty() && vz->components.empty()) {
    std::vector<double> v(nr * nz * 3);
    for (std::size_t q = 0; q < nr * nz; ++q) {
      v[3 * q] = vr->data[q];
      v[3 * q + 1] = vp->data[q];
      v[3 * q + 2] = vz->data[q];
    }
    auto arr = to_vtk("velocity [m/s]", v, nr, nz, 3);
    pd->AddArray(arr);
    pd->SetActiveVectors(arr->GetName());
  }

  vtkFieldData* fd = grid->GetFieldData();
  for (const auto& kv : fields.metadata) {
    const std::string& key = kv.first;
    if (const auto* s = std::get_if<std::string>(&kv.second)) {
      vtkNew<vtkStringArray> a;
      a->SetName(key.c_str());
      a->InsertNextValue(*s);
      fd->AddArray(a);
    } else if (const auto* d = std::get_if<double>(&kv.second)) {
      vtkNew<vtkDoubleArray> a;
      a->SetName(key.c_str());
      a->InsertNextValue(*d);
      fd->AddArray(a);
    } else {
      const long long v = std::holds_alternative<long>(kv.second)
                              ? std::get<long>(kv.second)
                              : static_cast<long long>(std::get<bool>(kv.second));
      vtkNew<vtkLongLongArray> a;
      a->SetName(key.c_str());
      a->InsertNextValue(v);
      fd->AddArray(a);
    }
  }

  // Atomic (temporary name beside the target, then rename), appended binary: the shared plumbing
  // of the VTK export.
  vtkNew<vtkXMLStructuredGridWriter> writer;
  writer->SetInputData(grid);
  vtk_io::write_atomically(writer, path, vtk_io::WriteOptions{});
}

}  // namespace yade_ext
