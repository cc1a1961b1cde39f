#include "core/tet_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

// The four faces of tet (a, b, c, d), each oriented outward for a positive tet.
constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

using FaceKey = std::array<int, 3>;

FaceKey sorted_key(int a, int b, int c) {
  FaceKey k{a, b, c};
  std::sort(k.begin(), k.end());
  return k;
}

// Union-find with path halving.
int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

}  // namespace

void validate_material(const Material& m) {
  if (!(std::isfinite(m.youngs_modulus_n_per_mm2) && m.youngs_modulus_n_per_mm2 > 0)) {
    std::ostringstream s;
    s << "Young's modulus E = " << m.youngs_modulus_n_per_mm2 << " N/mm^2 must be > 0";
    throw std::invalid_argument(s.str());
  }
  if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5)) {
    std::ostringstream s;
    s << "Poisson ratio nu = " << m.poisson_ratio << " must be in (-1, 0.5)";
    throw std::invalid_argument(s.str());
  }
}

void TetMesh::assign_materials(const Material& brain, const Material& tumor) {
  materials.resize(labels.size());
  for (std::size_t t = 0; t < labels.size(); ++t) {
    materials[t] = labels[t] == TissueLabel::kTumor ? tumor : brain;
  }
}

void TetMesh::validate(double relative_volume_tolerance) const {
  if (node_count() == 0 || tet_count() == 0) {
    throw std::invalid_argument("the mesh is empty (" + std::to_string(node_count()) + " nodes, " +
                                std::to_string(tet_count()) + " tets)");
  }
  if (static_cast<int>(labels.size()) != tet_count() ||
      static_cast<int>(materials.size()) != tet_count()) {
    throw std::invalid_argument("the mesh has " + std::to_string(tet_count()) + " tets but " +
                                std::to_string(labels.size()) + " labels and " +
                                std::to_string(materials.size()) + " materials");
  }
  if (!rest_positions_mm.allFinite()) throw std::invalid_argument("the mesh has non-finite node positions");
  for (int t = 0; t < tet_count(); ++t) {
    for (int k = 0; k < 4; ++k) {
      const int n = tets(t, k);
      if (n < 0 || n >= node_count()) {
        throw std::invalid_argument("tet " + std::to_string(t) + " refers to node " + std::to_string(n) +
                                    " outside [0, " + std::to_string(node_count()) + ")");
      }
      for (int j = 0; j < k; ++j) {
        if (tets(t, j) == n) {
          throw std::invalid_argument("tet " + std::to_string(t) + " repeats node " + std::to_string(n));
        }
      }
    }
    try {
      validate_material(materials[t]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("tet " + std::to_string(t) + ": " + e.what());
    }
    double longest_edge_mm = 0;
    for (int i = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j) {
        longest_edge_mm = std::max(
            longest_edge_mm, (rest_positions_mm.row(tets(t, i)) - rest_positions_mm.row(tets(t, j))).norm());
      }
    }
    const double v = signed_volume(t, rest_positions_mm);
    const double scale = std::pow(longest_edge_mm, 3);
    if (std::abs(v) <= relative_volume_tolerance * scale) {
      std::ostringstream s;
      s << "tet " << t << " is degenerate (volume " << v << " mm^3, longest edge " << longest_edge_mm << " mm)";
      throw std::invalid_argument(s.str());
    }
    if (v < 0) {
      std::ostringstream s;
      s << "tet " << t << " is inverted (signed volume " << v << " mm^3)";
      throw std::invalid_argument(s.str());
    }
  }
}

Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> boundary_faces(const TetMesh& mesh) {
  std::map<FaceKey, std::pair<int, std::array<int, 3>>> count;  // key -> (uses, oriented face)
  for (int t = 0; t < mesh.tet_count(); ++t) {
    for (const auto& f : kFaces) {
      const std::array<int, 3> face{mesh.tets(t, f[0]), mesh.tets(t, f[1]), mesh.tets(t, f[2])};
      auto& entry = count[sorted_key(face[0], face[1], face[2])];
      entry.first += 1;
      entry.second = face;
    }
  }
  std::vector<std::array<int, 3>> faces;
  for (const auto& [key, entry] : count) {
    if (entry.first == 1) faces.push_back(entry.second);
  }
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> out(faces.size(), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    out.row(i) << faces[i][0], faces[i][1], faces[i][2];
  }
  return out;
}

std::vector<int> face_connected_components(const TetMesh& mesh) {
  std::vector<int> parent(mesh.tet_count());
  std::iota(parent.begin(), parent.end(), 0);
  std::map<FaceKey, int> first_tet;
  for (int t = 0; t < mesh.tet_count(); ++t) {
    for (const auto& f : kFaces) {
      const FaceKey key = sorted_key(mesh.tets(t, f[0]), mesh.tets(t, f[1]), mesh.tets(t, f[2]));
      auto [it, inserted] = first_tet.emplace(key, t);
      if (!inserted) parent[find_root(parent, t)] = find_root(parent, it->second);
    }
  }
  std::vector<int> component(mesh.tet_count(), -1);
  std::map<int, int> id_of_root;
  for (int t = 0; t < mesh.tet_count(); ++t) {
    const int root = find_root(parent, t);
    component[t] = id_of_root.emplace(root, static_cast<int>(id_of_root.size())).first->second;
  }
  return component;
}

int face_connected_component_count(const TetMesh& mesh) {
  const std::vector<int> component = face_connected_components(mesh);
  return component.empty() ? 0 : *std::max_element(component.begin(), component.end()) + 1;
}

std::vector<int> keep_largest_face_connected_component(TetMesh& mesh) {
  const std::vector<int> component = face_connected_components(mesh);
  if (component.empty()) return {};
  std::vector<int> tets_in(*std::max_element(component.begin(), component.end()) + 1, 0);
  for (int c : component) ++tets_in[c];
  const int largest = static_cast<int>(std::max_element(tets_in.begin(), tets_in.end()) - tets_in.begin());
  std::vector<int> new_node(mesh.node_count(), -1);
  std::vector<int> kept_tets;
  int nodes = 0;
  for (int t = 0; t < mesh.tet_count(); ++t) {
    if (component[t] != largest) continue;
    kept_tets.push_back(t);
    for (int c = 0; c < 4; ++c) {
      if (new_node[mesh.tets(t, c)] < 0) new_node[mesh.tets(t, c)] = nodes++;
    }
  }
  // New node numbers follow the old order, so the result does not depend on tet order.
  nodes = 0;
  for (int& n : new_node) {
    if (n >= 0) n = nodes++;
  }
  TetMesh kept;
  kept.rest_positions_mm.resize(nodes, 3);
  for (int n = 0; n < mesh.node_count(); ++n) {
    if (new_node[n] >= 0) kept.rest_positions_mm.row(new_node[n]) = mesh.rest_positions_mm.row(n);
  }
  kept.tets.resize(static_cast<Eigen::Index>(kept_tets.size()), 4);
  for (std::size_t i = 0; i < kept_tets.size(); ++i) {
    const int t = kept_tets[i];
    for (int c = 0; c < 4; ++c) kept.tets(static_cast<Eigen::Index>(i), c) = new_node[mesh.tets(t, c)];
    if (!mesh.labels.empty()) kept.labels.push_back(mesh.labels[t]);
    if (!mesh.materials.empty()) kept.materials.push_back(mesh.materials[t]);
  }
  mesh = std::move(kept);
  return kept_tets;
}

}  // namespace brainshift
