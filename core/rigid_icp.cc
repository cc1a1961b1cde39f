#include "core/rigid_icp.h"

#include "core/spatial_search.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>

namespace brainshift {

Positions RigidTransform::apply(const Positions& p) const {
  Positions out = p * rotation.transpose();
  out.rowwise() += translation_mm.transpose();
  return out;
}

RigidTransform RigidTransform::compose(const RigidTransform& inner) const {
  return {rotation * inner.rotation, rotation * inner.translation_mm + translation_mm};
}

RigidTransform RigidTransform::inverse() const {
  return {rotation.transpose(), -(rotation.transpose() * translation_mm)};
}

RigidTransform fit_rigid(const Positions& source, const Positions& target) {
  const Eigen::RowVector3d cs = source.colwise().mean(), ct = target.colwise().mean();
  const Eigen::Matrix3d cov = (source.rowwise() - cs).transpose() * (target.rowwise() - ct);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  RigidTransform x;
  x.rotation = svd.matrixV() * d * svd.matrixU().transpose();
  x.translation_mm = ct.transpose() - x.rotation * cs.transpose();
  return x;
}

namespace {

struct IcpRun {
  RigidTransform transform;
  double mean_kept_mm = 0;
  int iterations = 0;
};

IcpRun run_ratio(const Positions& source, const ClosestPointFunction& closest, double ratio,
                 const IcpOptions& options, const RigidTransform& initial) {
  const Eigen::Index n = source.rows();
  const Eigen::Index kept = std::max<Eigen::Index>(3, static_cast<Eigen::Index>(std::ceil(ratio * n)));
  IcpRun run{initial, std::numeric_limits<double>::infinity(), 0};
  std::vector<Eigen::Index> order(n);
  Positions target(n, 3);
  std::vector<double> d(n);
  for (run.iterations = 1; run.iterations <= options.max_iterations; ++run.iterations) {
    const Positions moved = run.transform.apply(source);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d q = closest(moved.row(i).transpose());
      target.row(i) = q.transpose();
      d[i] = (moved.row(i).transpose() - q).norm();
    }
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return d[a] < d[b]; });
    Positions src(kept, 3), dst(kept, 3);
    double mean = 0;
    for (Eigen::Index k = 0; k < kept; ++k) {
      src.row(k) = moved.row(order[k]);
      dst.row(k) = target.row(order[k]);
      mean += d[order[k]];
    }
    mean /= kept;
    run.transform = fit_rigid(src, dst).compose(run.transform);
    const bool done = std::abs(run.mean_kept_mm - mean) < options.tolerance_mm;
    run.mean_kept_mm = mean;
    if (done) break;
  }
  run.iterations = std::min(run.iterations, options.max_iterations);
  return run;
}

double mean_closest_distance(const Positions& source, const ClosestPointFunction& closest, const RigidTransform& x) {
  const Positions moved = x.apply(source);
  double sum = 0;
  for (Eigen::Index i = 0; i < moved.rows(); ++i) sum += (moved.row(i).transpose() - closest(moved.row(i).transpose())).norm();
  return sum / moved.rows();
}

}  // namespace

IcpResult trimmed_icp(const Positions& source, const ClosestPointFunction& closest, const IcpOptions& options,
                      const RigidTransform& initial) {
  if (source.rows() < 3) {
    throw std::invalid_argument("rigid ICP needs at least 3 source points, got " + std::to_string(source.rows()));
  }
  if (options.lts_ratios.empty()) throw std::invalid_argument("rigid ICP needs at least one LTS ratio");
  IcpResult best;
  best.mean_distance_all_mm = std::numeric_limits<double>::infinity();
  for (double ratio : options.lts_ratios) {
    if (!(ratio > 0 && ratio <= 1)) {
      throw std::invalid_argument("LTS ratio " + std::to_string(ratio) + " is outside (0, 1]");
    }
    const IcpRun run = run_ratio(source, closest, ratio, options, initial);
    const double all = mean_closest_distance(source, closest, run.transform);
    if (all < best.mean_distance_all_mm) best = {run.transform, ratio, all, run.mean_kept_mm, run.iterations};
  }
  return best;
}

ClosestPointFunction closest_on_curves(const VesselSkeleton& target) {
  target.validate();
  if (target.edges.rows() == 0) throw std::invalid_argument("rigid ICP target curve set has no segment");
  auto index = std::make_shared<SegmentSetIndex>(target.points_mm, target.edges);
  return [index](const Eigen::Vector3d& p) { return index->closest(p).point; };
}

ClosestPointFunction closest_on_surface(const SurfaceMesh& target) {
  target.validate();
  if (target.triangles.rows() == 0) throw std::invalid_argument("rigid ICP target surface has no triangle");
  auto index = std::make_shared<TriangleSetIndex>(target.vertices_mm, target.triangles);
  return [index](const Eigen::Vector3d& p) { return index->closest(p).point; };
}

}  // namespace brainshift
