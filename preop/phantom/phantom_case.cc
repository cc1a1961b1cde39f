#include "preop/phantom/phantom_case.h"

#include "imaging/image_io.h"
#include "preop/phantom/colin27_anatomy.h"
#include "preop/phantom/ellipsoid_anatomy.h"
#include "preop/phantom/seeding.h"
#include "reconstruction/plus_sequence.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

// Per-kind ground-truth defaults. Mesh: finer than the registration's 5 mm CGAL mesh
// (config model.cell_size_mm), coarse enough to keep the Colin27 solve near 10 s (3 mm
// took 39 s for the same landmark shifts within 0.2 mm). Load: on Colin27, drain depth
// 75 mm and a 35 mm craniotomy gave mean vessel-landmark shifts of 3.1-5.9 mm (tumor
// 4.9-8.1 mm, best rigid fit leaving 30-40% of the tumor shift) over the three sites and
// seeds 1-2, like the paper's Table 1 (4.3 and 5.9 mm); the smoother, rounder ellipsoid
// moves more rigidly under that load (29% left on seed 2), so it keeps 65 mm and 30 mm
// (vessels 3.9 mm, 41% left at seed 1).
struct KindDefaults {
  double mesh_mm, drain_mm, craniotomy_mm;
};
constexpr KindDefaults kColin27Defaults{3.5, 75, 35};
constexpr KindDefaults kEllipsoidDefaults{4.0, 65, 30};

// The per-frame transform of the sweep's sequence files (PLUS's name).
constexpr const char* kSweepTransform = "ProbeToReference";

nlohmann::json points_json(const PointList& points) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : points) a.push_back({p[0], p[1], p[2]});
  return a;
}

// indent < 0: compact (the large point lists), else pretty.
void write_json(const std::filesystem::path& path, const nlohmann::json& j, int indent = -1) {
  std::ofstream out(path);
  out << j.dump(indent) << '\n';
  if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
}

// The ground truth's family and parameters, for case.json.
nlohmann::json truth_json(const PhantomCaseOptions& o, const GroundTruthReport& report) {
  nlohmann::json j = {{"family", to_string(o.truth)},
                      {"max_displacement_mm", report.max_displacement_mm},
                      {"max_displacement_gradient", report.max_displacement_gradient}};
  if (o.truth == TruthFamily::kFe) {
    const GroundTruthOptions& g = o.ground_truth;
    j["parameters"] = {{"brain_youngs_n_per_mm2", g.brain_youngs_n_per_mm2},
                       {"tumor_youngs_n_per_mm2", g.tumor_youngs_n_per_mm2},
                       {"poisson_ratio", g.poisson_ratio},
                       {"stiffness_perturbation", g.stiffness_perturbation},
                       {"rho_g_n_per_mm3", g.rho_g_n_per_mm3},
                       {"drain_depth_mm", g.drain_depth_mm},
                       {"craniotomy_radius_mm", g.craniotomy_radius_mm},
                       {"amplitude_mm", g.amplitude_mm},
                       {"relative_residual", report.relative_residual}};
  } else {
    const AnalyticTruthOptions& a = o.analytic;
    j["parameters"] = {{"amplitude_mm", a.amplitude_mm},
                       {"depth_decay_mm", a.depth_decay_mm},
                       {"lateral_sigma_mm", a.lateral_sigma_mm},
                       {"attenuation_mm", a.attenuation_mm},
                       {"rotation_deg", a.rotation_deg},
                       {"craniotomy_radius_mm", o.ground_truth.craniotomy_radius_mm}};
  }
  return j;
}

// The manifest's "sweep" key (phantom_case.h).
nlohmann::json sweep_json(const FreehandSweep& sweep, const PhantomCaseOptions& o, const std::string& transform) {
  const FreehandSweepOptions& f = o.freehand;
  return {{"kind", to_string(o.sweep)},
          {"transform", transform},
          {"image_to_probe", sweep.image_to_probe},
          {"reference_to_ras", sweep.reference_to_ras},
          {"frames", sweep.bmode.size()},
          {"dropped_frames", sweep.dropped_frames},
          {"columns", sweep.bmode.front().columns},
          {"rows", sweep.bmode.front().rows},
          {"spacing_mm", o.ultrasound.voxel_mm},
          {"frame_rate_hz", f.frame_rate_hz},
          {"sweep_speed_mm_per_s", f.sweep_speed_mm_per_s},
          {"start_time_s", f.start_time_s},
          {"tracker_video_offset_s", 0.0},  // not simulated
          {"tremor",
           {{"translation_mm", f.tremor_translation_mm},
            {"rotation_deg", f.tremor_rotation_deg},
            {"sinusoids", f.tremor_sinusoids},
            {"min_hz", f.tremor_min_hz},
            {"max_hz", f.tremor_max_hz}}},
          {"tracking_noise", {{"translation_mm", f.tracking_noise_mm}, {"rotation_deg", f.tracking_noise_deg}}},
          {"dropped_tracking_fraction", f.dropped_tracking_fraction},
          {"flash_frames", sweep.flash_frames},
          {"false_blobs", sweep.false_blobs.size()}};
}

PointList forward_all(const GroundTruth& truth, const PointList& points) {
  PointList out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(truth.forward(p));
  return out;
}

}  // namespace

PhantomKind parse_phantom_kind(const std::string& text) {
  if (text == "colin27") return PhantomKind::kColin27;
  if (text == "ellipsoid") return PhantomKind::kEllipsoid;
  throw std::invalid_argument("unknown phantom '" + text + "' (known: colin27, ellipsoid)");
}

std::string to_string(PhantomKind kind) { return kind == PhantomKind::kColin27 ? "colin27" : "ellipsoid"; }

TruthFamily parse_truth_family(const std::string& text) {
  if (text == "fe") return TruthFamily::kFe;
  if (text == "analytic") return TruthFamily::kAnalytic;
  throw std::invalid_argument("unknown ground-truth family '" + text + "' (known: fe, analytic)");
}

SweepKind parse_sweep_kind(const std::string& text) {
  if (text == "none") return SweepKind::kNone;
  if (text == "2d") return SweepKind::k2d;
  throw std::invalid_argument("unknown sweep '" + text + "' (known: none, 2d)");
}

std::string to_string(SweepKind kind) { return kind == SweepKind::kNone ? "none" : "2d"; }

std::string to_string(TruthFamily family) { return family == TruthFamily::kFe ? "fe" : "analytic"; }

PhantomCase generate_phantom_case(const PhantomCaseOptions& options) {
  PhantomCase c;
  c.options = options;
  const std::uint64_t seed = options.seed;
  c.case_id = to_string(options.kind) + "-s" + std::to_string(seed);
  if (options.site != TumorSite::kFrontal) c.case_id.append("-").append(to_string(options.site));
  if (options.tumor.hemisphere == Hemisphere::kLeft) c.case_id.append("-left");
  if (options.truth == TruthFamily::kAnalytic) c.case_id.append("-analytic");
  if (options.amplitude_mm > 0) {
    std::ostringstream amplitude;
    amplitude << options.amplitude_mm;
    c.case_id.append("-a").append(amplitude.str());
  }
  if (options.kind == PhantomKind::kColin27) {
    const ScalarVolume t1 = read_scalar_volume(options.colin27_t1_path.empty() ? kColin27T1Path : options.colin27_t1_path);
    const LabelVolume aal = read_label_volume(options.colin27_aal_path.empty() ? kColin27AalPath : options.colin27_aal_path);
    c.anatomy = make_colin27_anatomy(t1, aal);
  } else {
    c.anatomy = make_ellipsoid_anatomy({}, seed);
  }
  c.tumor = insert_tumor(c.anatomy, options.site, options.tumor, seed);
  c.tree = grow_vascular_tree(c.anatomy, c.tumor, options.tree, seed);
  const KindDefaults& kind = options.kind == PhantomKind::kColin27 ? kColin27Defaults : kEllipsoidDefaults;
  GroundTruthOptions gt = options.ground_truth;
  gt.mesh_spacing_mm = options.mesh_spacing_mm > 0 ? options.mesh_spacing_mm : kind.mesh_mm;
  gt.drain_depth_mm = options.drain_depth_mm > 0 ? options.drain_depth_mm : kind.drain_mm;
  gt.craniotomy_radius_mm = options.craniotomy_radius_mm > 0 ? options.craniotomy_radius_mm : kind.craniotomy_mm;
  if (options.truth == TruthFamily::kFe) {
    gt.amplitude_mm = options.amplitude_mm;
    c.options.ground_truth = gt;
    c.truth = std::make_unique<GroundTruth>(simulate_brain_shift(c.anatomy, c.tumor, gt, seed));
  } else {
    if (options.amplitude_mm > 0) c.options.analytic.amplitude_mm = options.amplitude_mm;
    c.options.ground_truth = gt;
    c.truth = std::make_unique<GroundTruth>(analytic_brain_shift(c.anatomy, c.tumor, gt, c.options.analytic, seed));
  }
  c.before = pick_landmarks(c.anatomy, c.tumor, c.tree, c.truth->craniotomy().centre_ras_mm, options.landmarks);
  c.after = {forward_all(*c.truth, c.before.vessel), forward_all(*c.truth, c.before.tumor),
             forward_all(*c.truth, c.before.structure)};
  c.floor = rigid_floor(c.before.vessel, c.after.vessel, c.before.tumor, c.after.tumor);
  c.mra = render_mra(c.anatomy, c.tumor, c.tree, options.mra, seed);
  c.true_displacement = c.truth->displacement_field(c.anatomy.t1.size, c.anatomy.t1.X_ras_ijk);
  c.ultrasound = simulate_ultrasound(c.anatomy, *c.truth, c.tree, options.ultrasound, seed);
  if (options.sweep == SweepKind::k2d) {
    const auto start = std::chrono::steady_clock::now();
    c.sweep = simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, options.ultrasound, options.freehand, seed);
    c.sweep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return c;
}

std::string write_phantom_case(const PhantomCase& c, const std::string& folder) {
  namespace fs = std::filesystem;
  const fs::path dir(folder);
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw std::runtime_error("cannot create case folder '" + folder + "': " + error.message());

  nlohmann::json files = nlohmann::json::array();
  auto add = [&](const std::string& role, const std::string& name, const std::string& units) {
    files.push_back({{"role", role}, {"path", name}, {"frame", "RAS"}, {"units", units}});
    return (dir / name).string();
  };
  write_volume(add("mri", "mri_t1.nii.gz", "a.u."), c.anatomy.t1);
  write_volume(add("labels", "labels.nii.gz", "label"), c.anatomy.labels);
  write_volume(add("mra", "mra.nii.gz", "a.u."), c.mra);
  write_volume(add("doppler", "us_doppler.nii.gz", "a.u."), c.ultrasound.doppler);
  write_volume(add("bmode", "us_bmode.nii.gz", "a.u."), c.ultrasound.bmode);
  if (c.sweep) {
    const PlusTransforms poses{{kSweepTransform, c.sweep->probe_to_reference}};
    const auto add_sequence = [&](const std::string& role, const std::string& name) {
      files.push_back({{"role", role}, {"path", name}, {"frame", "Reference"}, {"units", "a.u."}, {"transform", kSweepTransform}});
      return (dir / name).string();
    };
    write_plus_sequence(add_sequence("sweep_bmode", "us_sweep_bmode.igs.mha"), c.sweep->bmode, poses,
                        {.compress = true, .image_orientation = "MF", .image_type = "BRIGHTNESS"});
    write_plus_sequence(add_sequence("sweep_doppler", "us_sweep_doppler.igs.mha"), c.sweep->doppler, poses,
                        {.compress = true, .image_orientation = "MF", .image_type = ""});
  }
  // write_volume stores vector components in LPS (imaging/image_io.h); the manifest says so.
  const std::string truth_path = add("true_displacement", "true_displacement.nii.gz", "mm");
  files.back()["component_frame"] = to_string(ComponentFrame::kLps);
  write_volume(truth_path, c.true_displacement);

  const nlohmann::json landmarks = {
      {"frame", "RAS"},
      {"units", "mm"},
      {"vessel", {{"before", points_json(c.before.vessel)}, {"after", points_json(c.after.vessel)}}},
      {"tumor", {{"before", points_json(c.before.tumor)}, {"after", points_json(c.after.tumor)}}},
      {"structure", {{"before", points_json(c.before.structure)}, {"after", points_json(c.after.structure)}}}};
  write_json(add("landmarks", "landmarks.json", "mm"), landmarks);

  nlohmann::json edges = nlohmann::json::array();
  for (const auto& e : c.tree.edges) edges.push_back({e[0], e[1]});
  const nlohmann::json tree = {{"frame", "RAS"},
                               {"units", "mm"},
                               {"points_before", points_json(c.tree.points_ras_mm)},
                               {"points_after", points_json(forward_all(*c.truth, c.tree.points_ras_mm))},
                               {"edges", edges},
                               {"radii_mm", c.tree.radii_mm}};
  write_json(add("vessel_tree", "vessel_tree.json", "mm"), tree);

  const auto& cr = c.truth->craniotomy();
  const nlohmann::json craniotomy = {{"frame", "RAS"},
                                     {"units", "mm"},
                                     {"centre", cr.centre_ras_mm},
                                     {"normal", cr.outward_normal},
                                     {"radius_mm", cr.radius_mm},
                                     {"probe_axis", c.ultrasound.probe_axis},
                                     {"footprint_after", points_json(c.ultrasound.footprint_ras_mm)}};
  write_json(add("craniotomy", "craniotomy.json", "mm"), craniotomy);

  const auto& report = c.truth->report();
  nlohmann::json manifest = {{"case_id", c.case_id},
                             {"files", files},
                             {"initial_vessel_mm", c.floor.initial_vessel_mm},
                             {"initial_tumor_mm", c.floor.initial_tumor_mm},
                             {"best_rigid_vessel_mm", c.floor.best_rigid_vessel_mm},
                             {"best_rigid_tumor_mm", c.floor.best_rigid_tumor_mm},
                             {"joint_rigid_tumor_mm", c.floor.joint_rigid_tumor_mm},
                             {"max_shift_mm", report.max_displacement_mm},
                             {"seed", c.options.seed},
                             {"site", to_string(c.options.site)},
                             {"hemisphere", to_string(c.options.tumor.hemisphere)},
                             {"vessel_landmarks", c.before.vessel.size()},
                             {"tumor_landmarks", c.before.tumor.size()},
                             {"structure_points", c.before.structure.size()},
                             {"ground_truth_mesh_mm", c.options.ground_truth.mesh_spacing_mm},
                             {"drain_depth_mm", c.options.ground_truth.drain_depth_mm},
                             {"craniotomy_radius_mm", c.options.ground_truth.craniotomy_radius_mm},
                             {"ground_truth_nodes", report.nodes},
                             {"truth", truth_json(c.options, report)},
                             {"us_voxel_mm", c.options.ultrasound.voxel_mm}};
  if (c.sweep) manifest["sweep"] = sweep_json(*c.sweep, c.options, kSweepTransform);
  const fs::path manifest_path = dir / "case.json";
  write_json(manifest_path, manifest, 1);
  return manifest_path.string();
}

}  // namespace brainshift
