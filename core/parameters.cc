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
      {"constraints.max_vessel_force_n", "f_max of eq. 25, N per vessel row",
       [](Parameters& p) -> double& { return p.constraints.max_vessel_force_n; }, {}},
      {"solver.max_steps", "linearized static steps, count",
       {}, [](Parameters& p) -> int& { return p.solver.max_steps; }},
      {"solver.step_tolerance_mm", "stop when max nodal increment < this, mm",
       [](Parameters& p) -> double& { return p.solver.step_tolerance_mm; }, {}},
      {"solver.pgs_max_iterations", "Gauss-Seidel sweeps per step, count",
       {}, [](Parameters& p) -> int& { return p.solver.pgs_max_iterations; }},
      {"solver.pgs_tolerance_mm", "floor of a step's PGS residual, mm",
       [](Parameters& p) -> double& { return p.solver.pgs_tolerance_mm; }, {}},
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
  require(c.max_vessel_force_n > 0, "constraints.max_vessel_force_n", c.max_vessel_force_n, "> 0");
  const auto& s = solver;
  require(s.max_steps >= 1, "solver.max_steps", s.max_steps, ">= 1");
  require(s.step_tolerance_mm > 0, "solver.step_tolerance_mm", s.step_tolerance_mm, "> 0");
  require(s.pgs_max_iterations >= 1, "solver.pgs_max_iterations", s.pgs_max_iterations, ">= 1");
  require(s.pgs_tolerance_mm > 0, "solver.pgs_tolerance_mm", s.pgs_tolerance_mm, "> 0");
}

Parameters load_parameters_yaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open parameter file '" + path + "'");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("parameter file '" + path + "' is not valid YAML: " + e.what());
  }
  Parameters p;
  if (root.IsNull()) return p;
  if (!root.IsMap()) throw std::runtime_error("parameter file '" + path + "': top level must be a map");
  for (const auto& section : root) {
    const std::string section_name = section.first.as<std::string>();
    if (!section.second.IsMap()) {
      throw std::runtime_error("parameter file '" + path + "': section '" + section_name +
                               "' must be a map");
    }
    for (const auto& item : section.second) {
      const std::string key = section_name + "." + item.first.as<std::string>();
      try {
        set_from_text(p, find_entry(key), item.second.as<std::string>());
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error("parameter file '" + path + "': " + e.what());
      }
    }
  }
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("parameter file '" + path + "': " + e.what());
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
