// Cubic smoothing B-spline through a 3D polyline, resampled at equal arc length: the
// branch smoothing of the vessel skeleton (Morin et al. 2017 §5.1.5, "each branch is
// smoothed and re-sampled using B-splines"). Millimetres, any frame (the caller's).
//
// Fit: a clamped cubic B-spline with uniform knots in the chord-length parameter u of
// the input (knot spacing ~knot_spacing_mm), control points c_0..c_{M-1}, minimising
//   sum_i |f(u_i) - y_i|^2 + penalty * (N / M) * sum_j |c_{j-1} - 2 c_j + c_{j+1}|^2
// (a P-spline; the N / M factor makes `penalty` independent of the point density) with
// c_0 = y_0 and c_{M-1} = y_{N-1} fixed: the curve ends exactly at the polyline's ends,
// so branches sharing a junction stay joined. Then the curve is cut into
// n = max(1, round(length / sampling_mm)) pieces of equal arc length.
// Plain interface (no Eigen in this header): ITK-side code may include it.
#pragma once

#include <array>
#include <vector>

namespace brainshift {

struct SmoothingSplineParameters {
  double knot_spacing_mm = 2.0;  // distance between knots along the curve, mm; > 0
  double penalty = 1.0;          // weight of the second-difference penalty, dimensionless; > 0
};

struct ResampledCurve {
  std::vector<std::array<double, 3>> points_mm;  // #S >= 2, first and last = input ends
  std::vector<double> input_arc_mm;              // #S, chord-length parameter u of each sample
};

// points_mm: #N >= 2 polyline vertices. Throws std::invalid_argument on fewer than two
// points, a non-positive sampling or parameter, or non-finite coordinates.
ResampledCurve smooth_and_resample(const std::vector<std::array<double, 3>>& points_mm, double sampling_mm,
                                   const SmoothingSplineParameters& parameters);

}  // namespace brainshift
