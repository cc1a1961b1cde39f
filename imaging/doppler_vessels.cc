#include "imaging/doppler_vessels.h"

#include "imaging/intensity_threshold.h"
#include "imaging/image_grid.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace brainshift {

namespace {

// The voxels > 0; throws std::invalid_argument on a non-finite voxel or none > 0.
std::vector<float> nonzero_voxels(const ScalarVolume& doppler) {
  std::vector<float> nonzero;
  for (std::size_t n = 0; n < doppler.voxels.size(); ++n) {
    const float x = doppler.voxels[n];
    if (!std::isfinite(x)) {
      std::ostringstream s;
      s << "Doppler volume: voxel " << n << " is " << x;
      throw std::invalid_argument(s.str());
    }
    if (x > 0) nonzero.push_back(x);
  }
  if (nonzero.empty()) {
    std::ostringstream s;
    s << "Doppler volume: empty (none of its " << doppler.voxels.size() << " voxels is > 0)";
    throw std::invalid_argument(s.str());
  }
  return nonzero;
}

float otsu_of_nonzero(const std::vector<float>& nonzero) {
  try {
    return otsu_threshold(nonzero, "Doppler nonzero voxels");
  } catch (const std::invalid_argument&) {
    return nonzero.front();  // one nonzero value only: those voxels are the vessels
  }
}

}  // namespace

float automatic_doppler_threshold(const ScalarVolume& doppler) {
  static_cast<void>(ImageGrid(doppler, "Doppler volume"));  // checks the volume
  return otsu_of_nonzero(nonzero_voxels(doppler));
}

SkeletonGraph extract_doppler_vessels(const ScalarVolume& doppler, const DopplerExtractionOptions& options,
                                      DopplerExtractionReport* report) {
  const ImageGrid grid(doppler, "Doppler volume");
  if (options.threshold && !std::isfinite(*options.threshold)) {
    std::ostringstream s;
    s << "Doppler threshold = " << *options.threshold << " (need a finite value)";
    throw std::invalid_argument(s.str());
  }
  const std::vector<float> nonzero = nonzero_voxels(doppler);
  DopplerExtractionReport r;
  r.nonzero_voxels = static_cast<std::int64_t>(nonzero.size());
  r.automatic = !options.threshold.has_value();
  r.threshold = options.threshold ? *options.threshold : otsu_of_nonzero(nonzero);
  Volume<std::uint8_t> mask = make_volume<std::uint8_t>(doppler.size, doppler.X_ras_ijk);
  for (std::size_t n = 0; n < doppler.voxels.size(); ++n) {
    mask.voxels[n] = doppler.voxels[n] >= r.threshold ? 1 : 0;
    r.mask_voxels += mask.voxels[n];
  }
  auto context = [&] {
    std::ostringstream s;
    s << " (" << (r.automatic ? "automatic" : "operator") << " threshold " << r.threshold << "; " << r.mask_voxels
      << " voxels above it, " << r.nonzero_voxels << " voxels > 0)";
    return s.str();
  };
  if (r.mask_voxels == 0) throw std::runtime_error("Doppler volume: no voxel reaches the threshold" + context());
  if (r.mask_voxels == doppler.voxel_count())
    throw std::runtime_error("Doppler volume: every voxel reaches the threshold" + context());
  SkeletonResult skeleton;
  try {
    skeleton = skeletonize(mask, options.skeleton);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("Doppler volume: ") + e.what() + context());
  }
  if (options.refinement) refine_centreline(skeleton.graph, doppler, *options.refinement, &r.refinement);
  r.components_found = skeleton.components_found;
  r.components_kept = skeleton.components_kept;
  r.branches = skeleton.branches;
  r.junctions = skeleton.junctions;
  r.ends = skeleton.ends;
  if (report) *report = r;
  return std::move(skeleton.graph);
}

}  // namespace brainshift
