#include "core/parameters.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

// A parameter's key, unit comment and accessors, so that loading, overriding and
// printing share one table.
struct Entry {
  std::string key;
  std::string comment;
  std::function<double&(Parameters&)> real;  // set for real-valued keys
  std::function<int&(Parameters&)> integer;  // set for integer keys
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> table = {
      {"labels.brain", "label number", {}, [](Parameters& p) -> int& { return p.labels.brain; }},
      {"labels.tumor", "label number", {}, [](Parameters& p) -> int& { return p.labels.tumor; }},
      {"labels.falx", "label number", {}, [](Parameters& p) -> int& { return p.labels.falx; }},
      {"labels.tentorium", "label number", {}, [](Parameters& p) -> int& { return p.labels.tentorium; }},
      {"labels.cerebellum", "label number (excluded from the model)", {},
       [](Parameters& p) -> int& { return p.labels.cerebellum; }},
      {"labels.brainstem", "label number (its base is fixed)", {},
       [](Parameters& p) -> int& { return p.labels.brainstem; }},
      {"model.cell_size_mm", "tet size in the brain (CGAL cell_size), mm",
       [](Parameters& p) -> double& { return p.model.cell_size_mm; }, {}},
      {"model.tumor_cell_size_mm", "tet size in the tumor, mm",
       [](Parameters& p) -> double& { return p.model.tumor_cell_size_mm; }, {}},
      {"model.facet_distance_mm", "boundary approximation error, mm",
       [](Parameters& p) -> double& { return p.model.facet_distance_mm; }, {}},
      {"model.surface_spacing_mm", "collision/dura surface edge length, mm",
       [](Parameters& p) -> double& { return p.model.surface_spacing_mm; }, {}},
      {"model.omega_distance_mm", "surface within this of falx/tentorium slides (Omega), mm",
       [](Parameters& p) -> double& { return p.model.omega_distance_mm; }, {}},
      {"model.fixed_base_height_mm", "nodes this close above the brainstem base are fixed, mm",
       [](Parameters& p) -> double& { return p.model.fixed_base_height_mm; }, {}},
      {"model.mra_crop_margin_mm", "MRA crop = tumor box grown by this, mm",
       [](Parameters& p) -> double& { return p.model.mra_crop_margin_mm; }, {}},
      {"model.skeleton_spacing_mm", "skeleton B-spline resampling step, mm",
       [](Parameters& p) -> double& { return p.model.skeleton_spacing_mm; }, {}},
      {"model.mra_centreline_radius_mm", "sub-voxel MRA centrelines: cross-section searched, mm; 0: off",
       [](Parameters& p) -> double& { return p.model.mra_centreline_radius_mm; }, {}},
      {"model.mesh_seed", "seed of the mesher's random generator", {},
       [](Parameters& p) -> int& { return p.model.mesh_seed; }},
      {"material.youngs_modulus_brain_n_per_mm2", "E brain, N/mm^2 (1.5 kPa)",
       [](Parameters& p) -> double& { return p.material.youngs_modulus_brain_n_per_mm2; }, {}},
      {"material.youngs_modulus_tumor_n_per_mm2", "E tumor, N/mm^2 (10 kPa)",
       [](Parameters& p) -> double& { return p.material.youngs_modulus_tumor_n_per_mm2; }, {}},
      {"material.poisson_ratio", "nu, dimensionless, (-1, 0.5)",
       [](Parameters& p) -> double& { return p.material.poisson_ratio; }, {}},
      {"constraints.vessel_decimation_mm", "US vessel skeleton sampling, mm",
       [](Parameters& p) -> double& { return p.constraints.vessel_decimation_mm; }, {}},
      {"constraints.footprint_decimation_mm", "probe footprint sampling, mm",
       [](Parameters& p) -> double& { return p.constraints.footprint_decimation_mm; }, {}},
      {"constraints.outlier_threshold_mm", "d_t of eq. 24, mm",
       [](Parameters& p) -> double& { return p.constraints.outlier_threshold_mm; }, {}},
      {"constraints.max_vessel_force_n", "f_max of eq. 25, N per vessel row; 0: derived (core/contact_force_bound.h)",
       [](Parameters& p) -> double& { return p.constraints.max_vessel_force_n; }, {}},
      {"constraints.probe_face_roughness_mm", "largest RMS deviation of the footprint from its local plane at a probe row, mm",
       [](Parameters& p) -> double& { return p.constraints.probe_face_roughness_mm; }, {}},
      {"constraints.probe_max_indentation_mm", "deepest local dent of one probe row (sets its force bound), mm",
       [](Parameters& p) -> double& { return p.constraints.probe_max_indentation_mm; }, {}},
      {"constraints.probe_rows", "1: beta rows from the probe footprint; 0: none (ablation)",
       {}, [](Parameters& p) -> int& { return p.constraints.probe_rows; }},
      {"constraints.vessel_rows", "1: Phi rows from the US vessels; 0: none (ablation)",
       {}, [](Parameters& p) -> int& { return p.constraints.vessel_rows; }},
      {"constraints.vessel_pairing", "0: nearest MRA segment now; 1: nearest after a rigid vessel fit",
       {}, [](Parameters& p) -> int& { return p.constraints.vessel_pairing; }},
      {"solver.max_steps", "linearized static steps, count",
       {}, [](Parameters& p) -> int& { return p.solver.max_steps; }},
      {"solver.max_redetections", "contact detections after the first, count",
       {}, [](Parameters& p) -> int& { return p.solver.max_redetections; }},
      {"solver.step_tolerance_mm", "stop when residual and violation < this, mm",
       [](Parameters& p) -> double& { return p.solver.step_tolerance_mm; }, {}},
      {"solver.pgs_max_iterations", "Gauss-Seidel sweeps of a constraint solve whose active-set guesses cycle, count",
       {}, [](Parameters& p) -> int& { return p.solver.pgs_max_iterations; }},
      {"solver.pgs_tolerance_mm", "floor of a step's constraint-solve residual, mm",
       [](Parameters& p) -> double& { return p.solver.pgs_tolerance_mm; }, {}},
      {"solver.barrier_volume_ratio", "J_min of the compression barrier, V / V0; 0: off",
       [](Parameters& p) -> double& { return p.solver.barrier_volume_ratio; }, {}},
      {"intraop.doppler_threshold", "Doppler vessel threshold, image units; 0: automatic",
       [](Parameters& p) -> double& { return p.intraop.doppler_threshold; }, {}},
      {"intraop.doppler_centreline_radius_mm", "sub-voxel Doppler centrelines: cross-section searched, mm; 0: off",
       [](Parameters& p) -> double& { return p.intraop.doppler_centreline_radius_mm; }, {}},
      {"intraop.doppler_edge_one_sided",
       "Doppler points of a vessel the sweep's edge cuts: one-sided Phi row across the edge; 0: off", {},
       [](Parameters& p) -> int& { return p.intraop.doppler_edge_one_sided; }},
      {"intraop.doppler_edge_margin_mm", "cut by the sweep's edge: nearer than the vessel's radius + this, mm",
       [](Parameters& p) -> double& { return p.intraop.doppler_edge_margin_mm; }, {}},
      {"intraop.doppler_mask_centring_radius_mm",
       "Doppler points not cut by the sweep's edge: moved to their mask's middle within this, mm; 0: off",
       [](Parameters& p) -> double& { return p.intraop.doppler_mask_centring_radius_mm; }, {}},
      {"intraop.doppler_edge_centring_radius_mm",
       "cut by the sweep's edge: re-centred along it on the Doppler mask within this, mm; 0: off",
       [](Parameters& p) -> double& { return p.intraop.doppler_edge_centring_radius_mm; }, {}},
      {"intraop.bmode_threshold", "B-mode footprint threshold, image units; 0: automatic",
       [](Parameters& p) -> double& { return p.intraop.bmode_threshold; }, {}},
      {"intraop.craniotomy_margin_mm", "dura contacts this close to the footprint are off, mm",
       [](Parameters& p) -> double& { return p.intraop.craniotomy_margin_mm; }, {}},
      {"intraop.rigid_prealign", "rigid pre-alignment of the US data: 0 never, 1 always, 2 on a localization error",
       {},
       [](Parameters& p) -> int& { return p.intraop.rigid_prealign; }},
      {"intraop.footprint_outside_limit_mm", "footprint median farther outside the brain: localization error, mm",
       [](Parameters& p) -> double& { return p.intraop.footprint_outside_limit_mm; }, {}},
      {"intraop.background_value", "warped-image value where the brain has left, image units",
       [](Parameters& p) -> double& { return p.intraop.background_value; }, {}},
      {"intraop.probe_face", "1: transducer on the k = 0 side of the B-mode grid; 0: unknown", {},
       [](Parameters& p) -> int& { return p.intraop.probe_face; }},
      {"intraop.min_vessel_points", "fewer US vessel points: result flagged too sparse, count", {},
       [](Parameters& p) -> int& { return p.intraop.min_vessel_points; }},
      {"intraop.field_spacing_mm", "grid spacing of the displacement field, mm; 0: the MRI grid",
       [](Parameters& p) -> double& { return p.intraop.field_spacing_mm; }, {}},
      {"reconstruction.spacing_mm", "voxel size of volumes reconstructed from tracked 2D frames, mm",
       [](Parameters& p) -> double& { return p.reconstruction.spacing_mm; }, {}},
      {"reconstruction.hole_fill_radius_voxels", "hole-filling kernel half-width, voxels; 0: none", {},
       [](Parameters& p) -> int& { return p.reconstruction.hole_fill_radius_voxels; }},
      {"reconstruction.min_frames", "fewer usable frames is an error, count", {},
       [](Parameters& p) -> int& { return p.reconstruction.min_frames; }},
      {"reconstruction.min_sweep_length_mm", "a sweep spanning less is an error, mm",
       [](Parameters& p) -> double& { return p.reconstruction.min_sweep_length_mm; }, {}},
      {"reconstruction.time_offset_s", "tracker-to-video offset: frame at t has the pose stamped t + this, s",
       [](Parameters& p) -> double& { return p.reconstruction.time_offset_s; }, {}},
      {"reconstruction.max_pose_gap_s", "a frame this far from the nearest pose on either side has none, s",
       [](Parameters& p) -> double& { return p.reconstruction.max_pose_gap_s; }, {}},
      {"reconstruction.max_frames", "frames held per streamed acquisition, count", {},
       [](Parameters& p) -> int& { return p.reconstruction.max_frames; }},
      {"reconstruction.max_megabytes", "frame bytes held per streamed acquisition, MB (10^6 bytes)",
       [](Parameters& p) -> double& { return p.reconstruction.max_megabytes; }, {}},
      {"reconstruction.max_duration_s", "first to last frame of one streamed acquisition, s",
       [](Parameters& p) -> double& { return p.reconstruction.max_duration_s; }, {}},
  };
  return table;
}

const Entry& find_entry(const std::string& key) {
  for (const Entry& e : entries()) {
    if (e.key == key) return e;
  }
  throw std::invalid_argument("unknown parameter '" + key + "'");
}

void set_from_text(Parameters& p, const Entry& e, const std::string& text) {
  std::size_t used = 0;
  try {
    if (e.integer) {
      const long v = std::stol(text, &used);
      if (used == text.size()) {
        e.integer(p) = static_cast<int>(v);
        return;
      }
    } else {
      const double v = std::stod(text, &used);
      if (used == text.size()) {
        e.real(p) = v;
        return;
      }
    }
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("parameter '" + e.key + "': '" + text + "' is not " +
                              (e.integer ? "an integer" : "a number"));
}

void require(bool ok, const std::string& key, double value, const std::string& range) {
  if (!ok) {
    std::ostringstream s;
    s << "parameter '" << key << "' = " << value << " is out of range: must be " << range;
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

void Parameters::validate() const {
  const std::vector<std::pair<std::string, int>> label_numbers = {
      {"labels.brain", labels.brain},         {"labels.tumor", labels.tumor},
      {"labels.falx", labels.falx},           {"labels.tentorium", labels.tentorium},
      {"labels.cerebellum", labels.cerebellum}, {"labels.brainstem", labels.brainstem}};
  for (std::size_t a = 0; a < label_numbers.size(); ++a) {
    require(label_numbers[a].second >= 1 && label_numbers[a].second <= 65535, label_numbers[a].first,
            label_numbers[a].second, "in [1, 65535]");
    for (std::size_t b = 0; b < a; ++b) {
      require(label_numbers[a].second != label_numbers[b].second, label_numbers[a].first,
              label_numbers[a].second, "different from " + label_numbers[b].first);
    }
  }
  const auto& g = model;
  const auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  require(in(g.cell_size_mm, 1, 30), "model.cell_size_mm", g.cell_size_mm, "in [1, 30]");
  require(in(g.tumor_cell_size_mm, 1, 30), "model.tumor_cell_size_mm", g.tumor_cell_size_mm, "in [1, 30]");
  require(in(g.facet_distance_mm, 0.1, 10), "model.facet_distance_mm", g.facet_distance_mm, "in [0.1, 10]");
  require(in(g.surface_spacing_mm, 1, 30), "model.surface_spacing_mm", g.surface_spacing_mm, "in [1, 30]");
  require(in(g.omega_distance_mm, 0, 30), "model.omega_distance_mm", g.omega_distance_mm, "in [0, 30]");
  require(in(g.fixed_base_height_mm, 1e-9, 50), "model.fixed_base_height_mm", g.fixed_base_height_mm,
          "in (0, 50]");
  require(in(g.mra_crop_margin_mm, 0, 200), "model.mra_crop_margin_mm", g.mra_crop_margin_mm, "in [0, 200]");
  require(in(g.skeleton_spacing_mm, 0.2, 10), "model.skeleton_spacing_mm", g.skeleton_spacing_mm,
          "in [0.2, 10]");
  require(g.mra_centreline_radius_mm == 0 || in(g.mra_centreline_radius_mm, 0.5, 5), "model.mra_centreline_radius_mm",
          g.mra_centreline_radius_mm, "0 or in [0.5, 5]");
  require(g.mesh_seed >= 0, "model.mesh_seed", g.mesh_seed, ">= 0");
  const auto& m = material;
  require(std::isfinite(m.youngs_modulus_brain_n_per_mm2) && m.youngs_modulus_brain_n_per_mm2 > 0,
          "material.youngs_modulus_brain_n_per_mm2", m.youngs_modulus_brain_n_per_mm2, "> 0");
  require(std::isfinite(m.youngs_modulus_tumor_n_per_mm2) && m.youngs_modulus_tumor_n_per_mm2 > 0,
          "material.youngs_modulus_tumor_n_per_mm2", m.youngs_modulus_tumor_n_per_mm2, "> 0");
  require(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5, "material.poisson_ratio",
          m.poisson_ratio, "in (-1, 0.5)");
  const auto& c = constraints;
  require(c.vessel_decimation_mm > 0, "constraints.vessel_decimation_mm", c.vessel_decimation_mm, "> 0");
  require(c.footprint_decimation_mm > 0, "constraints.footprint_decimation_mm",
          c.footprint_decimation_mm, "> 0");
  require(c.outlier_threshold_mm > 0, "constraints.outlier_threshold_mm", c.outlier_threshold_mm, "> 0");
  require(c.max_vessel_force_n >= 0, "constraints.max_vessel_force_n", c.max_vessel_force_n, ">= 0 (0: derived)");
  require(c.probe_face_roughness_mm > 0, "constraints.probe_face_roughness_mm", c.probe_face_roughness_mm, "> 0");
  require(in(c.probe_max_indentation_mm, 1e-9, 20), "constraints.probe_max_indentation_mm",
          c.probe_max_indentation_mm, "in (0, 20]");
  require(c.probe_rows == 0 || c.probe_rows == 1, "constraints.probe_rows", c.probe_rows, "0 or 1");
  require(c.vessel_rows == 0 || c.vessel_rows == 1, "constraints.vessel_rows", c.vessel_rows, "0 or 1");
  require(c.vessel_pairing == 0 || c.vessel_pairing == 1, "constraints.vessel_pairing", c.vessel_pairing, "0 or 1");
  const auto& s = solver;
  require(s.max_steps >= 1, "solver.max_steps", s.max_steps, ">= 1");
  require(s.max_redetections >= 0 && s.max_redetections <= 10, "solver.max_redetections", s.max_redetections,
          "in [0, 10]");
  require(s.step_tolerance_mm > 0, "solver.step_tolerance_mm", s.step_tolerance_mm, "> 0");
  require(s.pgs_max_iterations >= 1, "solver.pgs_max_iterations", s.pgs_max_iterations, ">= 1");
  require(s.pgs_tolerance_mm > 0, "solver.pgs_tolerance_mm", s.pgs_tolerance_mm, "> 0");
  require(s.barrier_volume_ratio >= 0 && s.barrier_volume_ratio < 1, "solver.barrier_volume_ratio",
          s.barrier_volume_ratio, "in [0, 1)");
  const auto& i = intraop;
  require(in(i.doppler_threshold, 0, 1e30), "intraop.doppler_threshold", i.doppler_threshold, ">= 0");
  require(i.doppler_centreline_radius_mm == 0 || in(i.doppler_centreline_radius_mm, 0.5, 5),
          "intraop.doppler_centreline_radius_mm", i.doppler_centreline_radius_mm, "0 or in [0.5, 5]");
  require(i.doppler_edge_one_sided == 0 || i.doppler_edge_one_sided == 1, "intraop.doppler_edge_one_sided",
          i.doppler_edge_one_sided, "0 or 1");
  require(in(i.doppler_edge_margin_mm, 0, 5), "intraop.doppler_edge_margin_mm", i.doppler_edge_margin_mm, "in [0, 5]");
  require(i.doppler_mask_centring_radius_mm == 0 || in(i.doppler_mask_centring_radius_mm, 1, 5),
          "intraop.doppler_mask_centring_radius_mm", i.doppler_mask_centring_radius_mm, "0 or in [1, 5]");
  require(i.doppler_edge_centring_radius_mm == 0 || in(i.doppler_edge_centring_radius_mm, 1, 5),
          "intraop.doppler_edge_centring_radius_mm", i.doppler_edge_centring_radius_mm, "0 or in [1, 5]");
  require(in(i.bmode_threshold, 0, 1e30), "intraop.bmode_threshold", i.bmode_threshold, ">= 0");
  require(in(i.craniotomy_margin_mm, 0, 50), "intraop.craniotomy_margin_mm", i.craniotomy_margin_mm, "in [0, 50]");
  require(i.rigid_prealign >= 0 && i.rigid_prealign <= 2, "intraop.rigid_prealign", i.rigid_prealign, "0, 1 or 2");
  require(i.footprint_outside_limit_mm > 0 && i.footprint_outside_limit_mm <= 25, "intraop.footprint_outside_limit_mm",
          i.footprint_outside_limit_mm, "in (0, 25]");
  require(std::isfinite(i.background_value), "intraop.background_value", i.background_value, "finite");
  require(i.probe_face == 0 || i.probe_face == 1, "intraop.probe_face", i.probe_face, "0 or 1");
  require(i.min_vessel_points >= 0, "intraop.min_vessel_points", i.min_vessel_points, ">= 0");
  require(i.field_spacing_mm == 0 || in(i.field_spacing_mm, 0.5, 10), "intraop.field_spacing_mm", i.field_spacing_mm,
          "0 or in [0.5, 10]");
  const auto& r = reconstruction;
  require(in(r.spacing_mm, 0.1, 5), "reconstruction.spacing_mm", r.spacing_mm, "in [0.1, 5]");
  require(r.hole_fill_radius_voxels >= 0 && r.hole_fill_radius_voxels <= 5, "reconstruction.hole_fill_radius_voxels",
          r.hole_fill_radius_voxels, "in [0, 5]");
  require(r.min_frames >= 1 && r.min_frames <= 100000, "reconstruction.min_frames", r.min_frames, "in [1, 100000]");
  require(in(r.min_sweep_length_mm, 0, 500), "reconstruction.min_sweep_length_mm", r.min_sweep_length_mm, "in [0, 500]");
  require(in(r.time_offset_s, -2, 2), "reconstruction.time_offset_s", r.time_offset_s, "in [-2, 2]");
  require(in(r.max_pose_gap_s, 1e-9, 5), "reconstruction.max_pose_gap_s", r.max_pose_gap_s, "in (0, 5]");
  require(r.max_frames >= 1 && r.max_frames <= 100000, "reconstruction.max_frames", r.max_frames, "in [1, 100000]");
  require(in(r.max_megabytes, 1e-9, 16384), "reconstruction.max_megabytes", r.max_megabytes, "in (0, 16384]");
  require(in(r.max_duration_s, 1e-9, 3600), "reconstruction.max_duration_s", r.max_duration_s, "in (0, 3600]");
}

Parameters load_parameters_yaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open parameter file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  return parse_parameters_yaml(text.str(), "parameter file '" + path + "'");
}

Parameters parse_parameters_yaml(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(origin + " is not valid YAML: " + e.what());
  }
  Parameters p;
  if (root.IsNull()) return p;
  if (!root.IsMap()) throw std::runtime_error(origin + ": top level must be a map");
  for (const auto& section : root) {
    const std::string section_name = section.first.as<std::string>();
    if (!section.second.IsMap()) {
      throw std::runtime_error(origin + ": section '" + section_name + "' must be a map");
    }
    for (const auto& item : section.second) {
      const std::string key = section_name + "." + item.first.as<std::string>();
      try {
        set_from_text(p, find_entry(key), item.second.as<std::string>());
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(origin + ": " + e.what());
      }
    }
  }
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(origin + ": " + e.what());
  }
  return p;
}

void apply_parameter_override(Parameters& parameters, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("override '" + assignment + "' is not of the form key=value");
  }
  Parameters candidate = parameters;
  set_from_text(candidate, find_entry(assignment.substr(0, eq)), assignment.substr(eq + 1));
  candidate.validate();
  parameters = candidate;  // only a valid set replaces the current one
}

std::string to_yaml(const Parameters& parameters) {
  Parameters p = parameters;
  std::ostringstream out;
  out.precision(12);
  std::string section;
  for (const Entry& e : entries()) {
    const std::string sec = e.key.substr(0, e.key.find('.'));
    if (sec != section) {
      section = sec;
      out << sec << ":\n";
    }
    out << "  " << e.key.substr(e.key.find('.') + 1) << ": ";
    if (e.integer) out << e.integer(p); else out << e.real(p);
    out << "  # " << e.comment << "\n";
  }
  return out.str();
}

}  // namespace brainshift
