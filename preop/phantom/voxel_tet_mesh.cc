#include "preop/phantom/voxel_tet_mesh.h"

#include "preop/phantom/label_numbers.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

// Kuhn subdivision: the six paths from corner 0 to corner 7 (bit 0 = +x, 1 = +y, 2 = +z).
constexpr int kKuhnTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

}  // namespace

VoxelTetMesh::VoxelTetMesh(const Anatomy& anatomy, double spacing_mm, int side)
    : spacing_mm_(spacing_mm), side_(side > 0 ? 1 : -1), midline_x_mm_(anatomy.midline_x_mm) {
  if (!(spacing_mm > 0)) throw std::invalid_argument("voxel tet mesh: spacing " + std::to_string(spacing_mm) + " mm");
  const auto& labels = anatomy.labels;
  // Bounding box of the volume in RAS.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int c = 0; c < 8; ++c) {
    const auto p = labels.ras_of_index((c & 1) ? labels.size[0] - 1.0 : 0.0, (c & 2) ? labels.size[1] - 1.0 : 0.0,
                                       (c & 4) ? labels.size[2] - 1.0 : 0.0);
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  const double h = spacing_mm;
  // x: cells start on the midline and extend to the kept side.
  if (side > 0) {
    origin_.x() = anatomy.midline_x_mm;
    dims_[0] = static_cast<std::int64_t>(std::ceil((hi.x() - anatomy.midline_x_mm) / h));
  } else {
    dims_[0] = static_cast<std::int64_t>(std::ceil((anatomy.midline_x_mm - lo.x()) / h));
    origin_.x() = anatomy.midline_x_mm - h * dims_[0];
  }
  for (int a = 1; a < 3; ++a) {
    origin_[a] = lo[a];
    dims_[a] = static_cast<std::int64_t>(std::ceil((hi[a] - lo[a]) / h));
  }
  dims_[0] = std::max<std::int64_t>(dims_[0], 1);

  // Cells whose centre is tissue.
  const std::int64_t cell_count = dims_[0] * dims_[1] * dims_[2];
  std::vector<std::uint16_t> cell_label(static_cast<std::size_t>(cell_count), phantom_labels::kBackground);
  for (std::int64_t k = 0; k < dims_[2]; ++k) {
    for (std::int64_t j = 0; j < dims_[1]; ++j) {
      for (std::int64_t i = 0; i < dims_[0]; ++i) {
        const std::array<double, 3> c{origin_.x() + (i + 0.5) * h, origin_.y() + (j + 0.5) * h, origin_.z() + (k + 0.5) * h};
        const std::uint16_t l = label_at(labels, c);
        if (phantom_labels::is_tissue(l)) cell_label[static_cast<std::size_t>(cell_index(i, j, k))] = l;
      }
    }
  }
  // Largest face-connected component of cells (flood fill).
  std::vector<int> component(static_cast<std::size_t>(cell_count), -1);
  int best_component = -1;
  std::int64_t best_size = 0;
  std::vector<std::int64_t> stack;
  int next = 0;
  for (std::int64_t c0 = 0; c0 < cell_count; ++c0) {
    if (cell_label[c0] == phantom_labels::kBackground || component[c0] >= 0) continue;
    std::int64_t size = 0;
    stack.assign(1, c0);
    component[c0] = next;
    while (!stack.empty()) {
      const std::int64_t c = stack.back();
      stack.pop_back();
      ++size;
      const std::int64_t i = c % dims_[0], j = (c / dims_[0]) % dims_[1], k = c / (dims_[0] * dims_[1]);
      const std::int64_t nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
      for (const auto& n : nb) {
        if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= dims_[0] || n[1] >= dims_[1] || n[2] >= dims_[2]) continue;
        const std::int64_t m = cell_index(n[0], n[1], n[2]);
        if (cell_label[m] == phantom_labels::kBackground || component[m] >= 0) continue;
        component[m] = next;
        stack.push_back(m);
      }
    }
    if (size > best_size) best_size = size, best_component = next;
    ++next;
  }
  if (best_component < 0) throw std::invalid_argument("voxel tet mesh: no tissue cell of " + std::to_string(h) + " mm");

  // Nodes and Kuhn tets.
  std::vector<int> node_of((dims_[0] + 1) * (dims_[1] + 1) * (dims_[2] + 1), -1);
  std::vector<Eigen::Vector3d> nodes;
  std::vector<std::array<int, 4>> tets;
  cell_first_tet_.assign(static_cast<std::size_t>(cell_count), -1);
  for (std::int64_t k = 0; k < dims_[2]; ++k) {
    for (std::int64_t j = 0; j < dims_[1]; ++j) {
      for (std::int64_t i = 0; i < dims_[0]; ++i) {
        const std::int64_t c = cell_index(i, j, k);
        if (component[c] != best_component) continue;
        std::array<int, 8> corner;
        for (int q = 0; q < 8; ++q) {
          const std::int64_t ci = i + (q & 1), cj = j + ((q >> 1) & 1), ck = k + ((q >> 2) & 1);
          int& id = node_of[static_cast<std::size_t>(ci + (dims_[0] + 1) * (cj + (dims_[1] + 1) * ck))];
          if (id < 0) {
            id = static_cast<int>(nodes.size());
            nodes.push_back(origin_ + h * Eigen::Vector3d(double(ci), double(cj), double(ck)));
          }
          corner[q] = id;
        }
        cell_first_tet_[c] = static_cast<int>(tets.size());
        for (const auto& t : kKuhnTets) {
          std::array<int, 4> tet{corner[t[0]], corner[t[1]], corner[t[2]], corner[t[3]]};
          const Eigen::Vector3d a = nodes[tet[0]], b = nodes[tet[1]], cc = nodes[tet[2]], d = nodes[tet[3]];
          if ((b - a).dot((cc - a).cross(d - a)) < 0) std::swap(tet[2], tet[3]);
          tets.push_back(tet);
          tet_phantom_labels_.push_back(cell_label[c]);
        }
      }
    }
  }
  mesh_.rest_positions_mm.resize(static_cast<Eigen::Index>(nodes.size()), 3);
  for (std::size_t n = 0; n < nodes.size(); ++n) mesh_.rest_positions_mm.row(n) = nodes[n].transpose();
  mesh_.tets.resize(static_cast<Eigen::Index>(tets.size()), 4);
  for (std::size_t t = 0; t < tets.size(); ++t) mesh_.tets.row(t) << tets[t][0], tets[t][1], tets[t][2], tets[t][3];
  mesh_.labels.resize(tets.size());
  for (std::size_t t = 0; t < tets.size(); ++t) {
    mesh_.labels[t] = tet_phantom_labels_[t] == phantom_labels::kTumor ? TissueLabel::kTumor : TissueLabel::kBrain;
  }
  mesh_.materials.assign(tets.size(), Material{});
}

Eigen::Vector4d VoxelTetMesh::barycentric(int tet, const Eigen::Vector3d& p) const {
  const auto& x = mesh_.rest_positions_mm;
  const Eigen::Vector3d a = x.row(mesh_.tets(tet, 0)).transpose();
  Eigen::Matrix3d m;
  for (int c = 0; c < 3; ++c) m.col(c) = x.row(mesh_.tets(tet, c + 1)).transpose() - a;
  const Eigen::Vector3d w = m.inverse() * (p - a);
  return {1 - w.sum(), w.x(), w.y(), w.z()};
}

TetLocation VoxelTetMesh::locate(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d g = (p - origin_) / spacing_mm_;
  const std::array<std::int64_t, 3> cell{static_cast<std::int64_t>(std::floor(g.x())),
                                         static_cast<std::int64_t>(std::floor(g.y())),
                                         static_cast<std::int64_t>(std::floor(g.z()))};
  TetLocation best;
  double best_score = -std::numeric_limits<double>::infinity();
  double best_d2 = std::numeric_limits<double>::infinity();
  // The own cell first, then the ring of cells within two cells (for outside points).
  for (int ring = 0; ring <= 2; ++ring) {
    for (std::int64_t dk = -ring; dk <= ring; ++dk) {
      for (std::int64_t dj = -ring; dj <= ring; ++dj) {
        for (std::int64_t di = -ring; di <= ring; ++di) {
          if (std::max({std::abs(di), std::abs(dj), std::abs(dk)}) != ring) continue;
          const std::int64_t i = cell[0] + di, j = cell[1] + dj, k = cell[2] + dk;
          if (i < 0 || j < 0 || k < 0 || i >= dims_[0] || j >= dims_[1] || k >= dims_[2]) continue;
          const int first = cell_first_tet_[static_cast<std::size_t>(cell_index(i, j, k))];
          if (first < 0) continue;
          for (int t = first; t < first + 6; ++t) {
            const Eigen::Vector4d w = barycentric(t, p);
            const double score = w.minCoeff();
            if (score >= -1e-9) return {t, w.cwiseMax(0.0) / w.cwiseMax(0.0).sum(), true};
            if (ring == 0) continue;
            // Outside: the tet whose clamped point is nearest to p.
            const Eigen::Vector4d c = w.cwiseMax(0.0) / w.cwiseMax(0.0).sum();
            Eigen::Vector3d q = Eigen::Vector3d::Zero();
            for (int a = 0; a < 4; ++a) q += c[a] * mesh_.rest_positions_mm.row(mesh_.tets(t, a)).transpose();
            const double d2 = (q - p).squaredNorm();
            if (d2 < best_d2 || (d2 == best_d2 && score > best_score)) {
              best_d2 = d2, best_score = score;
              best = {t, c, false};
            }
          }
        }
      }
    }
    if (best.tet >= 0 && ring >= 1) return best;
  }
  return best;
}

}  // namespace brainshift
