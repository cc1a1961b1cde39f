#include "preop/phantom/ultrasound_simulation.h"

#include "preop/phantom/seeding.h"
#include "preop/phantom/ultrasound_rendering.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {

void validate_ultrasound_options(const UltrasoundOptions& o) {
  std::string problems;
  const auto require = [&](bool ok, const char* name, double value, const char* range) {
    if (!ok) problems += std::string(name) + " = " + std::to_string(value) + " (need " + range + "); ";
  };
  require(o.voxel_mm >= 0.1 && o.voxel_mm <= 2, "voxel_mm", o.voxel_mm, "[0.1, 2]");
  require(o.width_mm > 0, "width_mm", o.width_mm, "> 0");
  require(o.sweep_mm > 0, "sweep_mm", o.sweep_mm, "> 0");
  require(o.depth_mm > 0, "depth_mm", o.depth_mm, "> 0");
  require(o.fan_widening >= 0, "fan_widening", o.fan_widening, ">= 0");
  require(std::abs(o.tilt_deg) < 60, "tilt_deg", o.tilt_deg, "|tilt| < 60");
  require(o.standoff_mm > 0, "standoff_mm", o.standoff_mm, "> 0");
  require(o.dropout_fraction >= 0 && o.dropout_fraction < 1, "dropout_fraction", o.dropout_fraction, "[0, 1)");
  require(o.dropout_cell_mm > 0, "dropout_cell_mm", o.dropout_cell_mm, "> 0");
  require(o.flow_reference_radius_mm > 0, "flow_reference_radius_mm", o.flow_reference_radius_mm, "> 0");
  require(o.angle_floor >= 0 && o.angle_floor <= 1, "angle_floor", o.angle_floor, "[0, 1]");
  require(o.flow_variation >= 0 && o.flow_variation < 1, "flow_variation", o.flow_variation, "[0, 1)");
  require(o.wall_filter_cutoff >= 0, "wall_filter_cutoff", o.wall_filter_cutoff, ">= 0");
  require(o.doppler_attenuation_per_mm >= 0, "doppler_attenuation_per_mm", o.doppler_attenuation_per_mm, ">= 0");
  require(o.flash_count >= 0, "flash_count", o.flash_count, ">= 0");
  require(o.flash_radius_mm > 0, "flash_radius_mm", o.flash_radius_mm, "> 0");
  require(o.flash_thickness_mm > 0, "flash_thickness_mm", o.flash_thickness_mm, "> 0");
  require(o.flash_speckle_mm > 0, "flash_speckle_mm", o.flash_speckle_mm, "> 0");
  require(o.false_blob_count >= 0, "false_blob_count", o.false_blob_count, ">= 0");
  require(o.speckle_cell_mm > 0, "speckle_cell_mm", o.speckle_cell_mm, "> 0");
  if (!problems.empty()) throw std::invalid_argument("ultrasound options out of range: " + problems);
}

UltrasoundAcquisition simulate_ultrasound(const Anatomy& anatomy, const GroundTruth& truth, const SkeletonGraph& tree,
                                          const UltrasoundOptions& o, std::uint64_t seed) {
  validate_ultrasound_options(o);
  // One random stream for the whole acquisition, drawn in the renderer's stage order
  // (ultrasound_rendering.h): the probe's tilt axis, the footprint noise, the flashes, the
  // false blobs, the Doppler noise.
  UltrasoundRandom random(derive_seed(seed, "ultrasound"));
  const ProbeGrid grid{acquisition_probe(truth, o, random), acquisition_grid_size(o), o.voxel_mm};
  const UltrasoundScene scene = make_ultrasound_scene(anatomy, truth, tree, o, grid.probe, seed);
  ImageRegion region = image_region(scene, grid);
  if (region.swept_voxels == 0 || region.footprint_ras_mm.empty()) {
    throw std::runtime_error("ultrasound: the probe at the craniotomy sees no brain");
  }
  const UltrasoundArtefacts artefacts{o.flash_count, derive_seed(seed, "doppler-flash"), o.false_blob_count, {}};
  UltrasoundImage image = render_ultrasound(scene, grid, region, artefacts, random);

  UltrasoundAcquisition us;
  us.doppler = std::move(image.doppler);
  us.bmode = std::move(image.bmode);
  us.probe_axis = {grid.probe.w.x(), grid.probe.w.y(), grid.probe.w.z()};
  us.footprint_ras_mm = std::move(region.footprint_ras_mm);
  return us;
}

}  // namespace brainshift
