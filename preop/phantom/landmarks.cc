#include "preop/phantom/landmarks.h"

#include "preop/phantom/label_numbers.h"
#include "preop/phantom/vascular_tree.h"

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

Eigen::Vector3d vec(const std::array<double, 3>& p) { return {p[0], p[1], p[2]}; }

PointList bifurcations_near(const SkeletonGraph& tree, const std::array<double, 3>& centre, const LandmarkOptions& o) {
  const auto degree = node_degrees(tree);
  PointList candidates;
  for (std::size_t n = 0; n < degree.size(); ++n) {
    if (degree[n] >= 3 && distance(tree.points_ras_mm[n], centre) <= o.region_radius_mm) {
      candidates.push_back(tree.points_ras_mm[n]);
    }
  }
  if (candidates.empty()) {
    throw std::runtime_error("landmarks: no vessel bifurcation within " + std::to_string(o.region_radius_mm) +
                             " mm of the craniotomy");
  }
  // Farthest-point sampling from the bifurcation nearest the craniotomy.
  PointList picked;
  std::vector<double> nearest_picked(candidates.size(), std::numeric_limits<double>::infinity());
  std::size_t next = 0;
  for (std::size_t c = 1; c < candidates.size(); ++c) {
    if (distance(candidates[c], centre) < distance(candidates[next], centre)) next = c;
  }
  while (static_cast<int>(picked.size()) < std::min<int>(o.vessel_count, static_cast<int>(candidates.size()))) {
    picked.push_back(candidates[next]);
    double best = -1;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      nearest_picked[c] = std::min(nearest_picked[c], distance(candidates[c], picked.back()));
      if (nearest_picked[c] > best) best = nearest_picked[c], next = c;
    }
  }
  return picked;
}

PointList tumor_surface(const Tumor& tumor, int count) {
  PointList points;
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int n = 0; n < count; ++n) {
    const double z = 1 - 2 * (n + 0.5) / count, r = std::sqrt(1 - z * z), phi = golden * n;
    const std::array<double, 3> d{r * std::cos(phi), r * std::sin(phi), z};
    const double radius = tumor.radius_mm(d);
    points.push_back({tumor.centre_ras_mm[0] + radius * d[0], tumor.centre_ras_mm[1] + radius * d[1],
                      tumor.centre_ras_mm[2] + radius * d[2]});
  }
  return points;
}

PointList sulcus_near(const Anatomy& anatomy, const std::array<double, 3>& centre, double radius_mm) {
  const auto& labels = anatomy.labels;
  const auto& size = labels.size;
  const auto c_ijk = index_of_ras(labels.X_ras_ijk, centre);
  const double h_min = std::min({std::abs(labels.X_ras_ijk[0]) + std::abs(labels.X_ras_ijk[4]) + std::abs(labels.X_ras_ijk[8]),
                                 std::abs(labels.X_ras_ijk[1]) + std::abs(labels.X_ras_ijk[5]) + std::abs(labels.X_ras_ijk[9]),
                                 std::abs(labels.X_ras_ijk[2]) + std::abs(labels.X_ras_ijk[6]) + std::abs(labels.X_ras_ijk[10])});
  const std::int64_t reach = static_cast<std::int64_t>(std::ceil(radius_mm / h_min)) + 1;
  std::array<std::int64_t, 3> lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max<std::int64_t>(0, std::llround(c_ijk[a]) - reach);
    hi[a] = std::min<std::int64_t>(size[a] - 1, std::llround(c_ijk[a]) + reach);
  }
  auto is_csf = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    if (labels.at(i, j, k) != phantom_labels::kBrain) return false;
    if (anatomy.t1.at(i, j, k) >= anatomy.csf_t1_threshold) return false;
    return distance(labels.ras_of_index(double(i), double(j), double(k)), centre) <= radius_mm;
  };
  std::vector<int> component(static_cast<std::size_t>(labels.voxel_count()), -1);
  std::vector<std::int64_t> best, current, stack;
  int next = 0;
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
        if (component[labels.linear_index(i, j, k)] >= 0 || !is_csf(i, j, k)) continue;
        current.clear();
        stack.assign(1, static_cast<std::int64_t>(labels.linear_index(i, j, k)));
        component[stack[0]] = next;
        while (!stack.empty()) {
          const std::int64_t v = stack.back();
          stack.pop_back();
          current.push_back(v);
          const std::int64_t vi = v % size[0], vj = (v / size[0]) % size[1], vk = v / (size[0] * size[1]);
          for (std::int64_t dk = -1; dk <= 1; ++dk) {
            for (std::int64_t dj = -1; dj <= 1; ++dj) {
              for (std::int64_t di = -1; di <= 1; ++di) {
                const std::int64_t ni = vi + di, nj = vj + dj, nk = vk + dk;
                if (ni < lo[0] || nj < lo[1] || nk < lo[2] || ni > hi[0] || nj > hi[1] || nk > hi[2]) continue;
                const std::size_t m = labels.linear_index(ni, nj, nk);
                if (component[m] >= 0 || !is_csf(ni, nj, nk)) continue;
                component[m] = next;
                stack.push_back(static_cast<std::int64_t>(m));
              }
            }
          }
        }
        if (current.size() > best.size()) best = current;
        ++next;
      }
    }
  }
  if (best.empty()) throw std::runtime_error("landmarks: no CSF voxel (sulcus) within " + std::to_string(radius_mm) + " mm of the craniotomy");
  std::sort(best.begin(), best.end());
  PointList points;
  for (std::int64_t v : best) {
    points.push_back(labels.ras_of_index(double(v % size[0]), double((v / size[0]) % size[1]), double(v / (size[0] * size[1]))));
  }
  return points;
}

}  // namespace

Landmarks pick_landmarks(const Anatomy& anatomy, const Tumor& tumor, const SkeletonGraph& tree,
                         const std::array<double, 3>& craniotomy_centre, const LandmarkOptions& o) {
  if (o.vessel_count < 1 || o.tumor_count < 4 || !(o.region_radius_mm > 0)) {
    throw std::invalid_argument("landmark options out of range (vessel count " + std::to_string(o.vessel_count) +
                                ", tumor count " + std::to_string(o.tumor_count) + ", region " +
                                std::to_string(o.region_radius_mm) + " mm)");
  }
  Landmarks l;
  l.vessel = bifurcations_near(tree, craniotomy_centre, o);
  l.tumor = tumor_surface(tumor, o.tumor_count);
  l.structure = sulcus_near(anatomy, craniotomy_centre, o.region_radius_mm);
  return l;
}

double mean_distance_mm(const PointList& a, const PointList& b) {
  if (a.size() != b.size() || a.empty()) {
    throw std::invalid_argument("mean distance of " + std::to_string(a.size()) + " and " + std::to_string(b.size()) +
                                " points");
  }
  double sum = 0;
  for (std::size_t n = 0; n < a.size(); ++n) sum += distance(a[n], b[n]);
  return sum / static_cast<double>(a.size());
}

namespace {

struct Rigid {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
};

// Weighted Kabsch (weights summing to 1): the rotation with det +1 and translation
// minimizing sum w |R p + t - q|^2.
Rigid weighted_kabsch(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
                      const std::vector<double>& w) {
  Eigen::Vector3d cp = Eigen::Vector3d::Zero(), cq = Eigen::Vector3d::Zero();
  for (std::size_t n = 0; n < p.size(); ++n) cp += w[n] * p[n], cq += w[n] * q[n];
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t n = 0; n < p.size(); ++n) cov += w[n] * (q[n] - cq) * (p[n] - cp).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  const Eigen::Matrix3d r = svd.matrixU() * d * svd.matrixV().transpose();
  return {r, cq - r * cp};
}

double residual_mm(const Rigid& rigid, const PointList& before, const PointList& after) {
  double sum = 0;
  for (std::size_t n = 0; n < before.size(); ++n) sum += (rigid.r * vec(before[n]) + rigid.t - vec(after[n])).norm();
  return sum / static_cast<double>(before.size());
}

}  // namespace

RigidFloor rigid_floor(const PointList& vb, const PointList& va, const PointList& tb, const PointList& ta) {
  RigidFloor f;
  f.initial_vessel_mm = mean_distance_mm(vb, va);
  f.initial_tumor_mm = mean_distance_mm(tb, ta);
  if (vb.size() < 3) throw std::invalid_argument("rigid floor: " + std::to_string(vb.size()) + " vessel landmarks (3 needed)");
  std::vector<Eigen::Vector3d> p, q;
  std::vector<double> w;
  for (std::size_t n = 0; n < vb.size(); ++n) p.push_back(vec(vb[n])), q.push_back(vec(va[n])), w.push_back(1.0 / vb.size());
  const Rigid vessel_fit = weighted_kabsch(p, q, w);
  f.best_rigid_vessel_mm = residual_mm(vessel_fit, vb, va);
  f.best_rigid_tumor_mm = residual_mm(vessel_fit, tb, ta);
  for (double& x : w) x *= 0.5;
  for (std::size_t n = 0; n < tb.size(); ++n) p.push_back(vec(tb[n])), q.push_back(vec(ta[n])), w.push_back(0.5 / tb.size());
  f.joint_rigid_tumor_mm = residual_mm(weighted_kabsch(p, q, w), tb, ta);
  return f;
}

}  // namespace brainshift
