#include "reconstruction/volume_reconstruction.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

using RowMatrix4d = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;

RowMatrix4d matrix_of(const Matrix4Rows& m) { return Eigen::Map<const RowMatrix4d>(m.data()); }

// Pixel (c, r, 0, 1) -> RAS mm.
RowMatrix4d image_to_ras(const TrackedFrame& frame, const Matrix4Rows& reference_to_ras) {
  return matrix_of(reference_to_ras) * matrix_of(frame.image_to_reference_mm);
}

Eigen::Vector3d pixel_ras(const RowMatrix4d& image_to_ras_mm, double c, double r) {
  return (image_to_ras_mm * Eigen::Vector4d(c, r, 0, 1)).head<3>();
}

void validate(const ReconstructionOptions& o) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("reconstruction: " + what); };
  if (!(o.spacing_mm > 0)) fail("spacing " + std::to_string(o.spacing_mm) + " mm is not > 0");
  if (o.hole_fill_radius_voxels < 0) fail("hole-filling radius " + std::to_string(o.hole_fill_radius_voxels) + " < 0");
  if (!(o.hole_fill_min_fraction > 0 && o.hole_fill_min_fraction <= 1)) {
    fail("hole-filling fraction " + std::to_string(o.hole_fill_min_fraction) + " is outside (0, 1]");
  }
  if (o.min_frames < 1) fail("min_frames " + std::to_string(o.min_frames) + " < 1");
  if (!(o.min_sweep_length_mm >= 0)) fail("min_sweep_length " + std::to_string(o.min_sweep_length_mm) + " mm < 0");
  if (o.max_voxels < 1) fail("max_voxels " + std::to_string(o.max_voxels) + " < 1");
}

}  // namespace

std::vector<int> usable_frames(const std::vector<TrackedFrame>& frames, const ReconstructionOptions& options,
                               ReconstructionReport* report) {
  validate(options);
  ReconstructionReport r;
  r.frames = static_cast<int>(frames.size());
  std::vector<int> used;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const TrackedFrame& frame = frames[f];
    if (frame.columns < 1 || frame.rows < 1 ||
        frame.pixels.size() != static_cast<std::size_t>(frame.columns) * static_cast<std::size_t>(frame.rows)) {
      throw std::invalid_argument("reconstruction: frame " + std::to_string(f) + " has " +
                                  std::to_string(frame.pixels.size()) + " pixels for " + std::to_string(frame.columns) +
                                  " x " + std::to_string(frame.rows));
    }
    if (frame.columns != frames.front().columns || frame.rows != frames.front().rows) {
      throw std::invalid_argument("reconstruction: frame " + std::to_string(f) + " is " + std::to_string(frame.columns) +
                                  " x " + std::to_string(frame.rows) + " pixels, frame 0 " +
                                  std::to_string(frames.front().columns) + " x " + std::to_string(frames.front().rows));
    }
    if (!frame.pose_valid) {
      ++r.skipped_invalid_pose;
      continue;
    }
    if (!used.empty()) {
      const TrackedFrame& last = frames[static_cast<std::size_t>(used.back())];
      if (frame.timestamp_s < last.timestamp_s) {
        ++r.skipped_out_of_order;
        continue;
      }
      if (frame.timestamp_s == last.timestamp_s ||
          (frame.image_to_reference_mm == last.image_to_reference_mm && frame.pixels == last.pixels)) {
        ++r.skipped_duplicate;
        continue;
      }
    }
    used.push_back(static_cast<int>(f));
  }
  r.frames_used = static_cast<int>(used.size());
  if (report) *report = r;
  if (used.empty()) {
    throw std::invalid_argument("reconstruction: no frame with a valid pose (" + std::to_string(frames.size()) +
                                " frames, " + std::to_string(r.skipped_invalid_pose) + " with an invalid pose)");
  }
  if (r.frames_used < options.min_frames) {
    throw std::invalid_argument("reconstruction: " + std::to_string(r.frames_used) + " usable frames (" +
                                std::to_string(r.skipped_invalid_pose) + " invalid poses, " +
                                std::to_string(r.skipped_duplicate) + " duplicates, " +
                                std::to_string(r.skipped_out_of_order) + " out of time order skipped); at least " +
                                std::to_string(options.min_frames) + " are needed");
  }
  // The sweep's extent: the largest distance between two frame centres.
  std::vector<Eigen::Vector3d> centres;
  for (int f : used) {
    const TrackedFrame& frame = frames[static_cast<std::size_t>(f)];
    centres.push_back(pixel_ras(matrix_of(frame.image_to_reference_mm), 0.5 * (frame.columns - 1), 0.5 * (frame.rows - 1)));
  }
  for (std::size_t a = 0; a < centres.size(); ++a)
    for (std::size_t b = a + 1; b < centres.size(); ++b) r.sweep_length_mm = std::max(r.sweep_length_mm, (centres[a] - centres[b]).norm());
  if (report) *report = r;
  if (r.sweep_length_mm < options.min_sweep_length_mm) {
    throw std::invalid_argument("reconstruction: the sweep spans " + std::to_string(r.sweep_length_mm) +
                                " mm between frame centres; at least " + std::to_string(options.min_sweep_length_mm) +
                                " mm are needed");
  }
  return used;
}

ScalarVolume sweep_grid(const std::vector<TrackedFrame>& frames, const std::vector<int>& used,
                        const Matrix4Rows& reference_to_ras, const ReconstructionOptions& options) {
  validate(options);
  if (used.empty()) throw std::invalid_argument("reconstruction: no frame to make a grid for");
  // Axes (right-handed): i the middle frame's column direction u, k its row direction w
  // made orthogonal to u (the depth: row 0 is at the transducer), j = w x u (the sweep).
  const TrackedFrame& middle = frames[static_cast<std::size_t>(used[used.size() / 2])];
  const RowMatrix4d m = image_to_ras(middle, reference_to_ras);
  const Eigen::Vector3d u = m.block<3, 1>(0, 0).normalized();
  const Eigen::Vector3d w = (m.block<3, 1>(0, 1) - u.dot(m.block<3, 1>(0, 1)) * u).normalized();
  if (!u.allFinite() || !w.allFinite()) {
    throw std::invalid_argument("reconstruction: the middle frame's image axes are degenerate (ImageToReference)");
  }
  const Eigen::Vector3d across = w.cross(u);
  Eigen::Matrix3d axes;
  axes.col(0) = u;
  axes.col(1) = across;
  axes.col(2) = w;
  Eigen::Vector3d low = Eigen::Vector3d::Constant(HUGE_VAL), high = Eigen::Vector3d::Constant(-HUGE_VAL);
  for (int f : used) {
    const TrackedFrame& frame = frames[static_cast<std::size_t>(f)];
    const RowMatrix4d fm = image_to_ras(frame, reference_to_ras);
    for (const auto& [c, r] : {std::pair{0.0, 0.0}, std::pair{frame.columns - 1.0, 0.0}, std::pair{0.0, frame.rows - 1.0},
                               std::pair{frame.columns - 1.0, frame.rows - 1.0}}) {
      const Eigen::Vector3d q = axes.transpose() * pixel_ras(fm, c, r);
      low = low.cwiseMin(q);
      high = high.cwiseMax(q);
    }
  }
  std::array<std::int64_t, 3> size{};
  for (int d = 0; d < 3; ++d) size[d] = static_cast<std::int64_t>(std::floor((high[d] - low[d]) / options.spacing_mm)) + 1;
  const double voxels = static_cast<double>(size[0]) * static_cast<double>(size[1]) * static_cast<double>(size[2]);
  if (voxels > static_cast<double>(options.max_voxels)) {
    throw std::invalid_argument("reconstruction: the sweep's grid would be " + std::to_string(size[0]) + " x " +
                                std::to_string(size[1]) + " x " + std::to_string(size[2]) + " voxels at " +
                                std::to_string(options.spacing_mm) + " mm, more than max_voxels = " +
                                std::to_string(options.max_voxels));
  }
  Matrix4Rows X{};
  const Eigen::Matrix3d scaled = axes * options.spacing_mm;
  const Eigen::Vector3d origin = axes * low;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) X[4 * row + col] = scaled(row, col);
    X[4 * row + 3] = origin[row];
  }
  X[15] = 1;
  return make_volume<float>(size, X, 0.0f);
}

ScalarVolume reconstruct_on_grid(const std::vector<TrackedFrame>& frames, const std::vector<int>& used,
                                 const Matrix4Rows& reference_to_ras, const ScalarVolume& grid,
                                 Compounding compounding, const ReconstructionOptions& options,
                                 ReconstructionReport* report) {
  validate(options);
  const std::int64_t nx = grid.size[0], ny = grid.size[1], nz = grid.size[2];
  const std::size_t n = static_cast<std::size_t>(grid.voxel_count());
  std::vector<float> value(n, 0.0f);    // sum (mean) or maximum
  std::vector<std::uint16_t> hits(n, 0);  // saturates: a mean of more than 65535 pixels stays a mean of the first
  const RowMatrix4d ras_to_index = matrix_of(grid.X_ras_ijk).inverse();
  for (int f : used) {
    const TrackedFrame& frame = frames[static_cast<std::size_t>(f)];
    const RowMatrix4d a = ras_to_index * image_to_ras(frame, reference_to_ras);
    const Eigen::Vector3d step = a.block<3, 1>(0, 0);  // index change per column
    for (int r = 0; r < frame.rows; ++r) {
      Eigen::Vector3d p = a.block<3, 1>(0, 1) * r + a.block<3, 1>(0, 3);  // continuous index of pixel (0, r)
      const std::uint8_t* pixel = frame.pixels.data() + static_cast<std::size_t>(r) * frame.columns;
      for (int c = 0; c < frame.columns; ++c, p += step) {
        // Nearest voxel: floor(x + 0.5); the comparisons also reject NaN.
        const double x = p[0] + 0.5, y = p[1] + 0.5, z = p[2] + 0.5;
        if (!(x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz)) continue;
        const std::size_t v = static_cast<std::size_t>(static_cast<std::int64_t>(x) +
                                                       nx * (static_cast<std::int64_t>(y) + ny * static_cast<std::int64_t>(z)));
        const float s = pixel[c];
        if (compounding == Compounding::kMax) {
          value[v] = hits[v] ? std::max(value[v], s) : s;
          hits[v] = 1;
        } else if (hits[v] < 65535) {
          value[v] += s;
          ++hits[v];
        }
      }
    }
  }
  ScalarVolume out = grid;
  out.voxels.assign(n, 0.0f);
  std::int64_t with_data = 0, filled = 0;
  for (std::size_t v = 0; v < n; ++v) {
    if (!hits[v]) continue;
    out.voxels[v] = compounding == Compounding::kMax ? value[v] : value[v] / hits[v];
    ++with_data;
  }
  // Hole filling from the compounded voxels only (a filled hole does not feed another).
  const int r = options.hole_fill_radius_voxels;
  if (r > 0) {
    const double kernel = std::pow(2.0 * r + 1, 3);
    const std::vector<float> compounded = out.voxels;
    for (std::int64_t k = 0; k < nz; ++k) {
      for (std::int64_t j = 0; j < ny; ++j) {
        for (std::int64_t i = 0; i < nx; ++i) {
          const std::size_t v = grid.linear_index(i, j, k);
          if (hits[v]) continue;
          double sum = 0, highest = 0;
          int count = 0;
          for (std::int64_t c = std::max<std::int64_t>(0, k - r); c <= std::min(nz - 1, k + r); ++c)
            for (std::int64_t b = std::max<std::int64_t>(0, j - r); b <= std::min(ny - 1, j + r); ++b)
              for (std::int64_t a = std::max<std::int64_t>(0, i - r); a <= std::min(nx - 1, i + r); ++a) {
                const std::size_t w = grid.linear_index(a, b, c);
                if (!hits[w]) continue;
                sum += compounded[w];
                highest = count ? std::max(highest, static_cast<double>(compounded[w])) : compounded[w];
                ++count;
              }
          if (count >= options.hole_fill_min_fraction * kernel) {
            out.voxels[v] = static_cast<float>(compounding == Compounding::kMax ? highest : sum / count);
            ++filled;
          }
        }
      }
    }
  }
  if (report) {
    report->voxels = grid.voxel_count();
    report->voxels_with_data = with_data;
    report->voxels_hole_filled = filled;
  }
  return out;
}

ScalarVolume reconstruct_volume(const std::vector<TrackedFrame>& frames, const Matrix4Rows& reference_to_ras,
                                Compounding compounding, const ReconstructionOptions& options,
                                ReconstructionReport* report) {
  ReconstructionReport r;
  const std::vector<int> used = usable_frames(frames, options, &r);
  const ScalarVolume grid = sweep_grid(frames, used, reference_to_ras, options);
  ScalarVolume out = reconstruct_on_grid(frames, used, reference_to_ras, grid, compounding, options, &r);
  if (report) *report = r;
  return out;
}

SweepVolumes reconstruct_acquisition(const std::vector<TrackedFrame>& bmode, const std::vector<TrackedFrame>& doppler,
                                     const Matrix4Rows& reference_to_ras, const ReconstructionOptions& options) {
  const auto named = [](const char* channel, const std::invalid_argument& e) {
    const std::string what = e.what();
    const std::string prefix = "reconstruction: ";
    return std::invalid_argument(prefix + channel + " " + (what.starts_with(prefix) ? what.substr(prefix.size()) : what));
  };
  SweepVolumes out;
  std::vector<int> bmode_used, doppler_used;
  try {
    bmode_used = usable_frames(bmode, options, &out.bmode_report);
  } catch (const std::invalid_argument& e) {
    throw named("B-mode", e);
  }
  try {
    doppler_used = usable_frames(doppler, options, &out.doppler_report);
  } catch (const std::invalid_argument& e) {
    throw named("Doppler", e);
  }
  const ScalarVolume grid = sweep_grid(bmode, bmode_used, reference_to_ras, options);
  out.bmode = reconstruct_on_grid(bmode, bmode_used, reference_to_ras, grid, Compounding::kMean, options, &out.bmode_report);
  out.doppler =
      reconstruct_on_grid(doppler, doppler_used, reference_to_ras, grid, Compounding::kMax, options, &out.doppler_report);
  return out;
}

ReconstructionOptions reconstruction_options(const ReconstructionParameters& p) {
  ReconstructionOptions o;
  o.spacing_mm = p.spacing_mm;
  o.hole_fill_radius_voxels = p.hole_fill_radius_voxels;
  o.min_frames = p.min_frames;
  o.min_sweep_length_mm = p.min_sweep_length_mm;
  return o;
}

nlohmann::json report_json(const ReconstructionReport& r) {
  return {{"frames", r.frames},
          {"frames_used", r.frames_used},
          {"skipped_invalid_pose", r.skipped_invalid_pose},
          {"skipped_duplicate", r.skipped_duplicate},
          {"skipped_out_of_order", r.skipped_out_of_order},
          {"sweep_length_mm", r.sweep_length_mm},
          {"voxels", r.voxels},
          {"voxels_with_data", r.voxels_with_data},
          {"voxels_hole_filled", r.voxels_hole_filled}};
}

}  // namespace brainshift
