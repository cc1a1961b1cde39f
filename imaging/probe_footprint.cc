// Eigen translation unit (k-d tree, plane fit): no ITK header here (DESIGN.md section 3).
#include "imaging/probe_footprint.h"

#include "core/point_decimation.h"
#include "core/spatial_search.h"
#include "imaging/intensity_threshold.h"
#include "imaging/image_grid.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

void check_options(const FootprintOptions& o) {
  std::ostringstream problem;
  if (o.threshold && !std::isfinite(*o.threshold)) problem << "threshold = " << *o.threshold << "; ";
  if (o.probe_origin_ras_mm)
    for (int d = 0; d < 3; ++d)
      if (!std::isfinite((*o.probe_origin_ras_mm)[d])) problem << "probe_origin_ras_mm[" << d << "] = " << (*o.probe_origin_ras_mm)[d] << "; ";
  if (!(o.sample_spacing_mm > 0) || !std::isfinite(o.sample_spacing_mm))
    problem << "sample_spacing_mm = " << o.sample_spacing_mm << " (need > 0); ";
  if (!(o.join_distance_mm > o.sample_spacing_mm) || !std::isfinite(o.join_distance_mm))
    problem << "join_distance_mm = " << o.join_distance_mm << " (need > sample_spacing_mm = " << o.sample_spacing_mm << "); ";
  if (!problem.str().empty()) throw std::invalid_argument("footprint options: " + problem.str());
}

}  // namespace

FootprintResult extract_probe_footprint(const ScalarVolume& bmode, const FootprintOptions& options) {
  check_options(options);
  const ImageGrid grid(bmode, "B-mode volume");
  const auto& X = bmode.X_ras_ijk;
  const auto& s = grid.spacing_mm();
  std::array<std::array<double, 3>, 3> unit{};  // RAS unit vector of each index axis
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) unit[c][r] = X[4 * r + c] / s[c];

  // Steps 1-2: boundary voxels, candidates among them, and the centroid of the region.
  const auto& n = bmode.size;
  std::vector<std::int64_t> candidates;
  std::vector<float> values;
  FootprintResult result;
  std::int64_t inside = 0;
  double centroid_index[3] = {0, 0, 0};
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const std::size_t at = bmode.linear_index(i, j, k);
        const float x = bmode.voxels[at];
        if (!std::isfinite(x)) {
          std::ostringstream m;
          m << "B-mode volume: voxel " << at << " is " << x;
          throw std::invalid_argument(m.str());
        }
        if (!(x > 0)) continue;
        ++inside;
        centroid_index[0] += static_cast<double>(i);
        centroid_index[1] += static_cast<double>(j);
        centroid_index[2] += static_cast<double>(k);
        const std::int64_t ijk[3] = {i, j, k};
        std::array<double, 3> outward{0, 0, 0};
        bool boundary = false;
        for (int c = 0; c < 3; ++c)
          for (int sign = -1; sign <= 1; sign += 2) {
            const std::int64_t m = ijk[c] + sign;
            bool missing = m < 0 || m >= n[c];
            if (!missing) {
              std::int64_t q[3] = {i, j, k};
              q[c] = m;
              missing = !(bmode.voxels[bmode.linear_index(q[0], q[1], q[2])] > 0);
            }
            if (!missing) continue;
            boundary = true;
            for (int r = 0; r < 3; ++r) outward[r] += sign * unit[c][r];
          }
        if (!boundary) continue;
        ++result.boundary_voxels;
        if (options.probe_origin_ras_mm) {
          const auto p = grid.ras(static_cast<std::int64_t>(at));
          const auto& o = *options.probe_origin_ras_mm;
          if (outward[0] * (o[0] - p[0]) + outward[1] * (o[1] - p[1]) + outward[2] * (o[2] - p[2]) <= 0) continue;
        }
        candidates.push_back(static_cast<std::int64_t>(at));
        values.push_back(x);
      }
  if (inside == 0) {
    std::ostringstream m;
    m << "B-mode volume: empty (none of its " << bmode.voxels.size() << " voxels is > 0)";
    throw std::invalid_argument(m.str());
  }
  result.candidate_voxels = static_cast<std::int64_t>(candidates.size());
  auto context = [&] {
    std::ostringstream m;
    m << " (" << result.boundary_voxels << " boundary voxels, " << result.candidate_voxels << " facing the probe side, "
      << result.bright_voxels << " >= " << (result.automatic ? "automatic" : "operator") << " threshold "
      << result.threshold << ", " << result.samples << " samples, " << result.components << " components)";
    return m.str();
  };
  result.automatic = !options.threshold.has_value();
  if (candidates.empty()) throw std::runtime_error("no probe footprint found: no boundary voxel faces the probe" + context());

  // Step 3.
  if (options.threshold) {
    result.threshold = *options.threshold;
  } else {
    try {
      result.threshold = otsu_threshold(values, "B-mode boundary voxels");
    } catch (const std::invalid_argument&) {
      result.threshold = values.front();  // a uniform boundary: all of it is bright
    }
  }
  std::vector<std::array<double, 3>> bright;
  for (std::size_t c = 0; c < candidates.size(); ++c)
    if (values[c] >= result.threshold) bright.push_back(grid.ras(candidates[c]));
  result.bright_voxels = static_cast<std::int64_t>(bright.size());
  if (bright.empty()) throw std::runtime_error("no probe footprint found: no boundary voxel reaches the threshold" + context());

  // Step 4.
  const std::vector<int> kept = decimate_points(bright, options.sample_spacing_mm);
  result.samples = static_cast<int>(kept.size());
  std::vector<Eigen::Vector3d> samples;
  samples.reserve(kept.size());
  for (int q : kept) {
    const auto& p = bright[static_cast<std::size_t>(q)];
    samples.emplace_back(p[0], p[1], p[2]);
  }

  // Step 5: components of the close-point graph (union-find).
  const PointCloudIndex index(samples);
  std::vector<int> root(samples.size());
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int a) {
    while (root[static_cast<std::size_t>(a)] != a) a = root[static_cast<std::size_t>(a)] = root[static_cast<std::size_t>(root[static_cast<std::size_t>(a)])];
    return a;
  };
  for (int a = 0; a < static_cast<int>(samples.size()); ++a)
    for (int b : index.within(samples[static_cast<std::size_t>(a)], options.join_distance_mm)) {
      const int ra = find(a), rb = find(b);
      if (ra != rb) root[static_cast<std::size_t>(std::max(ra, rb))] = std::min(ra, rb);
    }
  std::vector<int> size(samples.size(), 0);
  for (int a = 0; a < static_cast<int>(samples.size()); ++a) ++size[static_cast<std::size_t>(find(a))];
  int best = -1;  // roots are the lowest index of their component: scan order breaks ties
  for (int a = 0; a < static_cast<int>(samples.size()); ++a) {
    if (find(a) != a) continue;
    ++result.components;
    if (best < 0 || size[static_cast<std::size_t>(a)] > size[static_cast<std::size_t>(best)]) best = a;
  }
  if (size[static_cast<std::size_t>(best)] < 3)
    throw std::runtime_error("no probe footprint found: the largest bright boundary patch has fewer than 3 samples" + context());

  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int a = 0; a < static_cast<int>(samples.size()); ++a)
    if (find(a) == best) {
      result.points_ras_mm.push_back({samples[static_cast<std::size_t>(a)].x(), samples[static_cast<std::size_t>(a)].y(),
                                      samples[static_cast<std::size_t>(a)].z()});
      mean += samples[static_cast<std::size_t>(a)];
    }
  mean /= static_cast<double>(result.points_ras_mm.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : result.points_ras_mm) {
    const Eigen::Vector3d d = Eigen::Vector3d(p[0], p[1], p[2]) - mean;
    covariance += d * d.transpose();
  }
  Eigen::Vector3d normal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvectors().col(0);
  const auto c = bmode.ras_of_index(centroid_index[0] / static_cast<double>(inside), centroid_index[1] / static_cast<double>(inside),
                                    centroid_index[2] / static_cast<double>(inside));
  if (normal.dot(Eigen::Vector3d(c[0], c[1], c[2]) - mean) < 0) normal = -normal;
  result.beam_direction_ras = {normal.x(), normal.y(), normal.z()};
  return result;
}

}  // namespace brainshift
