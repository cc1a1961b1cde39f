#include "preop/case_manifest.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace brainshift {

std::string CaseManifest::path(const std::string& role) const {
  const auto it = files.find(role);
  if (it == files.end()) {
    throw std::invalid_argument("case manifest '" + folder + "/case.json' lists no file with role '" + role + "'");
  }
  return it->second;
}

std::string CaseManifest::component_frame(const std::string& role) const {
  path(role);
  const auto it = component_frames.find(role);
  if (it == component_frames.end()) {
    throw std::invalid_argument("case manifest '" + folder + "/case.json': the vector file of role '" + role +
                                "' states no \"component_frame\" (LPS or RAS)");
  }
  return it->second;
}

CaseManifest read_case_manifest(const std::string& folder) {
  namespace fs = std::filesystem;
  const fs::path manifest_path = fs::path(folder) / "case.json";
  std::ifstream in(manifest_path);
  if (!in) throw std::runtime_error("no case manifest '" + manifest_path.string() + "'");
  CaseManifest m;
  m.folder = folder;
  const fs::path normal = fs::path(folder).lexically_normal();
  m.folder_name = (normal.has_filename() ? normal : normal.parent_path()).filename().string();
  std::stringstream text;
  text << in.rdbuf();
  m.text = text.str();
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error("case manifest '" + manifest_path.string() + "': " + what);
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(m.text);
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("files") || !j["files"].is_array()) fail("needs a \"files\" array");
  m.case_id = j.value("case_id", m.folder_name);
  for (const auto& f : j["files"]) {
    if (!f.is_object() || !f.contains("role") || !f.contains("path")) fail("every file needs a role and a path");
    const std::string role = f["role"].get<std::string>();
    fs::path p = f["path"].get<std::string>();
    if (p.is_relative()) p = fs::path(folder) / p;
    if (!fs::exists(p)) fail("file '" + p.string() + "' (role '" + role + "') does not exist");
    if (!m.files.emplace(role, p.string()).second) fail("role '" + role + "' is listed twice");
    if (f.contains("component_frame")) {
      const std::string frame = f["component_frame"].is_string() ? f["component_frame"].get<std::string>() : "";
      if (frame != "LPS" && frame != "RAS") fail("role '" + role + "': component_frame must be \"LPS\" or \"RAS\"");
      m.component_frames.emplace(role, frame);
    }
  }
  return m;
}

CaseSweep read_case_sweep(const CaseManifest& manifest) {
  const std::string where = "case manifest '" + manifest.folder + "/case.json'";
  const nlohmann::json root = nlohmann::json::parse(manifest.text, nullptr, false);
  if (!root.is_object() || !root.contains("sweep") || !root["sweep"].is_object()) {
    throw std::invalid_argument(where + " has no \"sweep\" (a 2D sweep: brainshift phantom --sweep 2d)");
  }
  const nlohmann::json& sweep = root["sweep"];
  const auto matrix = [&](const char* key) {
    if (!sweep.contains(key) || !sweep[key].is_array() || sweep[key].size() != 16) {
      throw std::invalid_argument(where + ": \"sweep\" needs \"" + key + "\", 16 numbers (4x4 row-major)");
    }
    std::array<double, 16> m{};
    for (std::size_t i = 0; i < 16; ++i) m[i] = sweep[key][i].get<double>();
    return m;
  };
  CaseSweep out;
  out.bmode_path = manifest.path("sweep_bmode");
  out.doppler_path = manifest.path("sweep_doppler");
  out.transform = sweep.value("transform", "");
  if (out.transform.empty()) throw std::invalid_argument(where + ": \"sweep\" needs \"transform\", the per-frame pose's name");
  out.image_to_probe = matrix("image_to_probe");
  out.reference_to_ras = matrix("reference_to_ras");
  return out;
}

}  // namespace brainshift
