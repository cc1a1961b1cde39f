#include "preop/collision_surface.h"

#include "core/procedural_mesh.h"
#include "core/spatial_search.h"

#include <vtkCellArray.h>
#include <vtkCleanPolyData.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkQuadricDecimation.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

vtkSmartPointer<vtkPolyData> to_vtk(const SurfaceMesh& surface) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (Eigen::Index v = 0; v < surface.vertices_mm.rows(); ++v)
    points->InsertNextPoint(surface.vertices_mm(v, 0), surface.vertices_mm(v, 1), surface.vertices_mm(v, 2));
  vtkNew<vtkCellArray> triangles;
  for (Eigen::Index f = 0; f < surface.triangles.rows(); ++f) {
    const vtkIdType ids[3] = {surface.triangles(f, 0), surface.triangles(f, 1), surface.triangles(f, 2)};
    triangles->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(triangles);
  return poly;
}

SurfaceMesh from_vtk(vtkPolyData* poly) {
  SurfaceMesh surface;
  surface.vertices_mm.resize(poly->GetNumberOfPoints(), 3);
  for (vtkIdType v = 0; v < poly->GetNumberOfPoints(); ++v) {
    double p[3];
    poly->GetPoint(v, p);
    surface.vertices_mm.row(v) << p[0], p[1], p[2];
  }
  std::vector<std::array<int, 3>> triangles;
  vtkCellArray* polys = poly->GetPolys();
  vtkNew<vtkIdList> ids;
  for (polys->InitTraversal(); polys->GetNextCell(ids);) {
    if (ids->GetNumberOfIds() != 3) continue;
    triangles.push_back({static_cast<int>(ids->GetId(0)), static_cast<int>(ids->GetId(1)),
                         static_cast<int>(ids->GetId(2))});
  }
  surface.triangles.resize(static_cast<Eigen::Index>(triangles.size()), 3);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) surface.triangles(static_cast<Eigen::Index>(f), c) = triangles[f][c];
  return surface;
}

// Signed volume enclosed by a closed triangle mesh (positive when oriented outward).
double enclosed_volume_mm3(const SurfaceMesh& s) {
  double six_volume = 0;
  for (Eigen::Index f = 0; f < s.triangles.rows(); ++f) {
    const Eigen::Vector3d a = s.vertices_mm.row(s.triangles(f, 0)).transpose();
    const Eigen::Vector3d b = s.vertices_mm.row(s.triangles(f, 1)).transpose();
    const Eigen::Vector3d c = s.vertices_mm.row(s.triangles(f, 2)).transpose();
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

}  // namespace

double mean_edge_length_mm(const SurfaceMesh& s) {
  double sum = 0;
  for (Eigen::Index f = 0; f < s.triangles.rows(); ++f)
    for (int e = 0; e < 3; ++e)
      sum += (s.vertices_mm.row(s.triangles(f, e)) - s.vertices_mm.row(s.triangles(f, (e + 1) % 3))).norm();
  return s.triangles.rows() > 0 ? sum / (3.0 * static_cast<double>(s.triangles.rows())) : 0.0;
}

SurfaceMesh make_collision_surface(const TetMesh& mesh, double spacing_mm) {
  const SurfaceMesh boundary = boundary_surface(mesh);
  const double edge_mm = mean_edge_length_mm(boundary);
  // Triangle count scales with 1 / edge^2 at a fixed area.
  const double reduction = std::clamp(1.0 - (edge_mm * edge_mm) / (spacing_mm * spacing_mm), 0.0, 0.95);
  if (reduction <= 0.02) return boundary;

  vtkNew<vtkQuadricDecimation> decimate;
  decimate->SetInputData(to_vtk(boundary));
  decimate->SetTargetReduction(reduction);
  decimate->VolumePreservationOn();
  vtkNew<vtkTriangleFilter> triangulate;
  triangulate->SetInputConnection(decimate->GetOutputPort());
  vtkNew<vtkCleanPolyData> clean;
  clean->SetInputConnection(triangulate->GetOutputPort());
  clean->PointMergingOn();
  clean->SetTolerance(0.0);
  clean->Update();
  SurfaceMesh surface = from_vtk(clean->GetOutput());
  if (surface.triangles.rows() < 4) {
    throw std::runtime_error("decimating the brain surface to " + std::to_string(spacing_mm) +
                             " mm left fewer than 4 triangles");
  }
  if (enclosed_volume_mm3(surface) < 0) surface.triangles.col(1).swap(surface.triangles.col(2));
  // Decimation moves vertices off the FE boundary; a collision vertex outside the mesh
  // is attached by extrapolated weights that amplify contact loads on thin boundary tets
  // (issue 12: weights -0.28 to 1.48). Every vertex goes back onto the FE boundary.
  const TriangleSetIndex fe_boundary(boundary.vertices_mm, boundary.triangles);
  for (Eigen::Index v = 0; v < surface.vertices_mm.rows(); ++v) {
    surface.vertices_mm.row(v) = fe_boundary.closest(surface.vertices_mm.row(v).transpose()).point.transpose();
  }
  surface.validate();
  return surface;
}

}  // namespace brainshift
