#include "intraop/craniotomy.h"

#include "core/spatial_search.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace brainshift {

Craniotomy locate_craniotomy(const Positions& footprint_mm, const SurfaceMesh& surface, double margin_mm) {
  if (footprint_mm.rows() < 3) {
    throw std::invalid_argument("craniotomy: the probe footprint has " + std::to_string(footprint_mm.rows()) +
                                " points; at least 3 are needed");
  }
  if (!(margin_mm >= 0)) throw std::invalid_argument("craniotomy: margin " + std::to_string(margin_mm) + " mm < 0");
  Craniotomy c;
  const ClosestPointFunction closest = closest_on_surface(surface);
  for (int p = 0; p < footprint_mm.rows(); ++p) {
    const Eigen::Vector3d q = footprint_mm.row(p).transpose();
    c.footprint_distance_mm += (closest(q) - q).norm();
  }
  c.footprint_distance_mm /= static_cast<double>(footprint_mm.rows());
  c.footprint_to_surface = trimmed_icp(footprint_mm, closest);
  const Positions aligned = c.footprint_to_surface.transform.apply(footprint_mm);
  const PointCloudIndex vertices(surface.vertices_mm);
  for (int p = 0; p < aligned.rows(); ++p) {
    for (int v : vertices.within(aligned.row(p).transpose(), margin_mm)) c.deactivated_dura_vertices.push_back(v);
  }
  std::sort(c.deactivated_dura_vertices.begin(), c.deactivated_dura_vertices.end());
  c.deactivated_dura_vertices.erase(std::unique(c.deactivated_dura_vertices.begin(), c.deactivated_dura_vertices.end()),
                                    c.deactivated_dura_vertices.end());
  return c;
}

}  // namespace brainshift
