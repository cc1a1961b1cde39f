#include "core/parameters.h"

#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>

using namespace brainshift;

namespace {

std::string write_temp(const std::string& text) {
  const std::string path = "/tmp/brainshift_parameters_test_" + std::to_string(std::hash<std::string>{}(text)) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("config/brainshift.yaml holds exactly the compiled-in defaults", "[parameters]") {
  const Parameters file = load_parameters_yaml(BRAINSHIFT_DEFAULT_CONFIG);
  CHECK(to_yaml(file) == to_yaml(Parameters{}));
}

TEST_CASE("the YAML printout loads back to the same parameters", "[parameters]") {
  Parameters p;
  p.material.poisson_ratio = 0.4;
  p.solver.max_steps = 7;
  const Parameters back = load_parameters_yaml(write_temp(to_yaml(p)));
  CHECK(back.material.poisson_ratio == 0.4);
  CHECK(back.solver.max_steps == 7);
}

TEST_CASE("overrides apply one key and refuse bad ones without changing anything", "[parameters]") {
  Parameters p;
  apply_parameter_override(p, "constraints.outlier_threshold_mm=2.5");
  CHECK(p.constraints.outlier_threshold_mm == 2.5);
  CHECK_THROWS_WITH(apply_parameter_override(p, "material.poisson_ratio=0.5"),
                    Catch::Contains("material.poisson_ratio") && Catch::Contains("0.5"));
  CHECK(p.material.poisson_ratio == 0.45);
  CHECK_THROWS_WITH(apply_parameter_override(p, "solver.max_steps=ten"), Catch::Contains("not an integer"));
  CHECK_THROWS_WITH(apply_parameter_override(p, "solver.nonsense=1"), Catch::Contains("unknown parameter"));
  CHECK_THROWS_WITH(apply_parameter_override(p, "noequals"), Catch::Contains("key=value"));
}

TEST_CASE("parameter files with errors are refused naming the file and the key", "[parameters]") {
  CHECK_THROWS_WITH(load_parameters_yaml("/nonexistent/brainshift.yaml"), Catch::Contains("cannot open"));
  CHECK_THROWS_WITH(load_parameters_yaml(write_temp("material:\n  youngs_modulus_brain_n_per_mm2: -1\n")),
                    Catch::Contains("youngs_modulus_brain_n_per_mm2"));
  CHECK_THROWS_WITH(load_parameters_yaml(write_temp("material:\n  poison_ratio: 0.3\n")),
                    Catch::Contains("unknown parameter 'material.poison_ratio'"));
  CHECK_THROWS_WITH(load_parameters_yaml(write_temp("material: [1, 2\n")), Catch::Contains("not valid YAML"));
}
