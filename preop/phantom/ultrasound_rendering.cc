#include "preop/phantom/ultrasound_rendering.h"

#include "preop/phantom/label_numbers.h"
#include "preop/phantom/seeding.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace brainshift {
namespace {

Eigen::Vector3d vec(const std::array<double, 3>& p) { return {p[0], p[1], p[2]}; }
std::array<double, 3> arr(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

// Uniform (0, 1] value of a lattice cell, a hash of its index and the seed.
double lattice_uniform(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  std::uint64_t z = seed ^ (static_cast<std::uint64_t>(i) * 0x9e3779b97f4a7c15ull) ^
                    (static_cast<std::uint64_t>(j) * 0xc2b2ae3d27d4eb4full) ^ (static_cast<std::uint64_t>(k) * 0x165667b19e3779f9ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return (static_cast<double>(z >> 11) + 1.0) / 9007199254740992.0;
}

// Speckle at a rest position: a Rayleigh lattice (unit mean) interpolated trilinearly.
double speckle(const Eigen::Vector3d& x, double cell_mm, std::uint64_t seed) {
  const Eigen::Vector3d g = x / cell_mm;
  const std::int64_t i = static_cast<std::int64_t>(std::floor(g.x())), j = static_cast<std::int64_t>(std::floor(g.y())),
                     k = static_cast<std::int64_t>(std::floor(g.z()));
  const double fx = g.x() - i, fy = g.y() - j, fz = g.z() - k;
  double s = 0;
  for (int c = 0; c < 8; ++c) {
    const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
    const double w = (di ? fx : 1 - fx) * (dj ? fy : 1 - fy) * (dk ? fz : 1 - fz);
    const double u = lattice_uniform(i + di, j + dj, k + dk, seed);
    s += w * std::sqrt(-2 * std::log(u));
  }
  return s / 1.2533;  // Rayleigh(1) mean
}

// The grid's index arithmetic (core/volume.h), without voxels.
Volume<std::uint8_t> grid_geometry(const ProbeGrid& grid) {
  Volume<std::uint8_t> g;
  g.size = grid.size;
  g.X_ras_ijk = grid.X_ras_ijk();
  return g;
}

// A random voxel of the region, uniform over the grid; accepted when swept tissue.
std::size_t random_voxel(const ImageRegion& region, UltrasoundRandom& random) {
  return static_cast<std::size_t>(random.uniform() * static_cast<double>(region.swept.size())) % region.swept.size();
}

void render_bmode(const UltrasoundScene& scene, const ProbeGrid& grid, const ImageRegion& region, UltrasoundRandom& random,
                  ScalarVolume& bmode) {
  namespace L = phantom_labels;
  const UltrasoundOptions& o = scene.options;
  const Anatomy& anatomy = scene.anatomy;
  const auto& size = grid.size;
  const double h = grid.voxel_mm;
  for (std::int64_t j = 0; j < size[1]; ++j) {
    for (std::int64_t i = 0; i < size[0]; ++i) {
      const std::int64_t k0 = region.face_k[static_cast<std::size_t>(i + size[0] * j)];
      if (k0 < 0) continue;
      for (std::int64_t k = k0; k < size[2]; ++k) {
        const std::size_t q = bmode.linear_index(i, j, k);
        if (!region.swept[q]) continue;
        const double d = (k - k0) * h;
        double value;
        if (d < o.footprint_mm) {
          value = 0.85 + 0.08 * random.normal();
        } else {
          double echo = 0.03;  // fluid where the brain sank away
          if (region.tissue[q]) {
            const Eigen::Vector3d& x = region.rest_ras_mm[q];
            const auto label = label_at(anatomy.labels, arr(x));
            const float t1 = t1_at(anatomy.t1, arr(x));
            echo = label == L::kTumor ? 0.6 : label == L::kFalx || label == L::kTentorium ? 0.9 : 0.28;
            if (label != L::kTumor && t1 < anatomy.csf_t1_threshold) echo = 0.08;
            double g2 = 0;
            for (int a = 0; a < 3; ++a) {
              std::array<double, 3> xp = arr(x), xm = arr(x);
              xp[a] += 1, xm[a] -= 1;
              const double g = 0.5 * (t1_at(anatomy.t1, xp) - t1_at(anatomy.t1, xm));
              g2 += g * g;
            }
            echo += 0.6 * std::min(1.0, std::sqrt(g2) / 30.0);
            echo *= speckle(x, o.speckle_cell_mm, scene.speckle_seed);
          }
          value = echo * std::exp(-o.attenuation_per_mm * d);
        }
        bmode.voxels[q] = static_cast<float>(std::clamp(255.0 * value, 1.0, 255.0));
      }
    }
  }
}

// Flashes: tissue motion during a frame fills a patch of that frame's plane (constant v,
// the sweep direction) with speckled colour.
void add_flashes(const UltrasoundOptions& o, const ProbeGrid& grid, const ImageRegion& region, int count,
                 std::uint64_t flash_seed, UltrasoundRandom& random, ScalarVolume& doppler) {
  const auto& size = grid.size;
  const double h = grid.voxel_mm;
  const auto& swept = region.swept;
  for (int flash = 0, tries = 0; flash < count && tries < 10000; ++tries) {
    const std::size_t q = random_voxel(region, random);
    if (!swept[q] || !region.tissue[q]) continue;
    const std::int64_t i0 = q % size[0], j0 = (q / size[0]) % size[1], k0 = q / (size[0] * size[1]);
    const double patch_mm = o.flash_radius_mm * (0.5 + random.uniform());
    const std::int64_t half_thickness = static_cast<std::int64_t>(std::lround(0.5 * o.flash_thickness_mm / h));
    const std::int64_t reach_voxels = static_cast<std::int64_t>(std::ceil(patch_mm / h));
    for (std::int64_t j = std::max<std::int64_t>(0, j0 - half_thickness); j <= std::min(size[1] - 1, j0 + half_thickness); ++j)
      for (std::int64_t k = std::max<std::int64_t>(0, k0 - reach_voxels); k <= std::min(size[2] - 1, k0 + reach_voxels); ++k)
        for (std::int64_t i = std::max<std::int64_t>(0, i0 - reach_voxels); i <= std::min(size[0] - 1, i0 + reach_voxels); ++i) {
          const std::size_t p = doppler.linear_index(i, j, k);
          if (!swept[p] || std::hypot(double(i - i0), double(k - k0)) * h > patch_mm) continue;
          const auto x = doppler.ras_of_index(double(i), double(j), double(k));
          float& d = doppler.voxels[p];
          d = std::max(d, static_cast<float>(o.flash_value * speckle(vec(x), o.flash_speckle_mm, flash_seed + flash)));
        }
    ++flash;
  }
}

}  // namespace

ProbeFrame acquisition_probe(const GroundTruth& truth, const UltrasoundOptions& o, UltrasoundRandom& random) {
  const auto& cr = truth.craniotomy();
  const Eigen::Vector3d n = vec(cr.outward_normal).normalized();
  Eigen::Vector3d t = Eigen::Vector3d(random.normal(), random.normal(), random.normal());
  t = (t - t.dot(n) * n).normalized();
  ProbeFrame probe;
  probe.w = -(Eigen::AngleAxisd(o.tilt_deg * M_PI / 180, t) * n).normalized();
  probe.u = (t - t.dot(probe.w) * probe.w).normalized();
  probe.v = probe.w.cross(probe.u);
  const Eigen::Vector3d centre_def = truth.forward(vec(cr.centre_ras_mm));
  probe.top_ras_mm = centre_def - o.standoff_mm * probe.w;
  return probe;
}

std::array<double, 16> ProbeGrid::X_ras_ijk() const {
  const double h = voxel_mm;
  const Eigen::Vector3d& u = probe.u;
  const Eigen::Vector3d& v = probe.v;
  const Eigen::Vector3d& w = probe.w;
  const Eigen::Vector3d origin = probe.top_ras_mm - 0.5 * (size[0] - 1) * h * u - 0.5 * (size[1] - 1) * h * v;
  std::array<double, 16> X{};
  for (int r = 0; r < 3; ++r) {
    X[4 * r + 0] = h * u[r];
    X[4 * r + 1] = h * v[r];
    X[4 * r + 2] = h * w[r];
    X[4 * r + 3] = origin[r];
  }
  X[15] = 1;
  return X;
}

std::array<std::int64_t, 3> acquisition_grid_size(const UltrasoundOptions& o) {
  // Margins: 2 mm on either side of the widened face and of the sweep, 6 mm below the depth.
  const double h = o.voxel_mm;
  return {static_cast<std::int64_t>(std::ceil((o.width_mm * (1 + o.fan_widening) + 4) / h)),
          static_cast<std::int64_t>(std::ceil((o.sweep_mm + 4) / h)),
          static_cast<std::int64_t>(std::ceil((o.depth_mm + o.standoff_mm + 6) / h))};
}

UltrasoundScene make_ultrasound_scene(const Anatomy& anatomy, const GroundTruth& truth, const SkeletonGraph& tree,
                                      const UltrasoundOptions& o, const ProbeFrame& probe, std::uint64_t seed) {
  UltrasoundScene scene{anatomy, truth, o, derive_seed(seed, "speckle"), {}};
  const Eigen::Vector3d& w = probe.w;
  const Eigen::Vector3d centre_def = truth.forward(vec(truth.craniotomy().centre_ras_mm));
  // Power Doppler: the deformed vessels the wall filter passes, thicker, blurred, fainter
  // with depth, with missing pieces (ultrasound_simulation.h).
  const std::uint64_t dropout_seed = derive_seed(seed, "doppler-dropout"), flow_seed = derive_seed(seed, "doppler-flow");
  for (const auto& e : tree.edges) {
    const Eigen::Vector3d a0 = vec(tree.points_ras_mm[e[0]]), b0 = vec(tree.points_ras_mm[e[1]]);
    const Eigen::Vector3d cell = (0.5 * (a0 + b0) / o.dropout_cell_mm).array().floor();
    const auto ci = static_cast<std::int64_t>(cell.x()), cj = static_cast<std::int64_t>(cell.y()),
               ck = static_cast<std::int64_t>(cell.z());
    if (lattice_uniform(ci, cj, ck, dropout_seed) <= o.dropout_fraction) continue;
    const Eigen::Vector3d a = truth.forward(a0), b = truth.forward(b0);
    const double r = tree.radii_mm.empty() ? 0.5 : 0.5 * (tree.radii_mm[e[0]] + tree.radii_mm[e[1]]);
    const double cos_beam = (b - a).norm() > 0 ? std::abs((b - a).normalized().dot(w)) : 1.0;
    const double flow = 1 + o.flow_variation * (2 * lattice_uniform(ci, cj, ck, flow_seed) - 1);
    const double shift = r / o.flow_reference_radius_mm * (o.angle_floor + (1 - o.angle_floor) * cos_beam) * flow;
    if (shift < o.wall_filter_cutoff) continue;
    const double depth_mm = std::max(0.0, (0.5 * (a + b) - centre_def).dot(w));
    const float value = static_cast<float>(o.doppler_value * (0.7 + 0.3 * std::min(1.0, r / 1.5)) *
                                           std::exp(-o.doppler_attenuation_per_mm * depth_mm));
    scene.vessels.push_back({arr(a), arr(b), {r + o.vessel_thickening_mm, value, o.doppler_blur_mm}});
  }
  return scene;
}

ImageRegion image_region(const UltrasoundScene& scene, const ProbeGrid& grid) {
  namespace L = phantom_labels;
  const UltrasoundOptions& o = scene.options;
  const GroundTruth& truth = scene.truth;
  const Volume<std::uint8_t> g = grid_geometry(grid);
  const auto& size = grid.size;
  const double h = grid.voxel_mm;
  ImageRegion region;

  // Where each voxel's tissue was before the shift.
  const GroundTruth::BackwardMap back = truth.backward_map(size, g.X_ras_ijk);
  const int side = truth.mesh().side();
  const double midline = truth.mesh().midline_x_mm();
  // A voxel is tissue when the anatomy labels its rest position (membranes too). The
  // staircase mesh covers the true surface only to half a cell: above the first covered
  // voxel of each column (k runs along the probe axis, nearly normal to the surface) the
  // voxels within 1.5 mesh cells take that voxel's displacement, so the face follows the
  // smooth anatomical surface, not the staircase.
  auto& tissue = region.tissue;
  auto& rest = region.rest_ras_mm;
  tissue.assign(back.inside.size(), 0);
  rest.resize(back.inside.size());
  const std::int64_t reach = static_cast<std::int64_t>(std::ceil(1.5 * truth.mesh().spacing_mm() / h));
  for (std::int64_t j = 0; j < size[1]; ++j) {
    for (std::int64_t i = 0; i < size[0]; ++i) {
      std::int64_t first_inside = -1;
      for (std::int64_t k = 0; k < size[2]; ++k) {
        const std::size_t q = g.linear_index(i, j, k);
        const auto& r = back.rest_ras_mm[q];
        rest[q] = Eigen::Vector3d(r[0], r[1], r[2]);
        if (back.inside[q] && first_inside < 0) first_inside = k;
      }
      std::int64_t first_mapped = first_inside;  // voxels from here down have a rest position
      if (first_inside > 0) {
        const std::size_t q_in = g.linear_index(i, j, first_inside);
        const auto y_in = g.ras_of_index(double(i), double(j), double(first_inside));
        const Eigen::Vector3d u_in = rest[q_in] - vec(y_in);
        first_mapped = std::max<std::int64_t>(0, first_inside - reach);
        for (std::int64_t k = first_mapped; k < first_inside; ++k) {
          rest[g.linear_index(i, j, k)] = vec(g.ras_of_index(double(i), double(j), double(k))) + u_in;
        }
      }
      for (std::int64_t k = 0; k < size[2]; ++k) {
        const std::size_t q = g.linear_index(i, j, k);
        const bool extended = first_inside >= 0 && k >= first_mapped && k < first_inside;
        // The other hemisphere did not move; elsewhere outside the deformed mesh is fluid.
        const bool other_side = !back.inside[q] && !extended && side * (rest[q].x() - midline) < 0;
        if (back.inside[q] || extended || other_side) {
          tissue[q] = label_at(scene.anatomy.labels, arr(rest[q])) != L::kBackground;
        }
      }
    }
  }

  // Swept region: per column the face depth, then the fan.
  region.face_k.assign(static_cast<std::size_t>(size[0] * size[1]), -1);
  region.swept.assign(back.inside.size(), 0);
  const double half_sweep = 0.5 * o.sweep_mm, half_width = 0.5 * o.width_mm;
  for (std::int64_t j = 0; j < size[1]; ++j) {
    const double v_mm = (j - 0.5 * (size[1] - 1)) * h;
    if (std::abs(v_mm) > half_sweep) continue;
    for (std::int64_t i = 0; i < size[0]; ++i) {
      const double u_mm = (i - 0.5 * (size[0] - 1)) * h;
      std::int64_t k0 = -1;
      for (std::int64_t k = 0; k < size[2] && k0 < 0; ++k) {
        if (tissue[g.linear_index(i, j, k)]) k0 = k;
      }
      if (k0 <= 0) continue;  // no brain in the column, or brain above the grid top
      region.face_k[static_cast<std::size_t>(i + size[0] * j)] = k0;
      const bool face_column = std::abs(u_mm) <= half_width;
      if (face_column) region.footprint_ras_mm.push_back(g.ras_of_index(double(i), double(j), double(k0)));
      for (std::int64_t k = k0; k < size[2]; ++k) {
        const double d = (k - k0) * h;
        if (d > o.depth_mm) break;
        if (std::abs(u_mm) > half_width * (1 + o.fan_widening * d / o.depth_mm)) continue;
        region.swept[g.linear_index(i, j, k)] = 1;
        ++region.swept_voxels;
      }
    }
  }
  return region;
}

std::vector<FalseBlob> pick_false_blobs(const ProbeGrid& grid, const ImageRegion& region, int count,
                                        UltrasoundRandom& random) {
  const Volume<std::uint8_t> g = grid_geometry(grid);
  std::vector<FalseBlob> blobs;
  for (int tries = 0; static_cast<int>(blobs.size()) < count && tries < 10000; ++tries) {
    const std::size_t q = random_voxel(region, random);
    if (!region.swept[q] || !region.tissue[q]) continue;
    const std::int64_t i = q % g.size[0], j = (q / g.size[0]) % g.size[1], k = q / (g.size[0] * g.size[1]);
    const double radius_mm = 1.0 + random.uniform();  // 1-2 mm
    blobs.push_back({g.ras_of_index(double(i), double(j), double(k)), radius_mm});
  }
  return blobs;
}

UltrasoundImage render_ultrasound(const UltrasoundScene& scene, const ProbeGrid& grid, const ImageRegion& region,
                                  const UltrasoundArtefacts& artefacts, UltrasoundRandom& random) {
  const UltrasoundOptions& o = scene.options;
  const std::array<double, 16> X = grid.X_ras_ijk();
  UltrasoundImage image{make_volume<float>(grid.size, X, 0.0f), make_volume<float>(grid.size, X, 0.0f)};
  render_bmode(scene, grid, region, random, image.bmode);

  // Doppler: vessels and artefacts, kept as the maximum, then the noise.
  for (const DopplerTube& tube : scene.vessels) paint_tube(image.doppler, tube.a_ras_mm, tube.b_ras_mm, tube.style);
  add_flashes(o, grid, region, artefacts.flashes, artefacts.flash_speckle_seed, random, image.doppler);
  std::vector<FalseBlob> blobs = pick_false_blobs(grid, region, artefacts.picked_false_blobs, random);
  blobs.insert(blobs.end(), artefacts.fixed_false_blobs.begin(), artefacts.fixed_false_blobs.end());
  for (const FalseBlob& blob : blobs) {
    paint_tube(image.doppler, blob.centre_ras_mm, blob.centre_ras_mm,
               {blob.radius_mm, static_cast<float>(0.6 * o.doppler_value), o.doppler_blur_mm});
  }
  for (std::size_t q = 0; q < region.swept.size(); ++q) {
    float& d = image.doppler.voxels[q];
    d = region.swept[q] ? static_cast<float>(std::min(255.0, d + std::abs(o.doppler_noise_sd * random.normal()))) : 0.0f;
  }
  return image;
}

}  // namespace brainshift
