#include "imaging/doppler_mask_centring.h"

#include "imaging/image_grid.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace brainshift {

namespace {

constexpr int kMinAxisVoxels = 4;
constexpr double kAcrossMin = 0.5;  // |n - (n . t) t|: the normal at least 30 degrees off the vessel

Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

void check(const DopplerMaskCentringParameters& p) {
  const auto finite_at_least = [](double v, double low, bool open) { return std::isfinite(v) && (open ? v > low : v >= low); };
  if (finite_at_least(p.whole_radius_mm, 0, false) && finite_at_least(p.cut_radius_mm, 0, false) &&
      finite_at_least(p.axis_radius_mm, 0, true) && finite_at_least(p.slab_mm, 0, true))
    return;
  std::ostringstream s;
  s << "Doppler mask centring: whole_radius_mm = " << p.whole_radius_mm << ", cut_radius_mm = " << p.cut_radius_mm
    << ", axis_radius_mm = " << p.axis_radius_mm << ", slab_mm = " << p.slab_mm
    << " (need both radii >= 0, the axis radius and the slab > 0)";
  throw std::invalid_argument(s.str());
}

// The principal axis of the mask offsets within radius_mm (unit), or 0 with too few.
Eigen::Vector3d principal_axis(const std::vector<Eigen::Vector3d>& mask, double radius_mm) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int count = 0;
  for (const Eigen::Vector3d& d : mask)
    if (d.norm() <= radius_mm) mean += d, ++count;
  if (count < kMinAxisVoxels) return Eigen::Vector3d::Zero();
  mean /= count;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& d : mask)
    if (d.norm() <= radius_mm) scatter += (d - mean) * (d - mean).transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(2);  // eigenvalues ascending
}

// The mean of the mask's cross-section D(radius_mm) normal to t; nullopt when empty.
std::optional<Eigen::Vector3d> cross_section_middle(const std::vector<Eigen::Vector3d>& mask, const Eigen::Vector3d& t,
                                                    double radius_mm, double slab_mm) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (const Eigen::Vector3d& d : mask) {
    const double along = d.dot(t);
    const Eigen::Vector3d across = d - along * t;
    if (std::abs(along) > slab_mm || across.norm() > radius_mm) continue;
    sum += across;
    ++count;
  }
  if (count == 0) return std::nullopt;
  return sum / count;
}

}  // namespace

std::vector<std::array<double, 3>> centre_on_doppler_mask(const ScalarVolume& doppler, double threshold,
                                                          const std::vector<std::array<double, 3>>& points_ras_mm,
                                                          const std::vector<SweepEdgeSample>& edge,
                                                          const DopplerMaskCentringParameters& parameters,
                                                          DopplerMaskCentringReport* report) {
  check(parameters);
  const ImageGrid grid(doppler, "Doppler volume");
  if (edge.size() != points_ras_mm.size()) {
    std::ostringstream s;
    s << "Doppler mask centring: " << edge.size() << " edge samples for " << points_ras_mm.size() << " points";
    throw std::invalid_argument(s.str());
  }
  const double widest_mm = std::max(parameters.whole_radius_mm, parameters.cut_radius_mm);
  const double reach_mm = std::max(parameters.axis_radius_mm, std::hypot(widest_mm, parameters.slab_mm));
  int half[3];
  for (int c = 0; c < 3; ++c) half[c] = static_cast<int>(std::ceil(reach_mm / grid.spacing_mm()[c]));

  std::vector<std::array<double, 3>> centred = points_ras_mm;
  std::vector<Eigen::Vector3d> mask;  // d_v of the mask voxels within reach
  DopplerMaskCentringReport r;
  for (std::size_t n = 0; n < points_ras_mm.size(); ++n) {
    const Eigen::Vector3d p = vec(points_ras_mm[n]);
    if (!p.allFinite()) {
      std::ostringstream s;
      s << "Doppler mask centring: point " << n << " is not finite";
      throw std::invalid_argument(s.str());
    }
    const Eigen::Vector3d inward = vec(edge[n].inward_ras);
    const bool cut = inward.squaredNorm() != 0;
    ++(cut ? r.cut : r.whole);
    const double radius_mm = cut ? parameters.cut_radius_mm : parameters.whole_radius_mm;
    if (!(radius_mm > 0)) continue;
    const std::array<double, 3> index = grid.continuous_index(points_ras_mm[n]);
    std::int64_t centre[3];
    for (int c = 0; c < 3; ++c) centre[c] = std::llround(index[c]);
    mask.clear();
    for (std::int64_t k = centre[2] - half[2]; k <= centre[2] + half[2]; ++k)
      for (std::int64_t j = centre[1] - half[1]; j <= centre[1] + half[1]; ++j)
        for (std::int64_t i = centre[0] - half[0]; i <= centre[0] + half[0]; ++i)
          if (grid.contains(i, j, k) && doppler.at(i, j, k) >= threshold)
            mask.push_back(vec(grid.ras(grid.linear(i, j, k))) - p);

    const Eigen::Vector3d t = principal_axis(mask, parameters.axis_radius_mm);
    if (t.squaredNorm() == 0) continue;
    const std::optional<Eigen::Vector3d> middle = cross_section_middle(mask, t, radius_mm, parameters.slab_mm);
    if (!middle) continue;
    Eigen::Vector3d move = *middle;
    if (cut) {
      const Eigen::Vector3d across = inward - inward.dot(t) * t;
      if (across.norm() < kAcrossMin) continue;
      const Eigen::Vector3d b = t.cross(across.normalized());
      move = middle->dot(b) * b;
    }
    for (int c = 0; c < 3; ++c) centred[n][c] = p[c] + move[c];
    if (cut) {
      ++r.cut_moved;
      r.cut_mean_move_mm += move.norm();
    } else {
      ++r.whole_moved;
      r.whole_mean_move_mm += move.norm();
    }
  }
  if (r.cut_moved > 0) r.cut_mean_move_mm /= r.cut_moved;
  if (r.whole_moved > 0) r.whole_mean_move_mm /= r.whole_moved;
  if (report) *report = r;
  return centred;
}

}  // namespace brainshift
