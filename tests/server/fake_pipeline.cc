#include "tests/server/fake_pipeline.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace brainshift::server::testing {
namespace {

using Clock = std::chrono::steady_clock;

std::array<double, 3> grid_centre_ras(const ScalarVolume& v) {
  return v.ras_of_index((v.size[0] - 1) / 2.0, (v.size[1] - 1) / 2.0, (v.size[2] - 1) / 2.0);
}

struct Bundle {
  std::string case_id;
  ScalarVolume mri;
};

Bundle read_bundle(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open bundle '" + path.string() + "'");
  std::string magic;
  int version = 0;
  Bundle b;
  long long label_sum = 0;
  in >> magic >> version >> b.case_id;
  for (auto& s : b.mri.size) in >> s;
  for (auto& x : b.mri.X_ras_ijk) in >> x;
  in >> label_sum;
  in.get();  // the newline before the voxels
  if (!in || magic != "FAKEBUNDLE" || version != 1) throw std::runtime_error("'" + path.string() + "' is no fake bundle");
  b.mri.voxels.resize(static_cast<std::size_t>(b.mri.voxel_count()));
  in.read(reinterpret_cast<char*>(b.mri.voxels.data()), static_cast<std::streamsize>(b.mri.voxels.size() * sizeof(float)));
  if (!in) throw std::runtime_error("bundle '" + path.string() + "' is truncated");
  return b;
}

protocol::PolyMesh moved_triangle(const std::array<double, 3>& origin, const std::array<float, 3>& u) {
  protocol::PolyMesh m;
  for (const auto& d : {std::array<double, 3>{0, 0, 0}, {10, 0, 0}, {0, 10, 0}}) {
    m.p_ras.push_back({origin[0] + d[0] + u[0], origin[1] + d[1] + u[1], origin[2] + d[2] + u[2]});
  }
  m.triangles.push_back({0, 1, 2});
  return m;
}

}  // namespace

void Gate::close() {
  std::lock_guard lock(mutex_);
  closed_ = true;
  entered_ = 0;
}

void Gate::open() {
  {
    std::lock_guard lock(mutex_);
    closed_ = false;
  }
  changed_.notify_all();
}

void Gate::pass(const CancelToken& cancel) {
  std::unique_lock lock(mutex_);
  ++entered_;
  changed_.notify_all();
  while (closed_) {
    changed_.wait_for(lock, std::chrono::milliseconds(2));
    if (cancel.stop_requested()) {
      lock.unlock();
      cancel.throw_if_stopped();
    }
  }
}

bool Gate::wait_entered(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return entered_ > 0; });
}

void FakePipeline::build_model(const std::string& case_id, const PreopInputs& inputs, const Parameters& parameters,
                               const std::filesystem::path& bundle_path, const ProgressCallback& progress,
                               const CancelToken& cancel) {
  ++builds_started;
  parameters.validate();
  progress("mesh", 0.1, "fake meshing");
  long long label_sum = 0;
  for (auto l : inputs.labels.voxels) label_sum += l;
  std::ostringstream head;
  head.precision(17);
  head << "FAKEBUNDLE 1 " << case_id;
  for (auto s : inputs.mri.size) head << ' ' << s;
  for (auto x : inputs.mri.X_ras_ijk) head << ' ' << x;
  head << ' ' << label_sum << '\n';
  std::ofstream out(bundle_path, std::ios::binary);
  if (!out) throw std::runtime_error("cannot write '" + bundle_path.string() + "'");
  out << head.str();
  const auto* voxels = reinterpret_cast<const char*>(inputs.mri.voxels.data());
  const std::size_t bytes = inputs.mri.voxels.size() * sizeof(float);
  out.write(voxels, static_cast<std::streamsize>(bytes / 2));
  out.flush();
  progress("compliance", 0.5, "fake compliance");
  build_gate.pass(cancel);
  out.write(voxels + bytes / 2, static_cast<std::streamsize>(bytes - bytes / 2));
  out.close();
  if (!out) throw std::runtime_error("writing '" + bundle_path.string() + "' failed");
  cancel.throw_if_stopped();
}

std::array<float, 3> expected_displacement(const Acquisition& acquisition, const Parameters& parameters) {
  const auto cd = grid_centre_ras(acquisition.doppler);
  const auto cb = grid_centre_ras(acquisition.bmode);
  const double s = parameters.constraints.outlier_threshold_mm / 1.5;
  return {static_cast<float>(s * (cd[0] - cb[0])), static_cast<float>(s * (cd[1] - cb[1])),
          static_cast<float>(s * (cd[2] - cb[2]))};
}

bool FakePipeline::mark_loaded(const std::filesystem::path& bundle_path) {
  const auto mtime = std::filesystem::last_write_time(bundle_path);
  std::lock_guard lock(loaded_mutex_);
  const auto [it, inserted] = loaded_.try_emplace(bundle_path.string(), mtime);
  if (inserted || it->second != mtime) {
    it->second = mtime;
    return false;
  }
  return true;
}

void FakePipeline::prepare(const std::filesystem::path& bundle_path, const CancelToken&) {
  ++prepares;
  read_bundle(bundle_path);
  mark_loaded(bundle_path);
}

RegistrationOutputs FakePipeline::register_acquisition(const std::filesystem::path& bundle_path,
                                                       const Acquisition& acquisition, const Parameters& parameters,
                                                       const RegistrationOutputs* previous,
                                                       const ProgressCallback& progress, const CancelToken& cancel) {
  ++registrations_started;
  if (previous) ++registrations_continued;
  if (!mark_loaded(bundle_path)) progress("load_model", 0.0, "fake load (not prepared)");
  progress("extract_vessels", 0.0, "fake extraction");
  if (acquisition.doppler.voxels.empty() || acquisition.bmode.voxels.empty()) {
    throw std::invalid_argument("empty US volume");
  }
  const Bundle bundle = read_bundle(bundle_path);
  cancel.throw_if_stopped();
  progress("solve", 0.3, "fake solve");
  if (const int ms = uninterruptible_solve_ms.load(); ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  register_gate.pass(cancel);
  std::array<float, 3> u = expected_displacement(acquisition, parameters);
  if (previous && !previous->forward_displacement_ras_mm.voxels.empty()) {
    const auto& p = previous->forward_displacement_ras_mm.voxels.front();
    for (int c = 0; c < 3; ++c) u[c] += p[c];
  }
  progress("warp", 0.8, "fake warp");
  RegistrationOutputs out;
  out.forward_displacement_ras_mm = make_volume<std::array<float, 3>>(bundle.mri.size, bundle.mri.X_ras_ijk, u);
  out.warped_mri = bundle.mri;
  out.solve_status = "converged";
  out.warnings = warnings;
  for (auto& v : out.warped_mri.voxels) v += u[0];
  const auto c = grid_centre_ras(bundle.mri);
  out.surface = moved_triangle(c, u);
  out.tumor = moved_triangle({c[0] + 1, c[1] + 1, c[2] + 1}, u);
  out.vessels.p_ras = {{c[0] + u[0], c[1] + u[1], c[2] + u[2]}, {c[0] + u[0], c[1] + u[1], c[2] + 5 + u[2]}};
  out.vessels.lines = {{0, 1}};
  out.provenance_json = nlohmann::json{{"pipeline", name()},
                                       {"case", bundle.case_id},
                                       {"u_ras_mm", {u[0], u[1], u[2]}},
                                       {"continued", previous != nullptr},
                                       {"outlier_threshold_mm", parameters.constraints.outlier_threshold_mm},
                                       {"summary", "fake correction"}}
                            .dump();
  if (const int pad = provenance_padding_bytes.load(); pad > 0) {
    auto j = nlohmann::json::parse(out.provenance_json);
    j["padding"] = std::string(static_cast<std::size_t>(pad), 'x');
    out.provenance_json = j.dump();
  }
  return out;
}

}  // namespace brainshift::server::testing
