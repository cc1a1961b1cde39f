#include "imaging/cut_vessel_centring.h"

#include "imaging/image_grid.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>

namespace brainshift {

namespace {

constexpr int kMinAxisVoxels = 4;
constexpr double kAcrossMin = 0.5;  // |n - (n . t) t|: the normal at least 30 degrees off the vessel

Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

void check(const CutVesselCentringParameters& p) {
  for (const double v : {p.disc_radius_mm, p.axis_radius_mm, p.slab_mm}) {
    if (v > 0 && std::isfinite(v)) continue;
    std::ostringstream s;
    s << "cut vessel centring: disc_radius_mm = " << p.disc_radius_mm << ", axis_radius_mm = " << p.axis_radius_mm
      << ", slab_mm = " << p.slab_mm << " (need all > 0)";
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

std::vector<std::array<double, 3>> centre_cut_vessel_points(const ScalarVolume& doppler, double threshold,
                                                            const std::vector<std::array<double, 3>>& points_ras_mm,
                                                            const std::vector<SweepEdgeSample>& edge,
                                                            const CutVesselCentringParameters& parameters,
                                                            CutVesselCentringReport* report) {
  check(parameters);
  const ImageGrid grid(doppler, "Doppler volume");
  if (edge.size() != points_ras_mm.size()) {
    std::ostringstream s;
    s << "cut vessel centring: " << edge.size() << " edge samples for " << points_ras_mm.size()
      << " points";
    throw std::invalid_argument(s.str());
  }
  const double reach_mm = std::max(parameters.axis_radius_mm, std::hypot(parameters.disc_radius_mm, parameters.slab_mm));
  int half[3];
  for (int c = 0; c < 3; ++c) half[c] = static_cast<int>(std::ceil(reach_mm / grid.spacing_mm()[c]));

  std::vector<std::array<double, 3>> centred = points_ras_mm;
  std::vector<Eigen::Vector3d> mask;  // d_v of the mask voxels within reach
  CutVesselCentringReport r;
  for (std::size_t n = 0; n < points_ras_mm.size(); ++n) {
    const Eigen::Vector3d p = vec(points_ras_mm[n]);
    if (!p.allFinite()) {
      std::ostringstream s;
      s << "cut vessel centring: point " << n << " is not finite";
      throw std::invalid_argument(s.str());
    }
    const Eigen::Vector3d inward = vec(edge[n].inward_ras);
    if (inward.squaredNorm() == 0) continue;
    ++r.cut;
    const std::array<double, 3> index = grid.continuous_index(points_ras_mm[n]);
    std::int64_t centre[3];
    for (int c = 0; c < 3; ++c) centre[c] = std::llround(index[c]);
    mask.clear();
    for (std::int64_t k = centre[2] - half[2]; k <= centre[2] + half[2]; ++k)
      for (std::int64_t j = centre[1] - half[1]; j <= centre[1] + half[1]; ++j)
        for (std::int64_t i = centre[0] - half[0]; i <= centre[0] + half[0]; ++i)
          if (grid.contains(i, j, k) && doppler.at(i, j, k) >= threshold)
            mask.push_back(vec(grid.ras(grid.linear(i, j, k))) - p);

    // t: the principal axis of the mask within axis_radius_mm.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    int count = 0;
    for (const Eigen::Vector3d& d : mask)
      if (d.norm() <= parameters.axis_radius_mm) mean += d, ++count;
    if (count < kMinAxisVoxels) continue;
    mean /= count;
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& d : mask)
      if (d.norm() <= parameters.axis_radius_mm) scatter += (d - mean) * (d - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
    const Eigen::Vector3d t = eigen.eigenvectors().col(2);  // eigenvalues ascending

    const Eigen::Vector3d across = inward - inward.dot(t) * t;
    if (across.norm() < kAcrossMin) continue;
    const Eigen::Vector3d b = t.cross(across.normalized());
    double sum = 0;
    int in_disc = 0;
    for (const Eigen::Vector3d& d : mask) {
      const double along = d.dot(t);
      if (std::abs(along) > parameters.slab_mm || (d - along * t).norm() > parameters.disc_radius_mm) continue;
      sum += d.dot(b);
      ++in_disc;
    }
    if (in_disc == 0) continue;
    const Eigen::Vector3d moved = p + (sum / in_disc) * b;
    for (int c = 0; c < 3; ++c) centred[n][c] = moved[c];
    ++r.moved;
    r.mean_move_mm += std::abs(sum / in_disc);
  }
  if (r.moved > 0) r.mean_move_mm /= r.moved;
  if (report) *report = r;
  return centred;
}

}  // namespace brainshift
