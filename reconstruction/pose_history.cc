#include "reconstruction/pose_history.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace brainshift {
namespace {

using RowMatrix3d = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Eigen::Quaterniond rotation_of(const Matrix4Rows& m) {
  RowMatrix3d r;
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  return Eigen::Quaterniond(Eigen::Matrix3d(r)).normalized();
}

}  // namespace

PoseHistory::PoseHistory(std::size_t capacity) : capacity_(capacity) {
  if (capacity < 2) throw std::invalid_argument("PoseHistory: capacity " + std::to_string(capacity) + " < 2");
}

bool PoseHistory::add(double t_s, const Matrix4Rows& pose) {
  if (!poses_.empty()) {
    if (t_s < poses_.back().t_s) return false;
    if (t_s == poses_.back().t_s) {
      poses_.back().pose = pose;
      return true;
    }
  }
  poses_.push_back({t_s, pose});
  if (poses_.size() > capacity_) poses_.pop_front();
  return true;
}

std::optional<Matrix4Rows> PoseHistory::at(double t_s, double max_gap_s) const {
  if (poses_.empty()) return std::nullopt;
  if (std::abs(t_s - poses_.front().t_s) <= kSameTimeS) return poses_.front().pose;
  if (std::abs(t_s - poses_.back().t_s) <= kSameTimeS) return poses_.back().pose;
  if (!(t_s >= poses_.front().t_s && t_s <= poses_.back().t_s)) return std::nullopt;
  const auto after = std::lower_bound(poses_.begin(), poses_.end(), t_s,
                                      [](const Stamped& p, double t) { return p.t_s < t; });
  if (after->t_s == t_s) return after->pose;
  const Stamped& b = *after;
  const Stamped& a = *(after - 1);
  if (t_s - a.t_s > max_gap_s || b.t_s - t_s > max_gap_s) return std::nullopt;
  const double s = (t_s - a.t_s) / (b.t_s - a.t_s);
  const Eigen::Matrix3d r = rotation_of(a.pose).slerp(s, rotation_of(b.pose)).toRotationMatrix();
  Matrix4Rows out = kIdentity4;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) out[4 * row + col] = r(row, col);
    out[4 * row + 3] = (1 - s) * a.pose[4 * row + 3] + s * b.pose[4 * row + 3];
  }
  return out;
}

}  // namespace brainshift
