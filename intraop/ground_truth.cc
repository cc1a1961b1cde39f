#include "intraop/ground_truth.h"

#include "intraop/voxel_grid.h"

#include "core/spatial_search.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open ground-truth file '" + path + "'");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("ground-truth file '" + path + "' is not valid JSON: " + e.what());
  }
}

Positions points_of(const nlohmann::json& j, const std::string& path, const std::string& key) {
  if (!j.is_array()) throw std::runtime_error("'" + path + "': '" + key + "' is not a list of points");
  Positions p(static_cast<Eigen::Index>(j.size()), 3);
  for (std::size_t r = 0; r < j.size(); ++r) {
    const auto& q = j[r];
    if (!q.is_array() || q.size() != 3)
      throw std::runtime_error("'" + path + "': " + key + "[" + std::to_string(r) + "] is not 3 numbers");
    for (int c = 0; c < 3; ++c) {
      if (!q[c].is_number() || !std::isfinite(q[c].get<double>()))
        throw std::runtime_error("'" + path + "': " + key + "[" + std::to_string(r) + "] is not 3 finite numbers");
      p(static_cast<Eigen::Index>(r), c) = q[c].get<double>();
    }
  }
  return p;
}

void read_pair(const nlohmann::json& root, const std::string& path, const std::string& name, bool paired,
               Positions* before, Positions* after) {
  if (!root.contains(name) || !root[name].contains("before") || !root[name].contains("after"))
    throw std::runtime_error("'" + path + "' has no '" + name + "' with 'before' and 'after'");
  *before = points_of(root[name]["before"], path, name + ".before");
  *after = points_of(root[name]["after"], path, name + ".after");
  if (before->rows() == 0 || after->rows() == 0) throw std::runtime_error("'" + path + "': '" + name + "' is empty");
  if (paired && before->rows() != after->rows())
    throw std::runtime_error("'" + path + "': '" + name + "' has " + std::to_string(before->rows()) +
                             " points before and " + std::to_string(after->rows()) + " after");
}

}  // namespace

CaseTruth read_landmarks_json(const std::string& path) {
  const nlohmann::json root = read_json(path);
  if (root.value("frame", std::string("RAS")) != "RAS")
    throw std::runtime_error("'" + path + "': frame '" + root.value("frame", std::string()) + "' is not RAS");
  CaseTruth t;
  read_pair(root, path, "vessel", true, &t.vessel_before_mm, &t.vessel_after_mm);
  read_pair(root, path, "tumor", true, &t.tumor_before_mm, &t.tumor_after_mm);
  read_pair(root, path, "structure", false, &t.structure_before_mm, &t.structure_after_mm);
  return t;
}

void read_vessel_tree_json(const std::string& path, CaseTruth* truth) {
  const nlohmann::json root = read_json(path);
  if (!root.contains("points_after") || !root.contains("edges"))
    throw std::runtime_error("'" + path + "' has no 'points_after' and 'edges'");
  const Positions p = points_of(root["points_after"], path, "points_after");
  SkeletonGraph& g = truth->vessel_tree_after;
  g = SkeletonGraph{};
  for (int r = 0; r < p.rows(); ++r) g.points_ras_mm.push_back({p(r, 0), p(r, 1), p(r, 2)});
  for (const auto& e : root["edges"]) {
    if (!e.is_array() || e.size() != 2) throw std::runtime_error("'" + path + "': an edge is not 2 indices");
    const int a = e[0].get<int>(), b = e[1].get<int>();
    if (a < 0 || b < 0 || a >= p.rows() || b >= p.rows())
      throw std::runtime_error("'" + path + "': edge [" + std::to_string(a) + ", " + std::to_string(b) + "] out of range");
    g.edges.push_back({a, b});
  }
  if (root.contains("radii_mm")) g.radii_mm = root["radii_mm"].get<std::vector<double>>();
  truth->vessel_tree_before_mm = root.contains("points_before") ? points_of(root["points_before"], path, "points_before")
                                                                : Positions(0, 3);
  if (truth->vessel_tree_before_mm.rows() != 0 && truth->vessel_tree_before_mm.rows() != p.rows())
    throw std::runtime_error("'" + path + "': points_before has " + std::to_string(truth->vessel_tree_before_mm.rows()) +
                             " points for " + std::to_string(p.rows()) + " points_after");
  if (!g.radii_mm.empty() && g.radii_mm.size() != g.points_ras_mm.size())
    throw std::runtime_error("'" + path + "': radii_mm has " + std::to_string(g.radii_mm.size()) + " values for " +
                             std::to_string(g.points_ras_mm.size()) + " points");
}

void write_vessel_tree_json(const SkeletonGraph& tree, const std::string& path) {
  nlohmann::json j = {{"frame", "RAS"}, {"units", "mm"}, {"points_after", tree.points_ras_mm}, {"edges", tree.edges}};
  if (!tree.radii_mm.empty()) j["radii_mm"] = tree.radii_mm;
  std::ofstream out(path);
  out << j.dump() << "\n";
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
}

std::vector<int> points_inside_volume(const SkeletonGraph& tree, const ScalarVolume& us_volume,
                                      const std::function<bool(float)>& keep) {
  const VoxelGrid grid(us_volume);
  std::vector<int> inside;
  for (std::size_t p = 0; p < tree.points_ras_mm.size(); ++p) {
    const auto& q = tree.points_ras_mm[p];
    const Eigen::Vector3d ijk = grid.index_of_ras(Eigen::Vector3d(q[0], q[1], q[2]));
    std::array<std::int64_t, 3> v{};
    bool in = true;
    for (int c = 0; c < 3; ++c) {
      v[c] = std::llround(ijk(c));
      in = in && v[c] >= 0 && v[c] < us_volume.size[c];
    }
    if (in && keep(us_volume.at(v[0], v[1], v[2]))) inside.push_back(static_cast<int>(p));
  }
  return inside;
}

SkeletonGraph tree_inside_volume(const SkeletonGraph& tree, const ScalarVolume& us_volume,
                                 const std::function<bool(float)>& keep) {
  std::vector<int> index(tree.points_ras_mm.size(), -1);
  SkeletonGraph seen;
  for (const int p : points_inside_volume(tree, us_volume, keep)) {
    index[p] = static_cast<int>(seen.points_ras_mm.size());
    seen.points_ras_mm.push_back(tree.points_ras_mm[p]);
    if (!tree.radii_mm.empty()) seen.radii_mm.push_back(tree.radii_mm[p]);
  }
  for (const auto& e : tree.edges)
    if (index[e[0]] >= 0 && index[e[1]] >= 0) seen.edges.push_back({index[e[0]], index[e[1]]});
  return seen;
}

std::optional<LandmarkComparison> score_tree_in_view(const CaseTruth& truth, const ScalarVolume& us_volume,
                                                     const VectorVolume& field_mm) {
  if (truth.vessel_tree_before_mm.rows() == 0) return std::nullopt;
  const std::vector<int> seen = points_inside_volume(truth.vessel_tree_after, us_volume);
  if (seen.empty()) return std::nullopt;
  Positions before(static_cast<Eigen::Index>(seen.size()), 3), after(before.rows(), 3);
  for (std::size_t r = 0; r < seen.size(); ++r) {
    const auto& q = truth.vessel_tree_after.points_ras_mm[seen[r]];
    before.row(static_cast<Eigen::Index>(r)) = truth.vessel_tree_before_mm.row(seen[r]);
    after.row(static_cast<Eigen::Index>(r)) << q[0], q[1], q[2];
  }
  return compare_landmarks(before, after, map_points(before, field_mm));
}

FieldScore score_field(const CaseTruth& truth, const VectorVolume& field_mm) {
  FieldScore s;
  s.vessel = compare_landmarks(truth.vessel_before_mm, truth.vessel_after_mm, map_points(truth.vessel_before_mm, field_mm));
  s.tumor = compare_landmarks(truth.tumor_before_mm, truth.tumor_after_mm, map_points(truth.tumor_before_mm, field_mm));
  s.structure_before = closest_point_unique_pairing(truth.structure_after_mm, truth.structure_before_mm);
  s.structure_after = closest_point_unique_pairing(truth.structure_after_mm, map_points(truth.structure_before_mm, field_mm));
  return s;
}

DenseFieldScore score_dense_field(const VectorVolume& true_field_mm, const LabelVolume& labels,
                                  const std::vector<int>& brain_labels, const VectorVolume& field_mm) {
  if (labels.size != true_field_mm.size) {
    throw std::invalid_argument("dense field score: the labels and the true field are on grids of different sizes");
  }
  check_voxel_count(field_mm, "the displacement field");
  const VoxelGrid grid(field_mm);
  DenseFieldScore score;
  std::vector<double> after;
  double before_sum = 0;
  for (std::int64_t k = 0; k < labels.size[2]; ++k)
    for (std::int64_t j = 0; j < labels.size[1]; ++j)
      for (std::int64_t i = 0; i < labels.size[0]; ++i) {
        const int label = labels.at(i, j, k);
        if (std::find(brain_labels.begin(), brain_labels.end(), label) == brain_labels.end()) continue;
        const auto& t = true_field_mm.at(i, j, k);
        const Eigen::Vector3d truth(t[0], t[1], t[2]);
        const auto p = labels.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const auto u = sample_trilinear(field_mm, grid, Eigen::Vector3d(p[0], p[1], p[2]));
        score.outside_field += !u;
        before_sum += truth.norm();
        after.push_back((truth - u.value_or(Eigen::Vector3d::Zero())).norm());
      }
  if (after.empty()) throw std::invalid_argument("dense field score: no voxel carries a brain label");
  score.voxels = static_cast<int>(after.size());
  score.before_mean_mm = before_sum / score.voxels;
  double sum = 0;
  for (double a : after) sum += a;
  score.after_mean_mm = sum / score.voxels;
  std::sort(after.begin(), after.end());
  score.after_p95_mm = after[static_cast<std::size_t>(0.95 * static_cast<double>(after.size() - 1))];
  score.after_max_mm = after.back();
  return score;
}

namespace {

// Samples every 0.5 mm along the edges of a skeleton: all of them, and those of the edges
// whose two ends pass `inside` (one sample per 0.5 mm of their length).
void sample_edges(const SkeletonGraph& g, const std::function<bool(const Eigen::Vector3d&)>& inside,
                  std::vector<Eigen::Vector3d>* all, std::vector<Eigen::Vector3d>* counted) {
  const auto point = [](const std::array<double, 3>& p) { return Eigen::Vector3d(p[0], p[1], p[2]); };
  for (const auto& e : g.edges) {
    const Eigen::Vector3d a = point(g.points_ras_mm[e[0]]), b = point(g.points_ras_mm[e[1]]);
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.5)));
    const bool in = inside(a) && inside(b);
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(k) / n);
      all->push_back(p);
      if (in && k < n) counted->push_back(p);
    }
  }
}

// The fraction of `samples` within tolerance_mm of `reference` (0 when either is empty).
double fraction_near(const std::vector<Eigen::Vector3d>& samples, const std::vector<Eigen::Vector3d>& reference,
                     double tolerance_mm) {
  if (samples.empty() || reference.empty()) return 0;
  const PointCloudIndex index(reference);
  int near = 0;
  for (const auto& p : samples) near += (reference[index.k_nearest(p, 1)[0]] - p).norm() <= tolerance_mm;
  return static_cast<double>(near) / static_cast<double>(samples.size());
}

}  // namespace

SkeletonMatch match_skeleton(const SkeletonGraph& truth, const SkeletonGraph& extracted,
                             const std::function<bool(const Eigen::Vector3d&)>& inside, double tolerance_mm) {
  std::vector<Eigen::Vector3d> truth_all, truth_counted, extracted_all, extracted_counted;
  sample_edges(truth, inside, &truth_all, &truth_counted);
  sample_edges(extracted, inside, &extracted_all, &extracted_counted);
  SkeletonMatch m;
  m.true_length_mm = 0.5 * static_cast<double>(truth_counted.size());
  m.extracted_length_mm = 0.5 * static_cast<double>(extracted_counted.size());
  m.recall = fraction_near(truth_counted, extracted_all, tolerance_mm);
  m.precision = fraction_near(extracted_counted, truth_all, tolerance_mm);
  return m;
}

}  // namespace brainshift
