#include "preop/label_mesher.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_3/initialize_triangulation_from_labeled_image.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Random.h>
#include <CGAL/refine_mesh_3.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<Kernel>;
using Triangulation = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using Complex = CGAL::Mesh_complex_3_in_triangulation_3<Triangulation>;
using Criteria = CGAL::Mesh_criteria_3<Triangulation>;

// CGAL prints progress to std::cout; a --json output must stay the only thing on stdout.
class SilenceStdout {
 public:
  SilenceStdout() : saved_(std::cout.rdbuf(sink_.rdbuf())) {}
  ~SilenceStdout() { std::cout.rdbuf(saved_); }

 private:
  std::ostringstream sink_;
  std::streambuf* saved_;
};

// Cell size per subdomain: the tumor may be meshed finer than the brain.
struct CellSize {
  double coarse_mm, fine_mm;
  int fine_subdomain;
  double operator()(const Kernel::Point_3&, int, const Domain::Index& index) const {
    const auto* subdomain = boost::get<Domain::Subdomain_index>(&index);
    return subdomain != nullptr && *subdomain == fine_subdomain ? fine_mm : coarse_mm;
  }
};

}  // namespace

LabelMesh mesh_label_volume(const Volume<std::uint8_t>& subdomains, const LabelMeshingOptions& options) {
  if (subdomains.voxel_count() <= 0 || static_cast<std::int64_t>(subdomains.voxels.size()) != subdomains.voxel_count()) {
    throw std::invalid_argument("subdomain volume is empty or its voxel count does not match its size");
  }
  // CGAL meshes in "image space": index times spacing. Spacing = column norms of X_ras_ijk.
  const auto& X = subdomains.X_ras_ijk;
  double spacing[3];
  for (int c = 0; c < 3; ++c) spacing[c] = std::sqrt(X[c] * X[c] + X[4 + c] * X[4 + c] + X[8 + c] * X[8 + c]);
  _image* raw = _createImage(static_cast<std::size_t>(subdomains.size[0]), static_cast<std::size_t>(subdomains.size[1]),
                             static_cast<std::size_t>(subdomains.size[2]), 1, spacing[0], spacing[1], spacing[2], 1,
                             WK_FIXED, SGN_UNSIGNED);
  std::memcpy(raw->data, subdomains.voxels.data(), subdomains.voxels.size());
  const CGAL::Image_3 image(raw);

  CGAL::Random random(static_cast<unsigned int>(options.seed));
  CGAL::get_default_random() = CGAL::Random(static_cast<unsigned int>(options.seed));
  namespace p = CGAL::parameters;
  const Domain domain = Domain::create_labeled_image_mesh_domain(image, p::relative_error_bound = 1e-6,
                                                                 p::p_rng = &random);
  const CellSize cell_size{options.cell_size_mm, options.fine_cell_size_mm, options.fine_subdomain};
  const Criteria criteria(p::facet_angle = 25, p::facet_size = options.facet_size_mm,
                          p::facet_distance = options.facet_distance_mm,
                          p::cell_radius_edge_ratio = options.cell_radius_edge_ratio, p::cell_size = cell_size);
  Complex complex;
  {
    SilenceStdout silence;
    initialize_triangulation_from_labeled_image(complex, domain, image, criteria, static_cast<unsigned char>(0));
    CGAL::refine_mesh_3(complex, domain, criteria, p::perturb(p::time_limit = 0, p::sliver_bound = 10), p::exude(p::time_limit = 0, p::sliver_bound = 0),
                        p::no_reset_c3t3());
  }

  // Vertices used by cells of the complex, in triangulation order, mapped to RAS:
  // p_ras = X_ras_ijk (x / spacing_x, y / spacing_y, z / spacing_z, 1).
  std::map<Triangulation::Vertex_handle, int> index_of;
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<int, 4>> cells;
  LabelMesh result;
  for (auto c = complex.cells_in_complex_begin(); c != complex.cells_in_complex_end(); ++c) {
    std::array<int, 4> tet{};
    for (int v = 0; v < 4; ++v) {
      const auto vh = c->vertex(v);
      auto [it, inserted] = index_of.emplace(vh, static_cast<int>(points.size()));
      if (inserted) {
        const auto& q = vh->point().point();
        const auto ras = subdomains.ras_of_index(q.x() / spacing[0], q.y() / spacing[1], q.z() / spacing[2]);
        points.push_back(ras);
      }
      tet[v] = it->second;
    }
    cells.push_back(tet);
    result.subdomains.push_back(static_cast<std::uint8_t>(complex.subdomain_index(c)));
  }
  if (cells.empty()) throw std::runtime_error("CGAL Mesh_3 produced no tetrahedron from the subdomain volume");

  TetMesh& mesh = result.mesh;
  mesh.rest_positions_mm.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t n = 0; n < points.size(); ++n)
    for (int c = 0; c < 3; ++c) mesh.rest_positions_mm(static_cast<Eigen::Index>(n), c) = points[n][c];
  mesh.tets.resize(static_cast<Eigen::Index>(cells.size()), 4);
  for (std::size_t t = 0; t < cells.size(); ++t) {
    for (int c = 0; c < 4; ++c) mesh.tets(static_cast<Eigen::Index>(t), c) = cells[t][c];
    // Orientation in RAS depends on the handedness of X_ras_ijk: make every tet positive.
    if (mesh.signed_volume(static_cast<int>(t), mesh.rest_positions_mm) < 0) {
      std::swap(mesh.tets(static_cast<Eigen::Index>(t), 2), mesh.tets(static_cast<Eigen::Index>(t), 3));
    }
  }
  const std::vector<int> kept = keep_largest_face_connected_component(mesh);
  result.removed_tets = static_cast<int>(cells.size() - kept.size());
  std::vector<std::uint8_t> kept_subdomains;
  for (int t : kept) kept_subdomains.push_back(result.subdomains[t]);
  result.subdomains = std::move(kept_subdomains);
  return result;
}

}  // namespace brainshift
