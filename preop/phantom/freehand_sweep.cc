#include "preop/phantom/freehand_sweep.h"

#include "preop/phantom/seeding.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

// More frames than PLUS sequences hold by default (PlusSequenceOptions::max_frames).
constexpr std::int64_t kMaxFrames = 20000;
// ReferenceToRas: a tracker reference somewhere beside the head, turned against RAS.
constexpr double kReferenceMinDeg = 20, kReferenceMaxDeg = 40;
constexpr double kReferenceMinMm = 100, kReferenceMaxMm = 300;

constexpr double kDegToRad = M_PI / 180;

using RowMajor4d = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;

Matrix4Rows rows_of(const Eigen::Isometry3d& pose) {
  Matrix4Rows m;
  Eigen::Map<RowMajor4d>(m.data()) = pose.matrix();
  return m;
}

Matrix4Rows compose(const Matrix4Rows& a, const Matrix4Rows& b) {
  Matrix4Rows m;
  Eigen::Map<RowMajor4d>(m.data()) = Eigen::Map<const RowMajor4d>(a.data()) * Eigen::Map<const RowMajor4d>(b.data());
  return m;
}

Eigen::Vector3d random_unit_vector(UltrasoundRandom& random) {
  const double x = random.normal(), y = random.normal(), z = random.normal();
  return Eigen::Vector3d(x, y, z).normalized();
}

double uniform_in(UltrasoundRandom& random, double lo, double hi) { return lo + (hi - lo) * random.uniform(); }

// One tremor coordinate: A sum_k c_k sin(2 pi f_k t + phi_k), sum_k c_k = 1 (freehand_sweep.h).
class TremorAxis {
 public:
  TremorAxis(double amplitude, const FreehandSweepOptions& o, UltrasoundRandom& random) : amplitude_(amplitude) {
    double weight_sum = 0;
    for (int k = 0; k < o.tremor_sinusoids; ++k) {
      // Weights in [0.5, 1) before normalising: no sinusoid vanishes.
      terms_.push_back({uniform_in(random, o.tremor_min_hz, o.tremor_max_hz), uniform_in(random, 0, 2 * M_PI),
                        uniform_in(random, 0.5, 1.0)});
      weight_sum += terms_.back().weight;
    }
    for (Term& term : terms_) term.weight /= weight_sum;
  }
  double at(double t_s) const {
    double x = 0;
    for (const Term& term : terms_) x += term.weight * std::sin(2 * M_PI * term.hz * t_s + term.phase);
    return amplitude_ * x;
  }

 private:
  struct Term {
    double hz, phase, weight;
  };
  double amplitude_;
  std::vector<Term> terms_;
};

// The true probe of a frame: the nominal probe at elevation v_mm, moved by the tremor at t_s.
class Tremor {
 public:
  Tremor(const FreehandSweepOptions& o, std::uint64_t seed) {
    UltrasoundRandom random(seed);
    for (int a = 0; a < 3; ++a) translation_mm_.emplace_back(o.tremor_translation_mm, o, random);
    for (int a = 0; a < 3; ++a) rotation_deg_.emplace_back(o.tremor_rotation_deg, o, random);
  }
  ProbeFrame pose(const ProbeFrame& nominal, double v_mm, double t_s) const {
    const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(rotation_deg_[2].at(t_s) * kDegToRad, nominal.w) *
                                      Eigen::AngleAxisd(rotation_deg_[1].at(t_s) * kDegToRad, nominal.v) *
                                      Eigen::AngleAxisd(rotation_deg_[0].at(t_s) * kDegToRad, nominal.u))
                                         .toRotationMatrix();
    ProbeFrame p;
    p.u = rotation * nominal.u;
    p.v = rotation * nominal.v;
    p.w = rotation * nominal.w;
    p.top_ras_mm = nominal.top_ras_mm + v_mm * nominal.v + translation_mm_[0].at(t_s) * nominal.u +
                   translation_mm_[1].at(t_s) * nominal.v + translation_mm_[2].at(t_s) * nominal.w;
    return p;
  }

 private:
  std::vector<TremorAxis> translation_mm_, rotation_deg_;  // along / about u, v, w
};

// ProbeToRas of a probe pose (freehand_sweep.h: x = u, y = w, z = u x w, origin the top point).
Eigen::Isometry3d probe_to_ras(const ProbeFrame& p) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = p.u;
  pose.linear().col(1) = p.w;
  pose.linear().col(2) = p.u.cross(p.w);
  pose.translation() = p.top_ras_mm;
  return pose;
}

Eigen::Isometry3d random_reference_to_ras(std::uint64_t seed) {
  UltrasoundRandom random(seed);
  const Eigen::Vector3d axis = random_unit_vector(random);
  const double angle = uniform_in(random, kReferenceMinDeg, kReferenceMaxDeg) * kDegToRad;
  const Eigen::Vector3d direction = random_unit_vector(random);
  const double distance_mm = uniform_in(random, kReferenceMinMm, kReferenceMaxMm);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  pose.translation() = distance_mm * direction;
  return pose;
}

// delta of the reported pose (freehand_sweep.h), in the probe frame.
Eigen::Isometry3d tracking_error(const FreehandSweepOptions& o, UltrasoundRandom& random) {
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  const double rx = o.tracking_noise_deg * random.normal(), ry = o.tracking_noise_deg * random.normal(),
               rz = o.tracking_noise_deg * random.normal();
  delta.linear() = (Eigen::AngleAxisd(rz * kDegToRad, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(ry * kDegToRad, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(rx * kDegToRad, Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
  const double tx = o.tracking_noise_mm * random.normal(), ty = o.tracking_noise_mm * random.normal(),
               tz = o.tracking_noise_mm * random.normal();
  delta.translation() = Eigen::Vector3d(tx, ty, tz);
  return delta;
}

// The renderer's values (in [0, 255]) rounded to 8-bit pixels; the grid (columns, 1, rows)
// has the frame's layout (pixel (c, r) at r * columns + c).
TrackedFrame frame_of(const ScalarVolume& image) {
  TrackedFrame frame;
  frame.columns = static_cast<int>(image.size[0]);
  frame.rows = static_cast<int>(image.size[2]);
  frame.pixels.resize(image.voxels.size());
  std::transform(image.voxels.begin(), image.voxels.end(), frame.pixels.begin(),
                 [](float value) { return static_cast<std::uint8_t>(std::lround(value)); });
  return frame;
}

}  // namespace

void validate_freehand_sweep_options(const FreehandSweepOptions& o) {
  std::string problems;
  const auto require = [&](bool ok, const char* name, double value, const char* range) {
    if (!ok) problems += std::string(name) + " = " + std::to_string(value) + " (need " + range + "); ";
  };
  require(o.frame_rate_hz >= 1 && o.frame_rate_hz <= 200, "frame_rate_hz", o.frame_rate_hz, "[1, 200]");
  require(o.sweep_speed_mm_per_s > 0 && o.sweep_speed_mm_per_s <= 200, "sweep_speed_mm_per_s", o.sweep_speed_mm_per_s,
          "(0, 200]");
  require(o.start_time_s >= 0 && o.start_time_s <= 1e9, "start_time_s", o.start_time_s, "[0, 1e9]");
  require(o.tremor_translation_mm >= 0 && o.tremor_translation_mm <= 5, "tremor_translation_mm", o.tremor_translation_mm,
          "[0, 5]");
  require(o.tremor_rotation_deg >= 0 && o.tremor_rotation_deg <= 10, "tremor_rotation_deg", o.tremor_rotation_deg, "[0, 10]");
  require(o.tremor_sinusoids >= 1 && o.tremor_sinusoids <= 10, "tremor_sinusoids", o.tremor_sinusoids, "[1, 10]");
  require(o.tremor_min_hz > 0 && o.tremor_min_hz <= o.tremor_max_hz, "tremor_min_hz", o.tremor_min_hz,
          "(0, tremor_max_hz]");
  require(o.tremor_max_hz >= o.tremor_min_hz && o.tremor_max_hz <= 30, "tremor_max_hz", o.tremor_max_hz,
          "[tremor_min_hz, 30]");
  require(o.tracking_noise_mm >= 0 && o.tracking_noise_mm <= 5, "tracking_noise_mm", o.tracking_noise_mm, "[0, 5]");
  require(o.tracking_noise_deg >= 0 && o.tracking_noise_deg <= 5, "tracking_noise_deg", o.tracking_noise_deg, "[0, 5]");
  require(o.dropped_tracking_fraction >= 0 && o.dropped_tracking_fraction < 1, "dropped_tracking_fraction",
          o.dropped_tracking_fraction, "[0, 1)");
  if (!problems.empty()) throw std::invalid_argument("freehand sweep options out of range: " + problems);
}

FreehandSweep simulate_freehand_sweep(const Anatomy& anatomy, const GroundTruth& truth, const SkeletonGraph& tree,
                                      const UltrasoundOptions& us, const FreehandSweepOptions& o, std::uint64_t seed) {
  validate_ultrasound_options(us);
  validate_freehand_sweep_options(o);
  const double step_mm = o.sweep_speed_mm_per_s / o.frame_rate_hz;
  // 1e-9: a sweep_mm that is a whole number of steps keeps its last frame despite rounding.
  const double whole_steps = std::floor(us.sweep_mm / step_mm + 1e-9);
  if (whole_steps + 1 > kMaxFrames) {
    throw std::invalid_argument("freehand sweep options out of range: sweep_speed_mm_per_s = " +
                                std::to_string(o.sweep_speed_mm_per_s) + " at frame_rate_hz = " +
                                std::to_string(o.frame_rate_hz) + " gives more than " + std::to_string(kMaxFrames) +
                                " frames over sweep_mm = " + std::to_string(us.sweep_mm));
  }
  const int n = static_cast<int>(whole_steps) + 1;

  // The 3D acquisition's probe: its random stream starts with the tilt axis.
  UltrasoundRandom probe_random(derive_seed(seed, "ultrasound"));
  const ProbeFrame nominal = acquisition_probe(truth, us, probe_random);
  const UltrasoundScene scene = make_ultrasound_scene(anatomy, truth, tree, us, nominal, seed);
  const std::array<std::int64_t, 3> full = acquisition_grid_size(us);
  const std::array<std::int64_t, 3> frame_size{full[0], 1, full[2]};
  const double h = us.voxel_mm;

  FreehandSweep sweep;
  const Eigen::Isometry3d reference_to_ras = random_reference_to_ras(derive_seed(seed, "sweep-reference"));
  const Eigen::Isometry3d ras_to_reference = reference_to_ras.inverse();
  sweep.reference_to_ras = rows_of(reference_to_ras);
  sweep.image_to_probe = {h, 0, 0, -0.5 * (frame_size[0] - 1) * h, 0, h, 0, 0, 0, 0, h, 0, 0, 0, 0, 1};

  // Poses: true (tremor), reported (tracking noise), dropped.
  const Tremor tremor(o, derive_seed(seed, "sweep-tremor"));
  UltrasoundRandom tracking(derive_seed(seed, "sweep-tracking")), dropping(derive_seed(seed, "sweep-dropped"));
  std::vector<ProbeFrame> probes;
  for (int f = 0; f < n; ++f) {
    const double t_s = f / o.frame_rate_hz, v_mm = -0.5 * us.sweep_mm + f * step_mm;
    probes.push_back(tremor.pose(nominal, v_mm, t_s));
    sweep.elevation_mm.push_back(v_mm);
    const Eigen::Isometry3d true_pose = ras_to_reference * probe_to_ras(probes.back());
    sweep.true_probe_to_reference.push_back(rows_of(true_pose));
    const Eigen::Isometry3d reported = true_pose * tracking_error(o, tracking);
    const bool dropped = dropping.uniform() < o.dropped_tracking_fraction;
    sweep.probe_to_reference.push_back(dropped ? PlusPose{kIdentity4, false} : PlusPose{rows_of(reported), true});
    sweep.dropped_frames += dropped;
  }

  // False blobs, fixed in 3D: each at a random swept tissue pixel of a random frame (up to
  // 4 frames tried per blob, for frames that see little brain).
  UltrasoundRandom blob_random(derive_seed(seed, "sweep-false-blobs"));
  for (int tries = 0; static_cast<int>(sweep.false_blobs.size()) < us.false_blob_count && tries < 4 * us.false_blob_count;
       ++tries) {
    const int f = std::min(n - 1, static_cast<int>(blob_random.uniform() * n));
    const ProbeGrid grid{probes[f], frame_size, h};
    const std::vector<FalseBlob> picked = pick_false_blobs(grid, image_region(scene, grid), 1, blob_random);
    sweep.false_blobs.insert(sweep.false_blobs.end(), picked.begin(), picked.end());
  }

  // Frames, each rendered on its own grid with its own random stream.
  const double flash_probability = std::min(1.0, static_cast<double>(us.flash_count) / n);
  const std::uint64_t flash_seed = derive_seed(seed, "sweep-flash");
  std::int64_t swept_pixels = 0;
  for (int f = 0; f < n; ++f) {
    UltrasoundRandom random(derive_seed(seed, "sweep-frame-" + std::to_string(f)));
    const bool flash = random.uniform() < flash_probability;
    sweep.flash_frames += flash;
    const ProbeGrid grid{probes[f], frame_size, h};
    const ImageRegion region = image_region(scene, grid);
    swept_pixels += region.swept_voxels;
    const UltrasoundArtefacts artefacts{flash ? 1 : 0, flash_seed + static_cast<std::uint64_t>(f), 0, sweep.false_blobs};
    const UltrasoundImage image = render_ultrasound(scene, grid, region, artefacts, random);
    for (auto [volume, frames] : {std::pair{&image.bmode, &sweep.bmode}, std::pair{&image.doppler, &sweep.doppler}}) {
      TrackedFrame frame = frame_of(*volume);
      frame.timestamp_s = o.start_time_s + f / o.frame_rate_hz;
      frame.pose_valid = sweep.probe_to_reference[f].valid;
      frame.image_to_reference_mm = compose(sweep.probe_to_reference[f].matrix, sweep.image_to_probe);
      frames->push_back(std::move(frame));
    }
  }
  if (swept_pixels == 0) throw std::runtime_error("freehand sweep: no frame of the probe at the craniotomy sees brain");
  return sweep;
}

}  // namespace brainshift
