#include "preop/vtk_files.h"

#include <vtkCell.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkCellData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace brainshift {
namespace {

vtkNew<vtkPoints> to_points(const Positions& p) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(p.rows());
  for (Eigen::Index i = 0; i < p.rows(); ++i) points->SetPoint(i, p(i, 0), p(i, 1), p(i, 2));
  return points;
}

void add_arrays(vtkDataSetAttributes* attributes, const NamedArrays& arrays, vtkIdType count, const std::string& path) {
  for (const auto& [name, values] : arrays) {
    if (static_cast<vtkIdType>(values.size()) != count) {
      throw std::runtime_error("cannot write '" + path + "': array '" + name + "' has " +
                               std::to_string(values.size()) + " values for " + std::to_string(count) + " items");
    }
    vtkNew<vtkDoubleArray> a;
    a->SetName(name.c_str());
    a->SetNumberOfValues(count);
    for (vtkIdType i = 0; i < count; ++i) a->SetValue(i, values[static_cast<std::size_t>(i)]);
    attributes->AddArray(a);
  }
}

void tag_frame(vtkDataObject* data) {
  vtkNew<vtkStringArray> frame;
  frame->SetName("frame");
  frame->InsertNextValue("RAS");
  data->GetFieldData()->AddArray(frame);
}

template <typename Writer>
void write(Writer* writer, const std::string& path) {
  writer->SetFileName(path.c_str());
  writer->SetDataModeToBinary();
  writer->SetCompressorTypeToNone();  // writing speed counts on the intraop path
  if (writer->Write() != 1) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace

void write_vtu(const std::string& path, const TetMesh& mesh, const Positions& positions,
               const NamedArrays& cell_arrays, const NamedArrays& point_arrays) {
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(to_points(positions));
  grid->Allocate(mesh.tet_count());
  for (int t = 0; t < mesh.tet_count(); ++t) {
    const vtkIdType ids[4] = {mesh.tets(t, 0), mesh.tets(t, 1), mesh.tets(t, 2), mesh.tets(t, 3)};
    grid->InsertNextCell(VTK_TETRA, 4, ids);
  }
  add_arrays(grid->GetCellData(), cell_arrays, mesh.tet_count(), path);
  add_arrays(grid->GetPointData(), point_arrays, positions.rows(), path);
  tag_frame(grid);
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetInputData(grid);
  write(writer.Get(), path);
}

Positions read_vtu_positions(const std::string& path, const TetMesh& mesh) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error("no mesh file '" + path + "'");
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (reader->GetErrorCode() != 0 || grid == nullptr || grid->GetNumberOfPoints() == 0) {
    throw std::runtime_error("mesh file '" + path + "' cannot be read as a VTK unstructured grid");
  }
  if (grid->GetNumberOfPoints() != mesh.node_count() || grid->GetNumberOfCells() != mesh.tet_count()) {
    throw std::runtime_error("mesh file '" + path + "' has " + std::to_string(grid->GetNumberOfPoints()) +
                             " points and " + std::to_string(grid->GetNumberOfCells()) + " cells, not the model's " +
                             std::to_string(mesh.node_count()) + " nodes and " + std::to_string(mesh.tet_count()) +
                             " tets");
  }
  for (int t = 0; t < mesh.tet_count(); ++t) {
    vtkCell* cell = grid->GetCell(t);
    bool same = cell->GetCellType() == VTK_TETRA;
    for (int c = 0; c < 4 && same; ++c) same = cell->GetPointId(c) == mesh.tets(t, c);
    if (!same) {
      throw std::runtime_error("mesh file '" + path + "': cell " + std::to_string(t) + " is not the model's tet");
    }
  }
  Positions x(mesh.node_count(), 3);
  for (int n = 0; n < mesh.node_count(); ++n) {
    double p[3];
    grid->GetPoint(n, p);
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(p[c])) {
        throw std::runtime_error("mesh file '" + path + "': point " + std::to_string(n) + " is not finite");
      }
      x(n, c) = p[c];
    }
  }
  return x;
}

void write_vtp_surface(const std::string& path, const Positions& vertices_mm, const Triangles& triangles,
                       const NamedArrays& point_arrays) {
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(to_points(vertices_mm));
  vtkNew<vtkCellArray> cells;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const vtkIdType ids[3] = {triangles(f, 0), triangles(f, 1), triangles(f, 2)};
    cells->InsertNextCell(3, ids);
  }
  poly->SetPolys(cells);
  add_arrays(poly->GetPointData(), point_arrays, vertices_mm.rows(), path);
  tag_frame(poly);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetInputData(poly);
  write(writer.Get(), path);
}

void write_vtp_lines(const std::string& path, const Positions& points_mm, const Edges& edges,
                     const NamedArrays& point_arrays) {
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(to_points(points_mm));
  vtkNew<vtkCellArray> cells;
  for (Eigen::Index e = 0; e < edges.rows(); ++e) {
    const vtkIdType ids[2] = {edges(e, 0), edges(e, 1)};
    cells->InsertNextCell(2, ids);
  }
  poly->SetLines(cells);
  add_arrays(poly->GetPointData(), point_arrays, points_mm.rows(), path);
  tag_frame(poly);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetInputData(poly);
  write(writer.Get(), path);
}

}  // namespace brainshift
