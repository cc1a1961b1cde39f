#include "cli/product_pipeline.h"

#include "cli/heap_policy.h"

#include "core/registration_engine.h"
#include "core/version.h"
#include "intraop/intraop_outputs.h"
#include "intraop/intraop_registration.h"
#include "intraop/provenance.h"
#include "intraop/us_extraction.h"
#include "preop/model_builder.h"
#include "preop/model_bundle.h"

#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <chrono>
#include <map>
#include <mutex>
#include <sstream>

namespace brainshift::cli {
namespace {

namespace fs = std::filesystem;

// Which file a loaded model came from: a rename (the store's commit of a new bundle) keeps
// it, a new bundle written over the path changes it.
struct FileIdentity {
  dev_t device = 0;
  ino_t inode = 0;
  off_t bytes = 0;
  std::int64_t mtime_ns = 0;
  bool operator==(const FileIdentity&) const = default;
};

FileIdentity file_identity(const fs::path& path) {
  struct stat s {};
  if (::stat(path.c_str(), &s) != 0) throw std::runtime_error("cannot stat model bundle '" + path.string() + "'");
  return {s.st_dev, s.st_ino, s.st_size, static_cast<std::int64_t>(s.st_mtim.tv_sec) * 1000000000 + s.st_mtim.tv_nsec};
}

struct LoadedModel {
  FileIdentity file;
  std::string sha256;
  std::shared_ptr<const ModelBundle> bundle;
  std::shared_ptr<const RegistrationEngine> engine;
  Positions last_nodes_mm;  // last result (intraop frame), for "continue"
};

protocol::PolyMesh triangles_mesh(const Positions& vertices, const Triangles& triangles) {
  protocol::PolyMesh m;
  for (int v = 0; v < vertices.rows(); ++v) m.p_ras.push_back({vertices(v, 0), vertices(v, 1), vertices(v, 2)});
  for (int f = 0; f < triangles.rows(); ++f)
    m.triangles.push_back({static_cast<std::uint32_t>(triangles(f, 0)), static_cast<std::uint32_t>(triangles(f, 1)),
                           static_cast<std::uint32_t>(triangles(f, 2))});
  return m;
}

protocol::PolyMesh lines_mesh(const Positions& points, const Edges& edges) {
  protocol::PolyMesh m;
  for (int v = 0; v < points.rows(); ++v) m.p_ras.push_back({points(v, 0), points(v, 1), points(v, 2)});
  for (int e = 0; e < edges.rows(); ++e)
    m.lines.push_back({static_cast<std::uint32_t>(edges(e, 0)), static_cast<std::uint32_t>(edges(e, 1))});
  return m;
}

// What a registration allocates beyond the loaded model: the daemon's resident memory
// rose by 270 MB over the first registrations of colin27 s1 after a start (8 viewers).
constexpr std::size_t kRegistrationHeapBytes = 320u << 20;

class ProductPipeline final : public server::Pipeline {
 public:
  std::string name() const override { return std::string("brainshift ") + software_version(); }

  void build_model(const std::string& case_id, const server::PreopInputs& inputs, const Parameters& parameters,
                   const fs::path& bundle_path, const server::ProgressCallback& progress,
                   const server::CancelToken& cancel) override {
    if (inputs.brain_mesh || inputs.tumor_mesh)
      throw std::invalid_argument("ready brain or tumor meshes are not accepted: the model is meshed from the labels");
    PreopImages images;
    images.mri = inputs.mri;
    images.labels = inputs.labels;
    images.mra = inputs.mra;
    if (inputs.mra_vessels) images.given_vessels = *inputs.mra_vessels;
    // The daemon times a stage from its progress call to the next one: each call names the
    // stage that starts, with the summary of the one that ended.
    const double stages = static_cast<double>(kBuildStageNames.size()) + 1;  // + the bundle write
    std::size_t done = 0;
    progress(kBuildStageNames[0], 0.0, "checking the preop images");
    auto built = std::make_shared<LoadedModel>();
    ModelBundle bundle;
    try {
      bundle = brainshift::build_model(
          images, parameters, case_id, nullptr,
          [&](const BuildStage& s) {
            std::ostringstream m;
            m << s.name << ": " << s.summary << " (" << s.seconds << " s)";
            ++done;
            progress(done < kBuildStageNames.size() ? kBuildStageNames[done] : "write_bundle",
                     static_cast<double>(done) / stages, m.str());
          },
          [&] { return cancel.stop_requested(); }, &built->engine);
    } catch (const std::runtime_error& e) {
      if (cancel.stop_requested()) throw server::JobStopped(e.what());
      throw;
    }
    built->sha256 = save_model_bundle(bundle_path.string(), bundle);
    built->file = file_identity(bundle_path);
    bundle.compliance = Compliance();  // the engine holds its own
    built->bundle = std::make_shared<const ModelBundle>(std::move(bundle));
    const std::lock_guard<std::mutex> lock(mutex_);
    built_ = std::move(built);
  }

  // Loads (or adopts) the model, and grows the heap to what a registration allocates, so
  // that the first one after a start does not fault its pages in (on colin27 s1 after a
  // restart: compute 1.6-2.1 s for the first registration, 1.3-1.4 s for the third; with
  // the heap grown, 1.32-1.38 s for the first; the prepare takes 0.7 s more, on the worker).
  void prepare(const fs::path& bundle_path, const server::CancelToken&) override {
    load(bundle_path);
    reserve_heap(kRegistrationHeapBytes);
  }

  server::RegistrationOutputs register_acquisition(const fs::path& bundle_path, const server::Acquisition& acquisition,
                                                   const Parameters& requested,
                                                   const server::RegistrationOutputs* previous,
                                                   const server::ProgressCallback& progress,
                                                   const server::CancelToken& cancel) override {
    std::shared_ptr<LoadedModel> model = cached(bundle_path);
    if (!model) {
      progress("load_model", 0.0, "loading and factorizing " + bundle_path.string() + " (not prepared)");
      model = load(bundle_path);
    }
    cancel.throw_if_stopped();
    Parameters parameters = requested;
    parameters.labels = model->bundle->parameters.labels;
    parameters.model = model->bundle->parameters.model;
    parameters.material = model->bundle->parameters.material;

    progress("extract", 0.1, "Doppler vessels and B-mode footprint");
    const UsExtraction extraction = extract_us_data(acquisition.doppler, acquisition.bmode, parameters);
    cancel.throw_if_stopped();
    progress("solve", 0.3, extraction.stages.back().summary);
    Positions start;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (previous != nullptr) start = model->last_nodes_mm;
    }
    const IntraopResult result =
        register_intraop(*model->engine, extraction.data, parameters, RegistrationMethod::kBiomechanical, start);
    cancel.throw_if_stopped();
    if (!result.solve.converged()) {
      // No field is sent as if it were a correction, and the "continue" start stays the
      // last converged result (server/README.md: the job fails with NotConverged).
      throw server::NotConverged("the registration did not converge (" + to_string(result.solve.status) + "): " +
                                 result.solve.message);
    }
    progress("warp", 0.8, result.stages.back().summary);
    const IntraopOutputs outputs = compute_intraop_outputs(*model->bundle, extraction, result, parameters);
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      model->last_nodes_mm = result.node_positions_mm;
    }

    server::RegistrationOutputs out;
    out.forward_displacement_ras_mm = outputs.forward_displacement_mm;
    out.warped_mri = outputs.warped_mri;
    out.solve_status = to_string(result.solve.status);
    out.warnings = result.warnings;
    const BrainModel& m = model->bundle->model;
    out.surface = triangles_mesh(outputs.surface_vertices_mm, m.surface.triangles);
    out.vessels = lines_mesh(outputs.vessel_points_mm, m.vessels.edges);
    out.tumor = triangles_mesh(outputs.tumor_vertices_mm, outputs.tumor_triangles);
    ProvenanceInputs inputs;
    inputs.case_id = model->bundle->case_id;
    inputs.bundle_path = bundle_path.string();
    inputs.bundle_sha256 = model->sha256;
    nlohmann::json provenance = nlohmann::json::parse(provenance_json(inputs, parameters, extraction, result, outputs));
    std::ostringstream summary;
    summary << to_string(result.method) << " " << to_string(result.solve.status)
            << " in " << result.solve.steps << " steps, " << extraction.data.vessel_points_mm.rows() << " vessel and "
            << extraction.data.footprint_mm.rows() << " footprint points, "
            << provenance["intraop_seconds"].get<double>() << " s";
    for (const std::string& w : result.warnings) summary << "; warning: " << w;
    provenance["summary"] = summary.str();
    provenance.erase("parameters_yaml");  // the daemon keeps the parameters; the STRING must stay small
    out.provenance_json = provenance.dump();
    progress("done", 1.0, summary.str());
    return out;
  }

 private:
  // The engine of the bundle if it is loaded and the file has not changed since, else null.
  std::shared_ptr<LoadedModel> cached(const fs::path& path) {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto it = cache_.find(path.string());
    if (it == cache_.end() || !it->second) return nullptr;
    return it->second->file == file_identity(path) ? it->second : nullptr;
  }

  // The model of the bundle at `path`: the cached one while the file is the same, the last
  // build's when the file is the one it wrote (no read, no factorization), else loaded.
  std::shared_ptr<LoadedModel> load(const fs::path& path) {
    const std::lock_guard<std::mutex> lock(mutex_);
    const FileIdentity file = file_identity(path);
    auto& slot = cache_[path.string()];
    if (slot && slot->file == file) return slot;
    if (built_ && built_->file == file) {
      slot = std::move(built_);
      return slot;
    }
    auto loaded = std::make_shared<LoadedModel>();
    loaded->file = file;
    auto bundle = std::make_shared<ModelBundle>(load_model_bundle(path.string(), &loaded->sha256));
    loaded->engine = std::make_shared<RegistrationEngine>(bundle->model, std::move(bundle->compliance));
    loaded->bundle = std::move(bundle);
    slot = loaded;
    return slot;
  }

  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<LoadedModel>> cache_;
  std::shared_ptr<LoadedModel> built_;  // the last build, until its bundle is prepared
};

}  // namespace

std::unique_ptr<server::Pipeline> make_product_pipeline(const Parameters&) {
  return std::make_unique<ProductPipeline>();
}

}  // namespace brainshift::cli
