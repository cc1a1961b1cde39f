#include "core/smoothing_spline.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

// Clamped cubic knot vector on [0, length] with `segments` uniform pieces:
// 0 0 0 0 h 2h ... (segments - 1) h length length length length.
std::vector<double> clamped_knots(double length, int segments) {
  std::vector<double> t(static_cast<std::size_t>(segments + 7), 0.0);
  for (int s = 1; s < segments; ++s) t[static_cast<std::size_t>(s + 3)] = length * s / segments;
  for (int r = 0; r < 4; ++r) t[static_cast<std::size_t>(segments + 3 + r)] = length;
  return t;
}

// The 4 non-zero cubic basis functions at u (Cox-de Boor, Piegl & Tiller A2.2): weights
// of control points span - 3 .. span.
int basis(const std::vector<double>& t, int control_count, double u, std::array<double, 4>& N) {
  int span = 3;
  while (span < control_count - 1 && u >= t[static_cast<std::size_t>(span + 1)]) ++span;
  std::array<double, 4> left{}, right{};
  N[0] = 1.0;
  for (int j = 1; j <= 3; ++j) {
    left[j] = u - t[static_cast<std::size_t>(span + 1 - j)];
    right[j] = t[static_cast<std::size_t>(span + j)] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      const double temp = N[r] / (right[r + 1] + left[j - r]);
      N[r] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    N[j] = saved;
  }
  return span;
}

}  // namespace

ResampledCurve smooth_and_resample(const std::vector<std::array<double, 3>>& points_mm, double sampling_mm,
                                   const SmoothingSplineParameters& parameters) {
  std::ostringstream problem;
  if (points_mm.size() < 2) problem << points_mm.size() << " points (need >= 2); ";
  if (!(sampling_mm > 0)) problem << "sampling_mm = " << sampling_mm << " (need > 0); ";
  if (!(parameters.knot_spacing_mm > 0)) problem << "knot_spacing_mm = " << parameters.knot_spacing_mm << " (need > 0); ";
  if (!(parameters.penalty > 0)) problem << "penalty = " << parameters.penalty << " (need > 0); ";
  for (const auto& p : points_mm)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      problem << "non-finite point; ";
      break;
    }
  if (!problem.str().empty()) throw std::invalid_argument("smooth_and_resample: " + problem.str());

  const int N = static_cast<int>(points_mm.size());
  std::vector<double> u(static_cast<std::size_t>(N), 0.0);
  for (int i = 1; i < N; ++i) {
    const auto& a = points_mm[static_cast<std::size_t>(i - 1)];
    const auto& b = points_mm[static_cast<std::size_t>(i)];
    u[static_cast<std::size_t>(i)] =
        u[static_cast<std::size_t>(i - 1)] + std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
  }
  const double length = u.back();
  const std::array<double, 3> first = points_mm.front(), last = points_mm.back();
  ResampledCurve curve;
  if (!(length > 0)) {  // all points coincide
    curve.points_mm = {first, last};
    curve.input_arc_mm = {0.0, 0.0};
    return curve;
  }

  const int segments = std::max(1, static_cast<int>(std::ceil(length / parameters.knot_spacing_mm)));
  const int M = segments + 3;
  const std::vector<double> t = clamped_knots(length, segments);

  // Normal equations A c = b over all M control points, then the two end points fixed.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(M, M);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(M, 3);
  std::array<double, 4> w{};
  for (int i = 0; i < N; ++i) {
    const int span = basis(t, M, u[static_cast<std::size_t>(i)], w);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) A(span - 3 + r, span - 3 + c) += w[r] * w[c];
      for (int d = 0; d < 3; ++d) b(span - 3 + r, d) += w[r] * points_mm[static_cast<std::size_t>(i)][d];
    }
  }
  const double lambda = parameters.penalty * N / M;
  const double stencil[3] = {1, -2, 1};
  for (int j = 1; j + 1 < M; ++j)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(j - 1 + r, j - 1 + c) += lambda * stencil[r] * stencil[c];

  Eigen::MatrixXd control(M, 3);
  for (int d = 0; d < 3; ++d) {
    control(0, d) = first[d];
    control(M - 1, d) = last[d];
  }
  const int interior = M - 2;
  const Eigen::MatrixXd rhs = b.middleRows(1, interior) - A.block(1, 0, interior, 1) * control.row(0) -
                              A.block(1, M - 1, interior, 1) * control.row(M - 1);
  control.middleRows(1, interior) = A.block(1, 1, interior, interior).ldlt().solve(rhs);

  auto evaluate = [&](double s) {
    const int span = basis(t, M, s, w);
    std::array<double, 3> p{0, 0, 0};
    for (int r = 0; r < 4; ++r)
      for (int d = 0; d < 3; ++d) p[d] += w[r] * control(span - 3 + r, d);
    return p;
  };

  // Arc length of the fitted curve on a dense table of u (>= 8 samples per output step).
  const int dense = std::max(16, static_cast<int>(std::ceil(8 * length / sampling_mm)));
  std::vector<double> table_u(static_cast<std::size_t>(dense + 1)), table_s(static_cast<std::size_t>(dense + 1), 0.0);
  std::array<double, 3> previous = first;
  for (int q = 0; q <= dense; ++q) {
    table_u[static_cast<std::size_t>(q)] = length * q / dense;
    const auto p = evaluate(table_u[static_cast<std::size_t>(q)]);
    if (q > 0) {
      table_s[static_cast<std::size_t>(q)] =
          table_s[static_cast<std::size_t>(q - 1)] +
          std::sqrt((p[0] - previous[0]) * (p[0] - previous[0]) + (p[1] - previous[1]) * (p[1] - previous[1]) + (p[2] - previous[2]) * (p[2] - previous[2]));
    }
    previous = p;
  }
  const double curve_length = table_s.back();
  const int pieces = std::max(1, static_cast<int>(std::lround(curve_length / sampling_mm)));
  curve.points_mm.reserve(static_cast<std::size_t>(pieces + 1));
  curve.input_arc_mm.reserve(static_cast<std::size_t>(pieces + 1));
  std::size_t q = 0;
  for (int k = 0; k <= pieces; ++k) {
    if (k == 0 || k == pieces) {
      curve.points_mm.push_back(k == 0 ? first : last);
      curve.input_arc_mm.push_back(k == 0 ? 0.0 : length);
      continue;
    }
    const double s = curve_length * k / pieces;
    while (q + 1 < table_s.size() && table_s[q + 1] < s) ++q;
    const double span_s = table_s[q + 1] - table_s[q];
    const double f = span_s > 0 ? (s - table_s[q]) / span_s : 0.0;
    const double uk = table_u[q] + f * (table_u[q + 1] - table_u[q]);
    curve.points_mm.push_back(evaluate(uk));
    curve.input_arc_mm.push_back(uk);
  }
  return curve;
}

}  // namespace brainshift
