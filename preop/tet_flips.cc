#include "preop/tet_flips.h"

#include "core/mesh_quality.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>

namespace brainshift {
namespace {

using Tet = std::array<int, 4>;
using Face = std::array<int, 3>;

Face sorted_face(int a, int b, int c) {
  Face f{a, b, c};
  std::sort(f.begin(), f.end());
  return f;
}

// The tets being flipped: their corners and attributes, alive or replaced.
struct Work {
  Work(const TetMesh& mesh, const std::vector<std::uint8_t>& subdomain_ids) : mesh_(mesh), subdomains(subdomain_ids) {
    for (int t = 0; t < mesh.tet_count(); ++t) tets.push_back({mesh.tets(t, 0), mesh.tets(t, 1), mesh.tets(t, 2), mesh.tets(t, 3)});
    alive.assign(tets.size(), true);
    if (!mesh.labels.empty()) labels = mesh.labels;
    if (!mesh.materials.empty()) materials = mesh.materials;
  }

  Eigen::Vector3d x(int n) const { return mesh_.rest_positions_mm.row(n).transpose(); }
  // 6 x the signed volume.
  double volume6(const Tet& t) const { return (x(t[1]) - x(t[0])).dot((x(t[2]) - x(t[0])).cross(x(t[3]) - x(t[0]))); }
  double quality(const Tet& t) const { return min_dihedral_deg({x(t[0]), x(t[1]), x(t[2]), x(t[3])}); }
  double roundness(const Tet& t) const { return radius_ratio({x(t[0]), x(t[1]), x(t[2]), x(t[3])}); }
  bool alike(int a, int b) const {
    return subdomains[a] == subdomains[b] && (labels.empty() || labels[a] == labels[b]) &&
           (materials.empty() || (materials[a].youngs_modulus_n_per_mm2 == materials[b].youngs_modulus_n_per_mm2 &&
                                  materials[a].poisson_ratio == materials[b].poisson_ratio));
  }

  // Replaces tets `old` by `made` (oriented like old[0]), with old[0]'s attributes.
  void replace(const std::vector<int>& old, std::vector<Tet> made) {
    const bool positive = volume6(tets[old[0]]) > 0;
    for (Tet& t : made) {
      if ((volume6(t) > 0) != positive) std::swap(t[2], t[3]);
      tets.push_back(t);
      alive.push_back(true);
      subdomains.push_back(subdomains[old[0]]);
      if (!labels.empty()) labels.push_back(labels[old[0]]);
      if (!materials.empty()) materials.push_back(materials[old[0]]);
    }
    for (int t : old) alive[t] = false;
  }

  void write_back(TetMesh& mesh, std::vector<std::uint8_t>& out_subdomains) const {
    const auto n = static_cast<Eigen::Index>(std::count(alive.begin(), alive.end(), true));
    mesh.tets.resize(n, 4);
    std::vector<TissueLabel> kept_labels;
    std::vector<Material> kept_materials;
    out_subdomains.clear();
    Eigen::Index row = 0;
    for (std::size_t t = 0; t < tets.size(); ++t) {
      if (!alive[t]) continue;
      for (int c = 0; c < 4; ++c) mesh.tets(row, c) = tets[t][c];
      ++row;
      out_subdomains.push_back(subdomains[t]);
      if (!labels.empty()) kept_labels.push_back(labels[t]);
      if (!materials.empty()) kept_materials.push_back(materials[t]);
    }
    mesh.labels = std::move(kept_labels);
    mesh.materials = std::move(kept_materials);
  }

  const TetMesh& mesh_;  // the node positions (never moved)
  std::vector<Tet> tets;
  std::vector<bool> alive;
  std::vector<std::uint8_t> subdomains;
  std::vector<TissueLabel> labels;
  std::vector<Material> materials;
};

// One pass's view of the alive tets: faces with their tets, tets per node, boundary nodes.
struct Adjacency {
  std::map<Face, std::vector<std::pair<int, int>>> faces;  // face -> (tet, the corner opposite it)
  std::vector<std::vector<int>> node_tets;
  std::vector<bool> boundary_node;
};

Adjacency adjacency(const Work& w, int nodes) {
  static constexpr std::array<std::array<int, 4>, 4> kFaces = {{{1, 2, 3, 0}, {0, 2, 3, 1}, {0, 1, 3, 2}, {0, 1, 2, 3}}};
  Adjacency a;
  a.node_tets.assign(static_cast<std::size_t>(nodes), {});
  a.boundary_node.assign(static_cast<std::size_t>(nodes), false);
  for (std::size_t t = 0; t < w.tets.size(); ++t) {
    if (!w.alive[t]) continue;
    const Tet& c = w.tets[t];
    for (int k = 0; k < 4; ++k) a.node_tets[static_cast<std::size_t>(c[k])].push_back(static_cast<int>(t));
    for (const auto& f : kFaces) a.faces[sorted_face(c[f[0]], c[f[1]], c[f[2]])].push_back({static_cast<int>(t), c[f[3]]});
  }
  for (const auto& [face, users] : a.faces) {
    if (users.size() == 1) {
      for (int n : face) a.boundary_node[static_cast<std::size_t>(n)] = true;
    }
  }
  return a;
}

// Orientation tests are relative to the tets' size: a volume under this fraction of the
// cube of the longest edge counts as flat.
constexpr double kFlat = 1e-9;

double longest_edge_cubed(const Work& w, const std::vector<int>& nodes) {
  double longest = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (std::size_t j = i + 1; j < nodes.size(); ++j) longest = std::max(longest, (w.x(nodes[i]) - w.x(nodes[j])).norm());
  return longest * longest * longest;
}

// The three tets of the 2-3 flip of face f between apexes v and q, if valid.
std::optional<std::vector<Tet>> flip_23(const Work& w, const Face& f, int v, int q) {
  std::vector<Tet> made = {{v, q, f[0], f[1]}, {v, q, f[1], f[2]}, {v, q, f[2], f[0]}};
  const double flat = kFlat * longest_edge_cubed(w, {v, q, f[0], f[1], f[2]});
  int positive = 0, negative = 0;
  for (const Tet& t : made) {
    const double s = w.volume6(t);
    positive += s > flat;
    negative += s < -flat;
  }
  if (positive != 3 && negative != 3) return std::nullopt;
  return made;
}

// The two tets of the 3-2 flip of edge (a, b) with ring r, if valid.
std::optional<std::vector<Tet>> flip_32(const Work& w, int a, int b, const Face& r) {
  const double flat = kFlat * longest_edge_cubed(w, {a, b, r[0], r[1], r[2]});
  int positive = 0, negative = 0;
  for (const Tet& t : std::array<Tet, 3>{{{a, b, r[0], r[1]}, {a, b, r[1], r[2]}, {a, b, r[2], r[0]}}}) {
    const double s = w.volume6(t);
    positive += s > flat;
    negative += s < -flat;
  }
  const double sa = w.volume6({r[0], r[1], r[2], a}), sb = w.volume6({r[0], r[1], r[2], b});
  if ((positive != 3 && negative != 3) || !(sa * sb < 0) || std::abs(sa) < flat || std::abs(sb) < flat) return std::nullopt;
  return std::vector<Tet>{{r[0], r[1], r[2], a}, {r[0], r[1], r[2], b}};
}

double min_quality(const Work& w, const std::vector<Tet>& tets) {
  double q = 180;
  for (const Tet& t : tets) q = std::min(q, w.quality(t));
  return q;
}

// No new tet rounder than kMinRadiusRatio or than the rounder of those it replaces may be
// thinner: dihedral angles alone let needles through (the radius ratio of a flipped
// colin27 mesh fell from 0.14 to 0.05 without this).
constexpr double kMinRadiusRatio = 0.1;

bool round_enough(const Work& w, const std::vector<int>& old, const std::vector<Tet>& made) {
  double old_min = 1;
  for (int t : old) old_min = std::min(old_min, w.roundness(w.tets[static_cast<std::size_t>(t)]));
  const double bound = std::min(kMinRadiusRatio, old_min);
  for (const Tet& t : made) {
    if (w.roundness(t) < bound) return false;
  }
  return true;
}

}  // namespace

FlipReport improve_by_flips(TetMesh& mesh, std::vector<std::uint8_t>& subdomains, const FlipOptions& o) {
  Work w(mesh, subdomains);
  FlipReport report;
  const int nodes = mesh.node_count();
  for (int pass = 0; pass < o.max_passes; ++pass) {
    const Adjacency a = adjacency(w, nodes);
    std::vector<int> count(static_cast<std::size_t>(nodes));
    for (int n = 0; n < nodes; ++n) count[static_cast<std::size_t>(n)] = static_cast<int>(a.node_tets[static_cast<std::size_t>(n)].size());
    std::vector<bool> touched(w.tets.size(), false);
    int flips = 0;
    const auto apply = [&](const std::vector<int>& old, std::vector<Tet> made) {
      for (int t : old)
        for (int c : w.tets[t]) --count[static_cast<std::size_t>(c)];
      for (const Tet& t : made)
        for (int c : t) ++count[static_cast<std::size_t>(c)];
      for (int t : old) touched[static_cast<std::size_t>(t)] = true;
      w.replace(old, std::move(made));
      touched.resize(w.tets.size(), true);
      ++flips;
    };
    // The other tet across face f of tet t, and its apex; none on the boundary.
    const auto across = [&](int t, const Face& f) -> std::optional<std::pair<int, int>> {
      const auto it = a.faces.find(f);
      if (it == a.faces.end() || it->second.size() != 2) return std::nullopt;
      const auto& other = it->second[0].first == t ? it->second[1] : it->second[0];
      if (touched[static_cast<std::size_t>(other.first)] || !w.alike(t, other.first)) return std::nullopt;
      return other;
    };
    const auto opposite = [&](int t, int corner) {
      const Tet& c = w.tets[t];
      std::array<int, 3> f{};
      int k = 0;
      for (int i = 0; i < 4; ++i)
        if (i != corner) f[static_cast<std::size_t>(k++)] = c[i];
      return sorted_face(f[0], f[1], f[2]);
    };
    // 1. Boundary nodes in too few tets.
    for (int v = 0; v < nodes; ++v) {
      if (!a.boundary_node[static_cast<std::size_t>(v)] || count[static_cast<std::size_t>(v)] >= o.min_boundary_node_tets) continue;
      for (int t : a.node_tets[static_cast<std::size_t>(v)]) {
        if (touched[static_cast<std::size_t>(t)]) continue;
        const int corner = static_cast<int>(std::find(w.tets[t].begin(), w.tets[t].end(), v) - w.tets[t].begin());
        const Face f = opposite(t, corner);
        const auto other = across(t, f);
        if (!other) continue;
        auto made = flip_23(w, f, v, other->second);
        if (!made || min_quality(w, *made) < o.min_dihedral_deg || !round_enough(w, {t, other->first}, *made)) continue;
        apply({t, other->first}, std::move(*made));
        ++report.flips_23;
        break;
      }
    }
    // 2. Tets with a dihedral angle below the bound.
    const auto keeps_boundary_nodes = [&](const std::vector<int>& old, const std::vector<Tet>& made) {
      std::map<int, int> change;
      for (int t : old)
        for (int c : w.tets[t]) --change[c];
      for (const Tet& t : made)
        for (int c : t) ++change[c];
      for (const auto& [n, d] : change) {
        const int before = count[static_cast<std::size_t>(n)];
        if (a.boundary_node[static_cast<std::size_t>(n)] && before >= o.min_boundary_node_tets &&
            before + d < o.min_boundary_node_tets)
          return false;
      }
      return true;
    };
    const std::size_t existing = w.tets.size();
    for (std::size_t t = 0; t < existing; ++t) {
      if (!w.alive[t] || touched[t]) continue;
      const double q = w.quality(w.tets[t]);
      if (q >= o.min_dihedral_deg) continue;
      const int ti = static_cast<int>(t);
      bool done = false;
      for (int corner = 0; corner < 4 && !done; ++corner) {
        const Face f = opposite(ti, corner);
        const auto other = across(ti, f);
        if (!other) continue;
        auto made = flip_23(w, f, w.tets[t][corner], other->second);
        const std::vector<int> old = {ti, other->first};
        if (!made || min_quality(w, *made) <= std::min(q, w.quality(w.tets[other->first])) ||
            !keeps_boundary_nodes(old, *made) || !round_enough(w, old, *made))
          continue;
        apply(old, std::move(*made));
        ++report.flips_23;
        done = true;
      }
      for (int i = 0; i < 4 && !done; ++i)
        for (int j = i + 1; j < 4 && !done; ++j) {
          const int ea = w.tets[t][i], eb = w.tets[t][j];
          std::vector<int> around;
          for (int s : a.node_tets[static_cast<std::size_t>(ea)]) {
            const Tet& c = w.tets[static_cast<std::size_t>(s)];
            if (w.alive[static_cast<std::size_t>(s)] && std::find(c.begin(), c.end(), eb) != c.end()) around.push_back(s);
          }
          if (around.size() != 3) continue;
          bool usable = true;
          std::vector<int> ring;
          for (int s : around) {
            usable = usable && !touched[static_cast<std::size_t>(s)] && w.alike(ti, s);
            for (int c : w.tets[static_cast<std::size_t>(s)])
              if (c != ea && c != eb && std::find(ring.begin(), ring.end(), c) == ring.end()) ring.push_back(c);
          }
          if (!usable || ring.size() != 3) continue;
          // Interior edge: every face (a, b, ring node) is shared by two of the three.
          for (int r : ring) {
            const auto it = a.faces.find(sorted_face(ea, eb, r));
            usable = usable && it != a.faces.end() && it->second.size() == 2;
          }
          if (!usable) continue;
          auto made = flip_32(w, ea, eb, {ring[0], ring[1], ring[2]});
          double old_q = 180;
          for (int s : around) old_q = std::min(old_q, w.quality(w.tets[static_cast<std::size_t>(s)]));
          if (!made || min_quality(w, *made) <= old_q || !keeps_boundary_nodes(around, *made) ||
              !round_enough(w, around, *made))
            continue;
          apply(around, std::move(*made));
          ++report.flips_32;
          done = true;
        }
    }
    report.passes = pass + 1;
    if (flips == 0) break;
  }
  w.write_back(mesh, subdomains);
  return report;
}

}  // namespace brainshift
