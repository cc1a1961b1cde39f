#include "server/case_store.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "protocol/frame_reader.h"
#include "server/atomic_file.h"
#include "server/case_id.h"

namespace brainshift::server {
namespace fs = std::filesystem;

namespace {

constexpr const char* kModelFile = "model.bundle";
constexpr const char* kParametersFile = "parameters.yaml";
constexpr const char* kPreopDir = "preop";
constexpr const char* kPreopSuffix = ".igtl";
constexpr const char* kActiveCaseFile = "active_case";

std::vector<char> read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open '" + path.string() + "'");
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

CaseStore::CaseStore(const fs::path& root) : root_(root) {
  std::error_code ec;
  fs::create_directories(root_ / "cases", ec);
  if (ec) throw std::runtime_error("cannot create the case store '" + (root_ / "cases").string() + "': " + ec.message());
  for (const auto& entry : fs::recursive_directory_iterator(root_ / "cases")) {
    if (entry.is_regular_file() && is_temporary_name(entry.path().filename().string())) {
      fs::remove(entry.path());
      ++temporaries_removed_;
    }
  }
}

fs::path CaseStore::case_dir(const std::string& id) const {
  check_case_id(id);
  return root_ / "cases" / id;
}

std::optional<CaseSummary> CaseStore::find(const std::string& id) const {
  if (!is_valid_case_id(id)) return std::nullopt;
  const fs::path dir = root_ / "cases" / id;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return std::nullopt;
  CaseSummary s;
  s.id = id;
  const fs::path model = dir / kModelFile;
  s.has_model = fs::is_regular_file(model, ec);
  if (s.has_model) s.model_bytes = fs::file_size(model, ec);
  if (fs::is_directory(dir / kPreopDir, ec)) {
    for (const auto& e : fs::directory_iterator(dir / kPreopDir)) {
      const std::string name = e.path().filename().string();
      if (e.is_regular_file() && !is_temporary_name(name) && e.path().extension() == kPreopSuffix) {
        s.preop.push_back(e.path().stem().string());
      }
    }
    std::sort(s.preop.begin(), s.preop.end());
  }
  return s;
}

std::vector<CaseSummary> CaseStore::list() const {
  std::vector<std::string> ids;
  for (const auto& e : fs::directory_iterator(root_ / "cases")) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && is_valid_case_id(name)) ids.push_back(name);
  }
  std::sort(ids.begin(), ids.end());
  std::vector<CaseSummary> out;
  for (const auto& id : ids) {
    if (auto s = find(id)) out.push_back(*s);
  }
  return out;
}

bool CaseStore::has_model(const std::string& id) const {
  std::error_code ec;
  return is_valid_case_id(id) && fs::is_regular_file(root_ / "cases" / id / kModelFile, ec);
}

fs::path CaseStore::model_path(const std::string& id) const { return case_dir(id) / kModelFile; }

fs::path CaseStore::new_bundle_path(const std::string& id) {
  const fs::path dir = case_dir(id);
  fs::create_directories(dir);
  return temporary_path_for(dir / kModelFile);
}

std::shared_mutex& CaseStore::model_lock(const std::string& id) {
  check_case_id(id);
  std::lock_guard lock(mutex_);
  auto& slot = model_locks_[id];
  if (!slot) slot = std::make_unique<std::shared_mutex>();
  return *slot;
}

void CaseStore::commit_bundle(const std::string& id, const fs::path& temporary) {
  std::error_code ec;
  if (!fs::is_regular_file(temporary, ec) || fs::file_size(temporary, ec) == 0) {
    throw std::runtime_error("the pipeline wrote no model bundle at '" + temporary.string() + "'");
  }
  std::unique_lock lock(model_lock(id));
  commit_file(temporary, model_path(id));
}

void CaseStore::save_preop(const std::string& id, const std::string& name, const protocol::Frame& frame) {
  const fs::path dir = case_dir(id) / kPreopDir;
  fs::create_directories(dir);
  write_file_atomically(dir / (name + kPreopSuffix), {frame.raw_header, frame.body});
}

std::optional<protocol::Frame> CaseStore::load_preop(const std::string& id, const std::string& name) const {
  const fs::path path = case_dir(id) / kPreopDir / (name + kPreopSuffix);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const std::vector<char> bytes = read_all(path);
  protocol::ReaderLimits limits;
  limits.max_bulk_body_bytes = ~0ull;
  limits.max_control_body_bytes = ~0ull;
  protocol::FrameReader reader(limits);
  const auto* data = reinterpret_cast<const std::byte*>(bytes.data());
  std::size_t used = 0;
  while (used < bytes.size() && !reader.has_frame()) used += reader.feed({data + used, bytes.size() - used});
  if (!reader.has_frame() || used != bytes.size()) {
    throw std::runtime_error("stored preop message '" + path.string() + "' is incomplete or has trailing bytes");
  }
  return reader.take_frame();
}

void CaseStore::save_parameters(const std::string& id, const Parameters& parameters) {
  const fs::path dir = case_dir(id);
  fs::create_directories(dir);
  const std::string text = to_yaml(parameters);
  write_file_atomically(dir / kParametersFile,
                        {std::as_bytes(std::span<const char>(text.data(), text.size()))});
}

std::optional<Parameters> CaseStore::load_parameters(const std::string& id) const {
  const fs::path path = case_dir(id) / kParametersFile;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  return load_parameters_yaml(path.string());
}

void CaseStore::save_active_case(const std::string& id) {
  check_case_id(id);
  write_file_atomically(root_ / kActiveCaseFile, {std::as_bytes(std::span<const char>(id.data(), id.size()))});
}

std::optional<std::string> CaseStore::load_active_case() const {
  const fs::path path = root_ / kActiveCaseFile;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const std::vector<char> bytes = read_all(path);
  const std::string id(bytes.begin(), bytes.end());
  try {
    check_case_id(id);
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
  return id;
}

}  // namespace brainshift::server
