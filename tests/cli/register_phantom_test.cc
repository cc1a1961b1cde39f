// `brainshift register` and `brainshift evaluate` on the ellipsoid phantom as a user runs
// them: the biomechanical registration corrects most of the tumor shift and of the
// vessel shift and beats the rigid baseline on both. Measured (default configuration,
// seed 1, the phantom of issue 13 items 1-2, whose MRA shows the thin vessels too, so
// that rigid vessel ICP works): ours 89.8% of the tumor and 76.2% of the vessel shift
// corrected, rigid 76.6% and 36.8% (0.61 against 1.39 mm of tumor error; seeds 2 and 3:
// 88.2 / 68.1% against 78.4 / 42.7%, 87.6 / 71.9% against 78.3 / 47.9%). With the
// vessel pairing of §6.2.4 (constraints.vessel_pairing = 0) ours corrected 70.6% of the
// tumor shift, less than rigid; with the paper's probe rows 74.6%, partly by
// over-indenting. The other checks ask for half of the tumor shift and a quarter of the
// vessel shift.
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

using namespace brainshift::cli_testing;

namespace {

nlohmann::json json_in(const std::string& log) {
  const auto begin = log.find('{'), end = log.rfind('}');
  REQUIRE(begin != std::string::npos);
  return nlohmann::json::parse(log.substr(begin, end - begin + 1));
}

nlohmann::json provenance_of(const std::string& out) {
  std::ifstream in(out + "/provenance.json");
  return nlohmann::json::parse(in);
}

}  // namespace

TEST_CASE("register corrects the ellipsoid phantom's shift and beats the rigid baseline on the vessels and the tumor", "[cli]") {
  const std::string case_dir = phantom_case().string();
  REQUIRE(run_brainshift({"register", "--case", case_dir}, "register").status == 0);
  REQUIRE(run_brainshift({"register", "--case", case_dir, "--method", "rigid"}, "register-rigid").status == 0);
  // The points the vessel rows pulled are written, as many as the extraction reports.
  const std::filesystem::path registration = std::filesystem::path(case_dir) / "registration";
  const int vessel_points = provenance_of(registration.string())["extraction"]["vessel_points"].get<int>();
  REQUIRE(vessel_points > 0);
  std::ifstream points_file(registration / "us_vessel_points.vtp");
  const std::string points_vtp((std::istreambuf_iterator<char>(points_file)), std::istreambuf_iterator<char>());
  CHECK(points_vtp.find("NumberOfPoints=\"" + std::to_string(vessel_points) + "\"") != std::string::npos);
  CHECK(points_vtp.find("one_sided_across_edge") != std::string::npos);
  const Outcome scored = run_brainshift({"evaluate", "--case", case_dir, "--json"}, "evaluate");
  REQUIRE(scored.status == 0);
  // The log holds spdlog lines around the JSON object.
  const auto begin = scored.log.find('{'), end = scored.log.rfind('}');
  REQUIRE(begin != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(scored.log.substr(begin, end - begin + 1));
  INFO(j.dump(2));
  CHECK(j["tumor_after_mm"].get<double>() < 0.5 * j["tumor_before_mm"].get<double>());
  CHECK(j["vessel_after_mm"].get<double>() < 0.75 * j["vessel_before_mm"].get<double>());
  CHECK(j["tumor_after_mm"].get<double>() < j["tumor_rigid_mm"].get<double>());
  CHECK(j["vessel_after_mm"].get<double>() < j["vessel_rigid_mm"].get<double>());
  // The dense score over the brain voxels, with the true field read in the frame its
  // case.json states: the correction lowers it too.
  CHECK(j["field_voxels"].get<int>() > 1000);
  CHECK(j["field_after_mm"].get<double>() < j["field_before_mm"].get<double>());
  // The true tree's nodes in the US view: scored for both fields, and corrected.
  CHECK(j["vessel_view_nodes"].get<int>() > 10);
  CHECK(j["vessel_view_after_mm"].get<double>() < j["vessel_view_before_mm"].get<double>());
  CHECK(j.contains("vessel_view_rigid_mm"));
  // Read with the wrong component frame, our own field scores worse: the frame is honoured.
  const Outcome wrong =
      run_brainshift({"evaluate", "--case", case_dir, "--field-components", "RAS", "--json"}, "evaluate-ras");
  REQUIRE(wrong.status == 0);
  const auto wb = wrong.log.find('{'), we = wrong.log.rfind('}');
  const nlohmann::json w = nlohmann::json::parse(wrong.log.substr(wb, we - wb + 1));
  CHECK(w["field_after_mm"].get<double>() > j["field_after_mm"].get<double>());
}

TEST_CASE("register on the ellipsoid phantom reaches a converged equilibrium, stable in its tolerance", "[cli]") {
  // The convergence targets of issue 12 on the phantom case (seed 1, defaults), and the
  // tumor error moving by less than 0.3 mm when the tolerance goes from 0.1 to 0.01 mm
  // (measured: 1.94 and 1.94 mm).
  const std::string case_dir = phantom_case().string();
  double tumor_after_mm[2] = {0, 0};
  const std::string tolerances[2] = {"0.1", "0.01"};
  for (int k = 0; k < 2; ++k) {
    const std::string out = (work_folder() / ("converged-" + tolerances[k])).string();
    const Outcome r = run_brainshift({"register", "--case", case_dir, "--out", out, "--set",
                                      "solver.step_tolerance_mm=" + tolerances[k], "--set", "solver.max_steps=60"},
                                     "converged-" + tolerances[k]);
    INFO(r.log);
    REQUIRE(r.status == 0);
    const nlohmann::json reg = provenance_of(out)["registration"];
    INFO(reg.dump(2));
    const double tolerance = std::stod(tolerances[k]);
    CHECK(reg["status"] == "converged");
    CHECK(reg["residual_mm"].get<double>() < tolerance);
    CHECK(reg["violation_mm"].get<double>() < tolerance);
    CHECK(reg["inverted_elements"] == 0);
    const auto& beta = reg["constraints"]["beta_probe_unilateral"];
    REQUIRE(beta["rows"].get<int>() > 0);
    CHECK(beta["at_force_bound"].get<int>() * 4 <= beta["rows"].get<int>());
    // The probe filter accounts for every node under the face: a row, a rough face or a
    // depth outlier.
    const auto& filter = reg["probe_filter"];
    CHECK(filter["kept"] == beta["rows"]);
    CHECK(filter["kept"].get<int>() + filter["rough_rejected"].get<int>() + filter["outliers_rejected"].get<int>() ==
          filter["candidates"].get<int>());
    const Outcome scored =
        run_brainshift({"evaluate", "--case", case_dir, "--field", out + "/displacement_field.nii", "--json"},
                       "evaluate-" + tolerances[k]);
    REQUIRE(scored.status == 0);
    tumor_after_mm[k] = json_in(scored.log)["tumor_after_mm"].get<double>();
  }
  CAPTURE(tumor_after_mm[0], tumor_after_mm[1]);
  CHECK(std::abs(tumor_after_mm[0] - tumor_after_mm[1]) < 0.3);
}

TEST_CASE("register --continue-from starts from a converged result of the same bundle, and refuses any other", "[cli]") {
  // Issue 12's stability target: the tumor error moves by less than 0.3 mm between a start
  // from rest and a start from the previous result.
  const std::string case_dir = phantom_case().string();
  const std::string rest = (work_folder() / "continue-rest").string(), again = (work_folder() / "continue-again").string();
  REQUIRE(run_brainshift({"register", "--case", case_dir, "--out", rest}, "continue-rest").status == 0);
  const Outcome continued = run_brainshift({"register", "--case", case_dir, "--out", again, "--continue-from", rest},
                                           "continue-again");
  INFO(continued.log);
  REQUIRE(continued.status == 0);
  CHECK(provenance_of(again)["registration"]["status"] == "converged");
  CHECK(provenance_of(again)["inputs"].contains("continue_from"));
  double tumor_mm[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const std::string out = k == 0 ? rest : again;
    const Outcome scored = run_brainshift({"evaluate", "--case", case_dir, "--field", out + "/displacement_field.nii", "--json"},
                                          "continue-evaluate-" + std::to_string(k));
    REQUIRE(scored.status == 0);
    tumor_mm[k] = json_in(scored.log)["tumor_after_mm"].get<double>();
  }
  CAPTURE(tumor_mm[0], tumor_mm[1]);
  CHECK(std::abs(tumor_mm[0] - tumor_mm[1]) < 0.3);

  // Refusals, each naming what is wrong.
  const auto refused = [&](std::vector<std::string> extra, const std::string& log, const std::string& why) {
    std::vector<std::string> a = {"register", "--case", case_dir, "--out", (work_folder() / log).string()};
    a.insert(a.end(), extra.begin(), extra.end());
    const Outcome r = run_brainshift(a, log);
    INFO(r.log);
    CHECK(r.status != 0);
    CHECK(r.log.find(why) != std::string::npos);
  };
  refused({"--continue-from", (work_folder() / "no-such-run").string()}, "continue-missing", "no provenance");
  refused({"--continue-from", rest, "--method", "rigid"}, "continue-rigid", "goes with the biomechanical method");
  // A result of another bundle: the same folder with its provenance's bundle checksum changed.
  const std::filesystem::path other = work_folder() / "continue-other";
  std::filesystem::create_directories(other);
  std::filesystem::copy_file(std::filesystem::path(rest) / "deformed_mesh.vtu", other / "deformed_mesh.vtu",
                             std::filesystem::copy_options::overwrite_existing);
  nlohmann::json p = provenance_of(rest);
  p["bundle"]["sha256"] = std::string(64, '0');
  std::ofstream(other / "provenance.json") << p.dump();
  refused({"--continue-from", other.string()}, "continue-other-bundle", "was registered with bundle 000");
  // An unconverged result: no equilibrium to continue from.
  p = provenance_of(rest);
  p["registration"]["status"] = "max_steps";
  std::ofstream(other / "provenance.json") << p.dump();
  refused({"--continue-from", other.string()}, "continue-unconverged", "ended max_steps, not converged");
  // A truncated mesh file.
  std::ofstream(other / "provenance.json") << provenance_of(rest).dump();
  std::ofstream(other / "deformed_mesh.vtu") << "<?xml version=\"1.0\"?><VTKFile type=\"UnstructuredGrid\"";
  refused({"--continue-from", other.string()}, "continue-truncated", "cannot be read as a VTK unstructured grid");
}

TEST_CASE("ablate runs footprint-only, vessels-only, all, rigid and the two true-vessel ceilings, each with only its rows",
          "[cli][ablate]") {
  const std::string case_dir = phantom_case().string();
  const Outcome run = run_brainshift({"ablate", "--case", case_dir, "--json"}, "ablate");
  INFO(run.log);
  REQUIRE(run.status == 0);
  const auto begin = run.log.find('['), end = run.log.rfind(']');
  REQUIRE(begin != std::string::npos);
  // The JSON array follows the table; find the one that parses.
  nlohmann::json rows;
  for (auto at = run.log.find("[\n"); at != std::string::npos; at = run.log.find("[\n", at + 1)) {
    rows = nlohmann::json::parse(run.log.substr(at, end - at + 1), nullptr, false);
    if (rows.is_array()) break;
  }
  REQUIRE(rows.is_array());
  REQUIRE(rows.size() == 6);  // a phantom: the fifth and sixth are the ceilings
  CHECK(rows[0]["variant"] == "footprint+dura");
  CHECK(rows[0]["phi_rows"] == 0);
  CHECK(rows[0]["beta_rows"].get<int>() > 0);
  CHECK(rows[1]["variant"] == "vessels+dura");
  CHECK(rows[1]["beta_rows"] == 0);
  CHECK(rows[1]["phi_rows"].get<int>() > 0);
  CHECK(rows[2]["variant"] == "all");
  CHECK(rows[2]["beta_rows"].get<int>() > 0);
  CHECK(rows[2]["phi_rows"].get<int>() > 0);
  CHECK(rows[3]["variant"] == "rigid");
  CHECK(rows[3]["status"] == "rigid");
  CHECK(rows[4]["variant"] == "true-vessels");
  CHECK(rows[4]["beta_rows"] == rows[2]["beta_rows"]);  // the same footprint, other vessels
  CHECK(rows[4]["phi_rows"].get<int>() > 0);
  CHECK(rows[4]["phi_rows"] != rows[2]["phi_rows"]);
  CHECK(rows[5]["variant"] == "shown-vessels");
  CHECK(rows[5]["beta_rows"] == rows[2]["beta_rows"]);
  CHECK(rows[5]["phi_rows"].get<int>() > 0);
  // What the Doppler shows is part of the tree in the view.
  const auto tree_nodes = [](const std::filesystem::path& file) {
    return nlohmann::json::parse(std::ifstream(file))["points_after"].size();
  };
  const std::filesystem::path ablation = std::filesystem::path(case_dir) / "ablation";
  const std::size_t in_view = tree_nodes(ablation / "true-vessels" / "true_vessels_in_view.json"),
                    shown = tree_nodes(ablation / "shown-vessels" / "true_vessels_shown.json");
  CHECK(shown > 0);
  CHECK(shown < in_view);
  // The same before for every variant: one case, one truth.
  for (const auto& r : rows) {
    CHECK(r["tumor_before_mm"].get<double>() == rows[0]["tumor_before_mm"].get<double>());
    CHECK(r["vessel_view_before_mm"].get<double>() == rows[0]["vessel_view_before_mm"].get<double>());
  }
  // All constraints correct the tumor shift on this phantom.
  CHECK(rows[2]["tumor_after_mm"].get<double>() < rows[2]["tumor_before_mm"].get<double>());
}
