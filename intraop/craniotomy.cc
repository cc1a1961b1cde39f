#include "intraop/craniotomy.h"

#include "core/pn_triangle_surface.h"
#include "core/point_decimation.h"
#include "core/spatial_search.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

constexpr double kIcpSpacingMm = 3.0;

// The craniotomy only needs the footprint's place on the surface to within the dura
// margin (mm): ICP stops at 1 um per iteration and 30 iterations per trimming ratio
// (the defaults, 0.01 um and 100, took 0.9 s on colin27 and moved nothing measurable).
IcpOptions craniotomy_icp_options() {
  IcpOptions o;
  o.tolerance_mm = 1e-3;
  o.max_iterations = 30;
  return o;
}

}  // namespace

Craniotomy locate_craniotomy(const Positions& footprint_mm, const SurfaceMesh& surface, double margin_mm) {
  if (footprint_mm.rows() < 3) {
    throw std::invalid_argument("craniotomy: the probe footprint has " + std::to_string(footprint_mm.rows()) +
                                " points; at least 3 are needed");
  }
  if (!(margin_mm >= 0)) throw std::invalid_argument("craniotomy: margin " + std::to_string(margin_mm) + " mm < 0");
  surface.validate();
  if (surface.triangles.rows() == 0) throw std::invalid_argument("craniotomy: the brain surface has no triangle");
  Craniotomy c;
  // One index serves the elevation, the ICP and the contacts below.
  const TriangleSetIndex triangles(surface.vertices_mm, surface.triangles);
  const Positions outward_normals = vertex_normals(surface);
  std::vector<double> signed_distances_mm;
  for (int p = 0; p < footprint_mm.rows(); ++p) {
    const Eigen::Vector3d q = footprint_mm.row(p).transpose();
    const TriangleHit hit = triangles.closest(q);
    // Outside where q lies on the side of the outward normal interpolated at the closest
    // point (a face normal flips sign across a sulcus's sharp edges; the blend does not).
    Eigen::Vector3d outward = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      outward += hit.barycentric[k] * outward_normals.row(surface.triangles(hit.triangle, k)).transpose();
    }
    c.footprint_distance_mm += hit.distance_mm;
    signed_distances_mm.push_back(outward.dot(q - hit.point) >= 0 ? hit.distance_mm : -hit.distance_mm);
  }
  c.footprint_distance_mm /= static_cast<double>(footprint_mm.rows());
  const auto middle = signed_distances_mm.begin() + static_cast<std::ptrdiff_t>(signed_distances_mm.size() / 2);
  std::nth_element(signed_distances_mm.begin(), middle, signed_distances_mm.end());
  c.footprint_elevation_mm = signed_distances_mm.size() % 2
                                 ? *middle
                                 : 0.5 * (*middle + *std::max_element(signed_distances_mm.begin(), middle));
  const ClosestPointFunction closest = [&triangles](const Eigen::Vector3d& p) { return triangles.closest(p).point; };
  // ICP on the footprint thinned to kIcpSpacingMm: the dense samples (1 mm) add time, not
  // information, to a rigid fit of a surface patch.
  std::vector<std::array<double, 3>> dense;
  for (int p = 0; p < footprint_mm.rows(); ++p) dense.push_back({footprint_mm(p, 0), footprint_mm(p, 1), footprint_mm(p, 2)});
  const std::vector<int> kept = decimate_points(dense, kIcpSpacingMm);
  Positions thinned(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t r = 0; r < kept.size(); ++r) thinned.row(static_cast<Eigen::Index>(r)) = footprint_mm.row(kept[r]);
  c.footprint_to_surface = trimmed_icp(thinned.rows() >= 3 ? thinned : footprint_mm, closest, craniotomy_icp_options());
  // Contacts off around the footprint where ICP lays it on the preop surface, and around
  // the footprint as measured (the beta rows act there: a dura row left under a probe row
  // would make the two contradict each other).
  const Positions aligned = c.footprint_to_surface.transform.apply(footprint_mm);
  const PointCloudIndex vertices(surface.vertices_mm);
  for (const Positions* points : {&aligned, &footprint_mm}) {
    for (int p = 0; p < points->rows(); ++p) {
      const Eigen::Vector3d q = points->row(p).transpose();
      for (int v : vertices.within(q, margin_mm)) c.deactivated_dura_vertices.push_back(v);
      // The triangle a probe row will push (§6.2.3) never keeps a dura row.
      const TriangleHit hit = triangles.closest(q);
      for (int k = 0; k < 3; ++k) c.deactivated_dura_vertices.push_back(surface.triangles(hit.triangle, k));
    }
  }
  std::sort(c.deactivated_dura_vertices.begin(), c.deactivated_dura_vertices.end());
  c.deactivated_dura_vertices.erase(std::unique(c.deactivated_dura_vertices.begin(), c.deactivated_dura_vertices.end()),
                                    c.deactivated_dura_vertices.end());
  return c;
}

}  // namespace brainshift
