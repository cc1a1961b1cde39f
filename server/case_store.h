// CaseStore: the daemon's persistent store of patient cases, one directory per case id.
//
//   <root>/cases/<case id>/model.bundle          the built model (written only by commit_bundle)
//   <root>/cases/<case id>/parameters.yaml       the case's parameters (core/parameters.h keys)
//   <root>/cases/<case id>/preop/<NAME>.igtl     uploaded preop messages (MRI, LABELS, MRA,
//                                                BRAIN_MESH, TUMOR_MESH, MRA_VESSELS), raw
//   <root>/active_case                           the id of the case last selected
// Case ids are checked by case_id.h, so a path never leaves the store. Every file is replaced
// atomically (atomic_file.h): a crash, a SIGKILL or a failed build leaves the previous file
// intact, and a second upload or build of the same case replaces the old one in one rename.
// Construction scans the store (it survives restarts) and deletes temporary leftovers.
// Thread-safe. Readers of a model take model_lock(id) shared; commit_bundle takes it
// exclusive, so a registration never sees a bundle replaced under it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <vector>

#include "core/parameters.h"
#include "protocol/frame.h"

namespace brainshift::server {

struct CaseSummary {
  std::string id;
  bool has_model = false;
  std::uint64_t model_bytes = 0;
  std::vector<std::string> preop;  // names of the uploaded preop messages
};

class CaseStore {
 public:
  // Creates <root>/cases if needed, removes temporary leftovers. Throws std::runtime_error.
  explicit CaseStore(const std::filesystem::path& root);

  const std::filesystem::path& root() const { return root_; }
  std::vector<CaseSummary> list() const;
  std::optional<CaseSummary> find(const std::string& id) const;
  std::uint64_t temporaries_removed_at_start() const { return temporaries_removed_; }

  bool has_model(const std::string& id) const;
  std::filesystem::path model_path(const std::string& id) const;
  // A temporary path in the case's directory for a bundle being built (created directories).
  std::filesystem::path new_bundle_path(const std::string& id);
  // Makes `temporary` the case's model (fsync + rename under the exclusive model lock).
  // Throws std::runtime_error if the file is missing or empty.
  void commit_bundle(const std::string& id, const std::filesystem::path& temporary);
  std::shared_mutex& model_lock(const std::string& id);

  // Stores a received preop message under `name` exactly as it came (header + body).
  void save_preop(const std::string& id, const std::string& name, const protocol::Frame& frame);
  std::optional<protocol::Frame> load_preop(const std::string& id, const std::string& name) const;

  void save_parameters(const std::string& id, const Parameters& parameters);
  std::optional<Parameters> load_parameters(const std::string& id) const;

  // The daemon's active case, kept across restarts. load_active_case ignores a file that
  // holds no valid case id.
  void save_active_case(const std::string& id);
  std::optional<std::string> load_active_case() const;

 private:
  std::filesystem::path case_dir(const std::string& id) const;  // checks the id

  std::filesystem::path root_;
  std::uint64_t temporaries_removed_ = 0;
  mutable std::mutex mutex_;
  std::map<std::string, std::unique_ptr<std::shared_mutex>> model_locks_;
};

}  // namespace brainshift::server
