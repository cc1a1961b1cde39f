#include "imaging/mra_vessels.h"

#include "imaging/intensity_threshold.h"
#include "imaging/image_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

std::string box_text(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  std::ostringstream s;
  s << "[" << lo[0] << ", " << hi[0] << "] x [" << lo[1] << ", " << hi[1] << "] x [" << lo[2] << ", " << hi[2] << "] mm";
  return s.str();
}

// RAS bounding box of points.
void bounds(const std::array<std::array<double, 3>, 8>& corners, std::array<double, 3>& lo, std::array<double, 3>& hi) {
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  for (const auto& c : corners)
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], c[d]);
      hi[d] = std::max(hi[d], c[d]);
    }
}

// Step 1: the crop as its own volume (geometry shifted to the first kept voxel).
ScalarVolume crop(const ScalarVolume& mra, const ImageGrid& grid, const MraExtractionOptions& o) {
  std::ostringstream problem;
  for (int d = 0; d < 3; ++d) {
    if (!std::isfinite(o.crop_centre_ras_mm[d])) problem << "crop_centre_ras_mm[" << d << "] = " << o.crop_centre_ras_mm[d] << "; ";
    if (!(o.crop_half_extent_mm[d] > 0) || !std::isfinite(o.crop_half_extent_mm[d]))
      problem << "crop_half_extent_mm[" << d << "] = " << o.crop_half_extent_mm[d] << " (need > 0); ";
  }
  if (!problem.str().empty()) throw std::invalid_argument("MRA crop: " + problem.str());

  std::array<std::array<double, 3>, 8> box_index{}, volume_ras{};
  for (int c = 0; c < 8; ++c) {
    std::array<double, 3> p{};
    for (int d = 0; d < 3; ++d) p[d] = o.crop_centre_ras_mm[d] + ((c >> d) & 1 ? 1 : -1) * o.crop_half_extent_mm[d];
    box_index[static_cast<std::size_t>(c)] = grid.continuous_index(p);
    volume_ras[static_cast<std::size_t>(c)] =
        mra.ras_of_index((c & 1) ? mra.size[0] - 0.5 : -0.5, (c & 2) ? mra.size[1] - 0.5 : -0.5, (c & 4) ? mra.size[2] - 0.5 : -0.5);
  }
  std::array<double, 3> index_lo{}, index_hi{};
  bounds(box_index, index_lo, index_hi);
  std::array<std::int64_t, 3> first{}, count{};
  bool empty = false;
  for (int d = 0; d < 3; ++d) {
    // Voxel i's cell [i - 0.5, i + 0.5] overlaps [lo, hi] iff lo - 0.5 < i < hi + 0.5.
    const auto a = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(index_lo[d] - 0.5)) + 1);
    const auto b = std::min<std::int64_t>(mra.size[d] - 1, static_cast<std::int64_t>(std::ceil(index_hi[d] + 0.5)) - 1);
    first[d] = a;
    count[d] = b - a + 1;
    empty = empty || count[d] < 2;
  }
  if (empty) {
    std::array<double, 3> box_lo{}, box_hi{}, volume_lo{}, volume_hi{};
    for (int d = 0; d < 3; ++d) {
      box_lo[d] = o.crop_centre_ras_mm[d] - o.crop_half_extent_mm[d];
      box_hi[d] = o.crop_centre_ras_mm[d] + o.crop_half_extent_mm[d];
    }
    bounds(volume_ras, volume_lo, volume_hi);
    std::ostringstream s;
    s << "MRA crop: the box " << box_text(box_lo, box_hi) << " keeps " << std::max<std::int64_t>(count[0], 0) << " x "
      << std::max<std::int64_t>(count[1], 0) << " x " << std::max<std::int64_t>(count[2], 0)
      << " voxels (need >= 2 per axis) of the volume spanning " << box_text(volume_lo, volume_hi);
    throw std::invalid_argument(s.str());
  }
  ScalarVolume out = make_volume<float>(count, mra.X_ras_ijk);
  const auto origin = mra.ras_of_index(static_cast<double>(first[0]), static_cast<double>(first[1]), static_cast<double>(first[2]));
  out.X_ras_ijk[3] = origin[0];
  out.X_ras_ijk[7] = origin[1];
  out.X_ras_ijk[11] = origin[2];
  for (std::int64_t k = 0; k < count[2]; ++k)
    for (std::int64_t j = 0; j < count[1]; ++j) {
      const float* row = &mra.voxels[mra.linear_index(first[0], first[1] + j, first[2] + k)];
      std::copy(row, row + count[0], &out.voxels[out.linear_index(0, j, k)]);
    }
  return out;
}

}  // namespace

SkeletonGraph extract_mra_vessels(const ScalarVolume& mra, const MraExtractionOptions& options, MraExtractionReport* report) {
  const ImageGrid full_grid(mra, "MRA volume");
  for (std::size_t n = 0; n < mra.voxels.size(); ++n)
    if (!std::isfinite(mra.voxels[n])) {
      std::ostringstream s;
      s << "MRA volume: voxel " << n << " is " << mra.voxels[n];
      throw std::invalid_argument(s.str());
    }
  const ScalarVolume v = crop(mra, full_grid, options);
  const std::int64_t ni = v.size[0], nj = v.size[1], nk = v.size[2];

  // Only the voxels whose centre lies in the RAS box take part (an oblique volume's block
  // holds more); a MIP pixel whose ray has none is left out of its histogram.
  const auto& c = options.crop_centre_ras_mm;
  const auto& h = options.crop_half_extent_mm;
  std::vector<std::uint8_t> in_box(v.voxels.size(), 0);
  std::int64_t box_voxels = 0;
  for (std::int64_t k = 0; k < nk; ++k)
    for (std::int64_t j = 0; j < nj; ++j)
      for (std::int64_t i = 0; i < ni; ++i) {
        const auto p = v.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        in_box[v.linear_index(i, j, k)] =
            std::abs(p[0] - c[0]) <= h[0] && std::abs(p[1] - c[1]) <= h[1] && std::abs(p[2] - c[2]) <= h[2] ? 1 : 0;
        box_voxels += in_box[v.linear_index(i, j, k)];
      }

  if (box_voxels < 8) {
    std::ostringstream s;
    s << "MRA crop: only " << box_voxels << " voxel centres lie in the box around (" << c[0] << ", " << c[1] << ", " << c[2]
      << ") mm with half extents (" << h[0] << ", " << h[1] << ", " << h[2] << ") mm";
    throw std::invalid_argument(s.str());
  }

  // Step 2: MIPs along i (indexed j + nj k), j (i + ni k) and k (i + ni j).
  const float lowest = -std::numeric_limits<float>::infinity();
  std::vector<float> mip_i(static_cast<std::size_t>(nj * nk), lowest), mip_j(static_cast<std::size_t>(ni * nk), lowest),
      mip_k(static_cast<std::size_t>(ni * nj), lowest);
  for (std::int64_t k = 0; k < nk; ++k)
    for (std::int64_t j = 0; j < nj; ++j)
      for (std::int64_t i = 0; i < ni; ++i) {
        const std::size_t n = v.linear_index(i, j, k);
        if (!in_box[n]) continue;
        const float x = v.voxels[n];
        float& a = mip_i[static_cast<std::size_t>(j + nj * k)];
        float& b = mip_j[static_cast<std::size_t>(i + ni * k)];
        float& m = mip_k[static_cast<std::size_t>(i + ni * j)];
        a = std::max(a, x);
        b = std::max(b, x);
        m = std::max(m, x);
      }
  auto rays = [&](const std::vector<float>& mip) {
    std::vector<float> values;
    values.reserve(mip.size());
    for (float x : mip)
      if (x != lowest) values.push_back(x);
    return values;
  };

  // Step 3.
  std::array<float, 3> threshold{};
  try {
    threshold[0] = second_peak_threshold(rays(mip_i), "MRA MIP along i").threshold;
    threshold[1] = second_peak_threshold(rays(mip_j), "MRA MIP along j").threshold;
    threshold[2] = second_peak_threshold(rays(mip_k), "MRA MIP along k").threshold;
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("no MRA vessel in the crop: ") + e.what());
  }
  const float voxel_threshold = std::min({threshold[0], threshold[1], threshold[2]});

  // Step 4.
  Volume<std::uint8_t> mask = make_volume<std::uint8_t>(v.size, v.X_ras_ijk);
  std::int64_t mask_voxels = 0;
  for (std::int64_t k = 0; k < nk; ++k)
    for (std::int64_t j = 0; j < nj; ++j)
      for (std::int64_t i = 0; i < ni; ++i) {
        const std::size_t n = v.linear_index(i, j, k);
        const bool vessel = in_box[n] && v.voxels[n] >= voxel_threshold && mip_i[static_cast<std::size_t>(j + nj * k)] >= threshold[0] &&
                            mip_j[static_cast<std::size_t>(i + ni * k)] >= threshold[1] &&
                            mip_k[static_cast<std::size_t>(i + ni * j)] >= threshold[2];
        mask.voxels[n] = vessel ? 1 : 0;
        mask_voxels += vessel ? 1 : 0;
      }
  auto context = [&] {
    std::ostringstream s;
    s << " (MIP thresholds " << threshold[0] << ", " << threshold[1] << ", " << threshold[2] << "; " << mask_voxels
      << " mask voxels of " << box_voxels << " in the crop)";
    return s.str();
  };
  if (mask_voxels == 0) throw std::runtime_error("no MRA vessel in the crop: empty vessel mask" + context());
  if (mask_voxels == box_voxels) throw std::runtime_error("no MRA vessel in the crop: every voxel is above threshold" + context());

  // Step 5.
  SkeletonResult skeleton;
  try {
    skeleton = skeletonize(mask, options.skeleton);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("no MRA vessel in the crop: ") + e.what() + context());
  }
  // Step 6.
  CentrelineRefinementReport refinement;
  if (options.refinement) refine_centreline(skeleton.graph, mra, *options.refinement, &refinement);
  if (report) {
    report->refinement = refinement;
    report->threshold = voxel_threshold;
    report->mask_voxels = mask_voxels;
    report->components_kept = skeleton.components_kept;
    report->branches = skeleton.branches;
    report->junctions = skeleton.junctions;
  }
  return std::move(skeleton.graph);
}

}  // namespace brainshift
