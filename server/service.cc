#include "server/service.h"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <shared_mutex>
#include <spdlog/spdlog.h>

#include "protocol/error.h"
#include "protocol/header.h"
#include "protocol/image_codec.h"
#include "protocol/polydata_codec.h"
#include "protocol/query_codec.h"
#include "protocol/string_codec.h"
#include "protocol/transform_codec.h"
#include "server/case_id.h"
#include "server/device_names.h"
#include "server/parameter_entries.h"
#include "server/wire_volumes.h"

namespace brainshift::server {
namespace {

using protocol::ErrorKind;
using json = nlohmann::json;
namespace fs = std::filesystem;

constexpr std::size_t kMaxStringBytes = 65535;


std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
std::uint64_t now_stamp() { return protocol::timestamp_from_ns(now_ns()); }

// A device name usable in an answer: the request's, or the daemon's if it is not valid.
std::string answer_device(const std::string& device) {
  try {
    protocol::check_device_name(device);
    return device;
  } catch (const protocol::ProtocolError&) {
    return kDaemonDevice;
  }
}

bool same_grid(const protocol::ImageVolume& a, const protocol::ImageVolume& b) {
  if (a.dims_ijk != b.dims_ijk) return false;
  for (int i = 0; i < 16; ++i) {
    if (std::abs(a.X_ras_ijk[i] - b.X_ras_ijk[i]) > 1e-4 * (1 + std::abs(a.X_ras_ijk[i]))) return false;
  }
  return true;
}

std::string dims_text(const std::array<std::int64_t, 3>& d) {
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

std::string join(const std::vector<std::string>& items, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

const std::vector<std::string>& accepted_types() {
  static const std::vector<std::string> types = {"GET_CAPABIL", "GET_STATUS", "IMAGE", "POLYDATA", "TRANSFORM",
                                                 "STRING", "COMMAND", "STATUS"};
  return types;
}

// What the result IMAGEs are (server/README.md, "Result facts"), per device: sent as the
// IMAGE's v2 metadata, and to every peer in the registration's Done STATUS.
std::vector<std::pair<std::string, std::vector<protocol::MetadataEntry>>> result_facts(
    const RegistrationOutputs& outputs) {
  const auto entry = [](const char* key, std::string value) { return protocol::MetadataEntry{key, 3, std::move(value)}; };
  const std::string warnings = join(outputs.warnings, "; ");
  return {{kDisplacement,
           {entry("Kind", "forward_displacement"), entry("Units", "mm"), entry("ComponentFrame", "RAS"),
            entry("SolveStatus", outputs.solve_status), entry("Warnings", warnings)}},
          {kWarpedMri,
           {entry("Kind", "warped_mri"), entry("Units", "MRI intensity"), entry("SolveStatus", outputs.solve_status),
            entry("Warnings", warnings)}}};
}

json case_json(const CaseSummary& s) {
  return json{{"id", s.id}, {"has_model", s.has_model}, {"model_bytes", s.model_bytes}, {"preop", s.preop}};
}

}  // namespace

MemoryUse memory_use() {
  MemoryUse m;
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") in >> m.rss_kib;
    else if (key == "VmHWM:") in >> m.peak_rss_kib;
    else in.ignore(1 << 12, '\n');
  }
  return m;
}

Service::Service(ServiceOptions options, Pipeline& pipeline, Parameters defaults)
    : options_(std::move(options)),
      pipeline_(pipeline),
      defaults_(std::move(defaults)),
      store_(options_.store_dir),
      started_(std::chrono::steady_clock::now()) {
  if (store_.temporaries_removed_at_start() > 0) {
    spdlog::warn("case store {}: removed {} temporary file(s) left by an interrupted write",
                 store_.root().string(), store_.temporaries_removed_at_start());
  }
  spdlog::info("case store {}: {} case(s)", store_.root().string(), store_.list().size());
  if (options_.record_path) {
    recording_ = std::make_unique<protocol::RecordingWriter>(*options_.record_path);
    spdlog::info("recording received messages to {}", options_.record_path->string());
  }
  jobs_ = std::make_unique<JobQueue>([this](const JobEvent& e) { on_job_event(e); });
  // The case in surgery before a restart is the active case again, its model made ready.
  if (const auto active = store_.load_active_case(); active && store_.find(*active)) {
    active_case_ = *active;
    spdlog::info("active case {} (as before the restart)", *active);
    submit_prepare(*active);
  }
}

Service::~Service() { shutdown(); }

void Service::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (shut_down_) return;
    shut_down_ = true;
  }
  jobs_->shutdown("daemon shutting down");
  std::lock_guard lock(record_mutex_);
  if (recording_) {
    spdlog::info("recording closed after {} message(s)", recording_->records_written());
    recording_.reset();
  }
}

SessionId Service::open_session(std::shared_ptr<Outbox> outbox, const std::string& peer) {
  std::lock_guard lock(mutex_);
  const SessionId id = next_session_++;
  SessionState session;
  session.outbox = std::move(outbox);
  session.peer = peer;
  sessions_[id] = std::move(session);
  spdlog::info("session {} opened ({})", id, peer);
  return id;
}

void Service::close_session(SessionId id) {
  std::lock_guard lock(mutex_);
  if (sessions_.erase(id) > 0) spdlog::info("session {} closed", id);
}

std::size_t Service::session_count() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

protocol::HeaderVersion Service::version_of(SessionId id) const {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(id);
  return it == sessions_.end() ? protocol::HeaderVersion::kV1 : it->second.version;
}

void Service::post(SessionId id, OutgoingMessage message) {
  std::shared_ptr<Outbox> outbox;
  {
    std::lock_guard lock(mutex_);
    const auto it = sessions_.find(id);
    if (it == sessions_.end()) return;
    outbox = it->second.outbox;
  }
  outbox->post(std::move(message));
}

void Service::send_status(SessionId id, const std::string& device, const protocol::Status& status) {
  const protocol::Envelope env{version_of(id), answer_device(device), now_stamp(), 0, {}};
  post(id, OutgoingMessage{protocol::encode_status(status, env), nullptr});
}

void Service::send_error(SessionId id, const std::string& device, ErrorKind kind, const std::string& what) {
  spdlog::warn("session {}: {} ({})", id, what, protocol::error_kind_name(kind));
  send_status(id, device, protocol::status_for(kind, what));
}

void Service::report_framing_error(SessionId id, ErrorKind kind, const std::string& what) {
  send_error(id, kDaemonDevice, kind, "closing the connection: " + what);
}

void Service::handle(SessionId id, const protocol::Frame& frame) {
  {
    std::lock_guard lock(record_mutex_);
    if (recording_) {
      try {
        recording_->append(protocol::Direction::kReceived, now_ns(), frame);
      } catch (const std::exception& e) {
        spdlog::error("recording failed, recording stopped: {}", e.what());
        recording_.reset();
      }
    }
  }
  {
    std::lock_guard lock(mutex_);
    const auto it = sessions_.find(id);
    if (it != sessions_.end()) {
      it->second.version = protocol::answer_version(frame);
      const std::string& type = frame.header.type;
      if (type == "IMAGE" || type == "POLYDATA" || type == "TRANSFORM") it->second.sent_data = true;
    }
  }
  try {
    dispatch(id, frame);
  } catch (const protocol::ProtocolError& e) {
    // Decoders name the message themselves ("IMAGE 'US_DOPPLER': ..."), others may not.
    const std::string prefix = frame.header.type + " '" + frame.header.device_name + "': ";
    const std::string what = e.what();
    send_error(id, frame.header.device_name, ErrorKind::kInvalidInput, what.starts_with(prefix) ? what : prefix + what);
  } catch (const std::invalid_argument& e) {
    send_error(id, frame.header.device_name, ErrorKind::kInvalidInput, e.what());
  } catch (const JobError& e) {
    send_error(id, frame.header.device_name, e.kind, e.what());
  } catch (const std::exception& e) {
    send_error(id, frame.header.device_name, ErrorKind::kInternal, e.what());
  }
}

void Service::dispatch(SessionId id, const protocol::Frame& frame) {
  const std::string& type = frame.header.type;
  if (type == "GET_STATUS") {
    protocol::decode_query(frame, type);
    send_status(id, frame.header.device_name, protocol::status_for(ErrorKind::kOk, status_json()));
  } else if (type == "GET_CAPABIL") {
    protocol::decode_query(frame, type);
    const protocol::Envelope env{version_of(id), answer_device(frame.header.device_name), now_stamp(), 0, {}};
    post(id, OutgoingMessage{protocol::encode_capability(accepted_types(), env), nullptr});
  } else if (type == "COMMAND" || type == "STRING") {
    if (auto request = protocol::as_command_request(frame)) {
      on_command(id, *request);
    } else {
      const protocol::Text text = protocol::decode_string(frame);
      throw std::invalid_argument("STRING '" + frame.header.device_name +
                                  "' is not a command (commands are STRING CMD_<id> or COMMAND); " +
                                  std::to_string(text.text.size()) + " bytes ignored");
    }
  } else if (type == "IMAGE") {
    on_image(id, frame);
  } else if (type == "POLYDATA") {
    on_polydata(id, frame);
  } else if (type == "TRANSFORM") {
    on_transform(frame);
  } else if (type == "STATUS") {
    const protocol::Status s = protocol::decode_status(frame);
    spdlog::debug("session {}: STATUS '{}' code {} from the peer: {}", id, frame.header.device_name, s.code, s.message);
  } else {
    send_error(id, frame.header.device_name, ErrorKind::kUnknownCommand,
               "message type '" + type + "' is not accepted (accepted: " + join(accepted_types(), ", ") + ")");
  }
}

Service::DeviceRole Service::role_of_locked(const std::string& device) const {
  const auto alias = aliases_.find(device);
  if (alias != aliases_.end()) return alias->second;
  const auto colon = device.find(':');
  if (colon == std::string::npos) return DeviceRole{device, ""};
  return DeviceRole{device.substr(0, colon), device.substr(colon + 1)};
}

std::optional<std::string> Service::case_of_locked(SessionId id) const {
  const auto it = sessions_.find(id);
  if (it != sessions_.end() && it->second.selected_case) return it->second.selected_case;
  return active_case_;
}

bool Service::select_locked(SessionId id, const std::string& case_id) {
  const auto it = sessions_.find(id);
  if (it != sessions_.end()) it->second.selected_case = case_id;
  const bool changed = active_case_ != case_id;
  active_case_ = case_id;
  return changed;
}

void Service::on_active_case_changed(const std::string& case_id) {
  try {
    store_.save_active_case(case_id);
  } catch (const std::exception& e) {
    spdlog::warn("case {}: could not store it as the active case: {}", case_id, e.what());
  }
  submit_prepare(case_id);
}

Service::CaseState& Service::case_state_locked(const std::string& case_id) {
  auto it = cases_.find(case_id);
  if (it == cases_.end()) {
    CaseState s;
    s.parameters = store_.load_parameters(case_id).value_or(defaults_);
    it = cases_.emplace(case_id, std::move(s)).first;
  }
  return it->second;
}

void Service::on_transform(const protocol::Frame& frame) {
  const protocol::Pose pose = protocol::decode_transform(frame);
  const double t_s = stamp_seconds(frame.header.timestamp);
  std::lock_guard lock(mutex_);
  poses_[frame.header.device_name] = LatestPose{pose, t_s};
  ++transforms_received_;
  for (auto& [case_id, cs] : cases_) {
    if (cs.stream) cs.stream->add_pose(frame.header.device_name, t_s, pose.X_ras_device);
  }
}

void Service::on_image(SessionId id, const protocol::Frame& frame) {
  const std::string& device = frame.header.device_name;
  protocol::ImageVolume image = protocol::decode_image(frame);
  DeviceRole role;
  std::optional<protocol::Pose> pose;
  std::optional<std::string> case_id;
  {
    std::lock_guard lock(mutex_);
    role = role_of_locked(device);
    case_id = case_of_locked(id);
    if (!role.pose_device.empty()) {
      const auto it = poses_.find(role.pose_device);
      if (it != poses_.end()) pose = it->second.pose;
    }
  }
  if (!is_preop_image(role.role) && !is_us(role.role) && !is_us_frame(role.role)) {
    throw std::invalid_argument("IMAGE device '" + device + "' is not one of MRI, LABELS, MRA, US_DOPPLER, US_BMODE, "
                                "US_DOPPLER_FRAME, US_BMODE_FRAME (US roles optionally <role>:<pose device>), nor an "
                                "alias set by SetDeviceRole");
  }
  if (!case_id) throw JobError(ErrorKind::kNotReady, "IMAGE '" + device + "': no case selected (send SelectCase first)");
  if (is_us_frame(role.role)) {
    on_us_frame(id, *case_id, role, frame, image);
    return;
  }
  if (!role.pose_device.empty()) {
    if (!pose) {
      throw JobError(ErrorKind::kNotFound, "IMAGE '" + device + "' refers to TRANSFORM '" + role.pose_device +
                                               "', which has not been received");
    }
    if (!is_us(role.role)) throw std::invalid_argument("IMAGE '" + device + "': only US volumes may refer to a pose");
    image.X_ras_ijk = compose(pose->X_ras_device, image.X_ras_ijk);
    protocol::check_image_axes(image, "IMAGE '" + device + "' posed by TRANSFORM '" + role.pose_device + "'");
  }
  if (is_us(role.role)) {
    on_us_image(id, *case_id, role.role, frame, to_scalar_volume(image, device, options_.max_voxels));
    return;
  }
  if (role.role == kLabels) {
    to_label_volume(image, device, options_.max_voxels);
  } else {
    to_scalar_volume(image, device, options_.max_voxels);
  }
  if (device != role.role) {
    // Stored under its role, so the store holds the message exactly but under our name.
    protocol::Frame renamed = frame;
    renamed.header.device_name = role.role;
    renamed.raw_header = protocol::encode_header(renamed.header);
    store_.save_preop(*case_id, role.role, renamed);
  } else {
    store_.save_preop(*case_id, role.role, frame);
  }
  spdlog::info("case {}: stored {} {} from session {}", *case_id, role.role, dims_text(image.dims_ijk), id);
  send_status(id, device, protocol::status_for(ErrorKind::kOk, "stored " + role.role + " " + dims_text(image.dims_ijk) +
                                                                   " for case " + *case_id));
}

void Service::on_polydata(SessionId id, const protocol::Frame& frame) {
  const std::string& device = frame.header.device_name;
  const protocol::PolyMesh mesh = protocol::decode_polydata(frame);
  std::optional<std::string> case_id;
  std::string role;
  {
    std::lock_guard lock(mutex_);
    case_id = case_of_locked(id);
    role = role_of_locked(device).role;
  }
  if (!is_preop_mesh(role)) {
    throw std::invalid_argument("POLYDATA device '" + device + "' is not one of BRAIN_MESH, TUMOR_MESH, MRA_VESSELS");
  }
  if (!case_id) throw JobError(ErrorKind::kNotReady, "POLYDATA '" + device + "': no case selected (send SelectCase first)");
  if (role == kMraVessels) {
    mesh_to_skeleton(mesh, device);
  } else if (mesh.triangles.empty()) {
    throw std::invalid_argument("POLYDATA '" + device + "' has no triangles (a surface mesh is expected)");
  }
  protocol::Frame stored = frame;
  if (device != role) {
    stored.header.device_name = role;
    stored.raw_header = protocol::encode_header(stored.header);
  }
  store_.save_preop(*case_id, role, stored);
  spdlog::info("case {}: stored {} ({} points) from session {}", *case_id, role, mesh.p_ras.size(), id);
  send_status(id, device, protocol::status_for(ErrorKind::kOk, "stored " + role + " (" + std::to_string(mesh.p_ras.size()) +
                                                                   " points) for case " + *case_id));
}

void Service::on_us_image(SessionId id, const std::string& case_id, const std::string& role,
                          const protocol::Frame& frame, ScalarVolume volume) {
  if (!store_.has_model(case_id)) {
    throw JobError(ErrorKind::kNotReady, "IMAGE '" + frame.header.device_name + "': case " + case_id +
                                             " has no model yet (upload the preop images and send BuildModel)");
  }
  std::optional<StampedAcquisition> ready;
  {
    std::lock_guard lock(mutex_);
    CaseState& cs = case_state_locked(case_id);
    PendingImage pending{std::move(volume), frame.header.timestamp};
    if (role == kDoppler) {
      if (cs.doppler) spdlog::info("case {}: a newer US_DOPPLER replaces the unpaired one", case_id);
      cs.doppler = std::move(pending);
    } else {
      if (cs.bmode) spdlog::info("case {}: a newer US_BMODE replaces the unpaired one", case_id);
      cs.bmode = std::move(pending);
    }
    if (cs.doppler && cs.bmode) {
      auto acquisition = std::make_shared<Acquisition>();
      const std::uint64_t stamp = std::max(cs.doppler->stamp, cs.bmode->stamp);
      acquisition->timestamp_ns = protocol::timestamp_to_ns(stamp);
      acquisition->doppler = std::move(cs.doppler->volume);
      acquisition->bmode = std::move(cs.bmode->volume);
      cs.doppler.reset();
      cs.bmode.reset();
      cs.last_acquisition = StampedAcquisition{acquisition, stamp, ""};
      ready = cs.last_acquisition;
    }
  }
  if (ready) {
    submit_registration(id, case_id, *ready);
  } else {
    const std::string other = role == kDoppler ? kBmode : kDoppler;
    send_status(id, frame.header.device_name,
                protocol::status_for(ErrorKind::kOk, role + " received for case " + case_id + "; waiting for " + other));
  }
}

std::uint64_t Service::submit_registration(SessionId id, const std::string& case_id, StampedAcquisition acquisition,
                                           std::uint64_t job_id) {
  Parameters parameters;
  {
    std::lock_guard lock(mutex_);
    parameters = case_state_locked(case_id).parameters;
  }
  return submit_register_job(id, case_id, job_id,
                             [this, case_id, acquisition, parameters](const ProgressCallback& progress,
                                                                      const CancelToken& cancel) {
                               register_work(case_id, acquisition, parameters, progress, cancel);
                             });
}

std::uint64_t Service::submit_register_job(SessionId id, const std::string& case_id, std::uint64_t job_id,
                                           std::function<void(const ProgressCallback&, const CancelToken&)> work) {
  JobSpec spec;
  spec.kind = JobKind::kRegister;
  spec.case_id = case_id;
  spec.origin_session = id;
  spec.timeout = options_.register_timeout;
  spec.id = job_id;
  spec.work = std::move(work);
  return jobs_->submit(std::move(spec));
}

std::uint64_t Service::submit_build(SessionId id, const std::string& case_id, std::uint64_t job_id) {
  Parameters parameters;
  {
    std::lock_guard lock(mutex_);
    parameters = case_state_locked(case_id).parameters;
  }
  JobSpec spec;
  spec.kind = JobKind::kBuild;
  spec.case_id = case_id;
  spec.origin_session = id;
  spec.timeout = options_.build_timeout;
  spec.id = job_id;
  spec.work = [this, case_id, parameters](const ProgressCallback& progress, const CancelToken& cancel) {
    build_work(case_id, parameters, progress, cancel);
  };
  return jobs_->submit(std::move(spec));
}

void Service::build_work(const std::string& case_id, const Parameters& parameters, const ProgressCallback& progress,
                         const CancelToken& cancel) {
  progress("load_inputs", 0.0, "reading the uploaded preop messages");
  auto load = [&](const char* name) { return store_.load_preop(case_id, name); };
  const auto mri_frame = load(kMri);
  const auto labels_frame = load(kLabels);
  if (!mri_frame || !labels_frame) {
    throw JobError(ErrorKind::kNotReady, "case " + case_id + " needs MRI and LABELS uploaded before BuildModel");
  }
  PreopInputs inputs;
  const protocol::ImageVolume mri = protocol::decode_image(*mri_frame);
  const protocol::ImageVolume labels = protocol::decode_image(*labels_frame);
  if (!same_grid(mri, labels)) {
    throw std::invalid_argument("case " + case_id + ": LABELS (" + dims_text(labels.dims_ijk) +
                                ") are not on the MRI grid (" + dims_text(mri.dims_ijk) + ")");
  }
  inputs.mri = to_scalar_volume(mri, kMri, options_.max_voxels);
  inputs.labels = to_label_volume(labels, kLabels, options_.max_voxels);
  if (const auto f = load(kMra)) inputs.mra = to_scalar_volume(protocol::decode_image(*f), kMra, options_.max_voxels);
  if (const auto f = load(kMraVessels)) inputs.mra_vessels = mesh_to_skeleton(protocol::decode_polydata(*f), kMraVessels);
  if (const auto f = load(kBrainMesh)) inputs.brain_mesh = protocol::decode_polydata(*f);
  if (const auto f = load(kTumorMesh)) inputs.tumor_mesh = protocol::decode_polydata(*f);
  if (inputs.mra.voxels.empty() && !inputs.mra_vessels) {
    throw JobError(ErrorKind::kNotReady, "case " + case_id + " needs MRA or MRA_VESSELS uploaded before BuildModel");
  }
  cancel.throw_if_stopped();
  const fs::path temporary = store_.new_bundle_path(case_id);
  try {
    pipeline_.build_model(case_id, inputs, parameters, temporary, progress, cancel);
    cancel.throw_if_stopped();  // a superseded build never replaces the model
    progress("store_model", 1.0, "fsync and rename of the bundle");
    store_.commit_bundle(case_id, temporary);
  } catch (...) {
    std::error_code ec;
    fs::remove(temporary, ec);
    throw;
  }
  store_.save_parameters(case_id, parameters);
  {
    std::lock_guard lock(mutex_);
    CaseState& cs = case_state_locked(case_id);
    cs.last_result.reset();  // a result of the previous model cannot be continued from
  }
  submit_prepare(case_id);
}

void Service::submit_prepare(const std::string& case_id) {
  if (!store_.has_model(case_id)) return;
  JobSpec spec;
  spec.kind = JobKind::kPrepare;
  spec.case_id = case_id;
  spec.timeout = options_.register_timeout;
  spec.work = [this, case_id](const ProgressCallback& progress, const CancelToken& cancel) {
    progress("prepare", 0.0, "loading the model and factorizing its stiffness");
    std::shared_lock model_lock(store_.model_lock(case_id));
    if (store_.has_model(case_id)) pipeline_.prepare(store_.model_path(case_id), cancel);
  };
  try {
    jobs_->submit(std::move(spec));
  } catch (const std::exception& e) {
    spdlog::warn("case {}: model not prepared: {}", case_id, e.what());
  }
}

void Service::register_work(const std::string& case_id, const StampedAcquisition& acquisition,
                            const Parameters& parameters, const ProgressCallback& progress, const CancelToken& cancel,
                            std::uint64_t result_set) {
  std::shared_ptr<const RegistrationOutputs> previous;
  {
    std::lock_guard lock(mutex_);
    CaseState& cs = case_state_locked(case_id);
    if (cs.continue_from_last) previous = cs.last_result;
  }
  std::shared_lock model_lock(store_.model_lock(case_id));
  if (!store_.has_model(case_id)) throw JobError(ErrorKind::kNotReady, "case " + case_id + " has no model");
  auto outputs = std::make_shared<RegistrationOutputs>(pipeline_.register_acquisition(
      store_.model_path(case_id), *acquisition.acquisition, parameters, previous.get(), progress, cancel));
  model_lock.unlock();
  const auto& u = outputs->forward_displacement_ras_mm;
  const auto& w = outputs->warped_mri;
  if (u.voxels.size() != static_cast<std::size_t>(u.voxel_count()) || u.voxels.empty() ||
      w.voxels.size() != static_cast<std::size_t>(w.voxel_count())) {
    throw JobError(ErrorKind::kInternal, "the pipeline returned a displacement field or warped MRI whose voxel count "
                                         "does not match its size");
  }
  cancel.throw_if_stopped();  // a superseded registration sends no stale result
  {
    std::lock_guard lock(mutex_);
    case_state_locked(case_id).last_result = outputs;
  }
  // The daemon's own last stage: converting, encoding (CRC64 of every body) and queueing.
  progress("send_results", 1.0, "encoding and queueing the results");
  send_results(case_id, outputs, acquisition.stamp, result_set ? result_set : new_result_set());
}

bool Service::receives_results_locked(const SessionState& s, const std::string& case_id) const {
  if (s.selected_case) return *s.selected_case == case_id || s.subscriptions.contains(case_id);
  if (s.subscriptions.contains(case_id)) return true;
  return !s.sent_data && active_case_ == case_id;
}

std::vector<Service::Target> Service::targets_locked(std::optional<SessionId> origin, const std::string& case_id) const {
  std::vector<Target> out;
  for (const auto& [sid, s] : sessions_) {
    if (sid == origin || receives_results_locked(s, case_id)) out.push_back({s.outbox, s.version, sid == origin});
  }
  return out;
}

void Service::send_results(const std::string& case_id, std::shared_ptr<const RegistrationOutputs> outputs,
                           std::uint64_t stamp, std::uint64_t result_set) {
  auto displacement = std::make_shared<protocol::ImageVolume>(from_vector_volume(outputs->forward_displacement_ras_mm));
  auto warped = std::make_shared<protocol::ImageVolume>(from_scalar_volume(outputs->warped_mri));
  std::string provenance = outputs->provenance_json;
  if (provenance.size() > kMaxStringBytes) {
    // A cut JSON text would not parse: send a valid stand-in that keeps the summary.
    spdlog::warn("case {}: provenance of {} bytes exceeds the STRING limit of {} bytes; sending its summary only",
                 case_id, provenance.size(), kMaxStringBytes);
    const json full = json::parse(provenance, nullptr, false);
    json stand_in{{"error", "provenance of " + std::to_string(provenance.size()) + " bytes exceeds the STRING limit"}};
    if (full.is_object() && full.contains("summary")) stand_in["summary"] = full["summary"];
    provenance = stand_in.dump();
    if (provenance.size() > kMaxStringBytes) provenance = json{{"error", "provenance too large"}}.dump();
  }
  post_result_set(case_id, [&](protocol::HeaderVersion version) {
    std::vector<OutgoingMessage> messages;
    const auto facts = result_facts(*outputs);
    auto env = [&](const char* device) {
      protocol::Envelope e{version, device, stamp, 0, {}};
      for (const auto& [name, entries] : facts) {
        if (version == protocol::HeaderVersion::kV2 && name == device) e.metadata = entries;
      }
      return e;
    };
    auto add = [&](protocol::WireMessage wire, std::shared_ptr<const void> keep_alive) {
      messages.push_back({std::move(wire), std::move(keep_alive), Lane::kStream, result_set});
    };
    add(protocol::encode_image(*displacement, env(kDisplacement)), displacement);
    add(protocol::encode_image(*warped, env(kWarpedMri)), warped);
    add(protocol::encode_polydata(outputs->surface, env(kSurface)), outputs);
    add(protocol::encode_polydata(outputs->vessels, env(kVessels)), outputs);
    add(protocol::encode_polydata(outputs->tumor, env(kTumor)), outputs);
    add(protocol::encode_string(protocol::Text{3, provenance}, env(kProvenance)), nullptr);
    return messages;
  });
}

std::uint64_t Service::new_result_set() {
  std::lock_guard lock(mutex_);
  return next_result_set_++;
}

void Service::post_result_set(const std::string& case_id,
                              const std::function<std::vector<OutgoingMessage>(protocol::HeaderVersion)>& encode) {
  std::vector<Target> targets;
  {
    std::lock_guard lock(mutex_);
    targets = targets_locked(std::nullopt, case_id);
  }
  std::map<protocol::HeaderVersion, std::vector<OutgoingMessage>> encoded;
  for (const auto& [outbox, version, origin] : targets) {
    auto it = encoded.find(version);
    if (it == encoded.end()) it = encoded.emplace(version, encode(version)).first;
    for (const OutgoingMessage& m : it->second) outbox->post(m);
  }
}

void Service::on_job_event(const JobEvent& e) {
  if (e.kind == JobKind::kPrepare) return;  // internal: logged by the job queue, listed by GET_STATUS
  json j{{"job", e.job_id},     {"kind", job_kind_name(e.kind)}, {"case", e.case_id},
         {"state", job_state_name(e.state)}, {"queued_s", e.queued_s}, {"elapsed_s", e.elapsed_s}};
  if (e.state == JobState::kRunning && !e.stage.empty()) {
    j["stage"] = e.stage;
    j["fraction"] = e.fraction;
  }
  if (!e.message.empty()) j["message"] = e.message;
  if (e.state == JobState::kDone && e.kind == JobKind::kRegister) {
    std::lock_guard lock(mutex_);
    const auto c = cases_.find(e.case_id);
    if (c != cases_.end() && c->second.last_result) {
      json results = json::object();
      for (const auto& [device, entries] : result_facts(*c->second.last_result)) {
        for (const auto& m : entries) results[device][m.key] = m.value;
      }
      j["results"] = results;
    }
    if (c != cases_.end() && !c->second.last_acquisition.reconstruction_json.empty()) {
      j["reconstruction"] = json::parse(c->second.last_acquisition.reconstruction_json);
    }
  }
  if (is_terminal(e.state)) {
    json stages = json::array();
    for (const auto& s : e.stages) stages.push_back({{"name", s.name}, {"seconds", s.seconds}});
    j["stages"] = stages;
    if (e.error_kind != ErrorKind::kOk) j["error_kind"] = std::string(protocol::error_kind_name(e.error_kind));
  }
  protocol::Status status;
  switch (e.state) {
    case JobState::kQueued:
    case JobState::kRunning:
    case JobState::kDone: status = protocol::status_for(ErrorKind::kOk, ""); break;
    case JobState::kFailed: status = protocol::status_for(e.error_kind, ""); break;
    case JobState::kTimedOut: status = protocol::status_for(ErrorKind::kTimeout, ""); break;
    case JobState::kCancelled:
      status = protocol::status_for(e.error_kind == ErrorKind::kShuttingDown ? ErrorKind::kShuttingDown
                                                                             : ErrorKind::kInternal, "");
      break;
  }
  status.subcode = static_cast<std::int64_t>(e.job_id);
  status.error_name = job_state_name(e.state);
  status.message = j.dump();
  std::vector<Target> targets;
  {
    std::lock_guard lock(mutex_);
    targets = targets_locked(e.origin_session, e.case_id);
  }
  for (const auto& [outbox, version, origin] : targets) {
    const protocol::Envelope env{version, kJobDevice, now_stamp(), 0, {}};
    // Queued is the answer to the origin's message that started the job: it keeps its
    // place among that session's replies (a later request is answered after it).
    const Lane lane = origin && e.state == JobState::kQueued ? Lane::kReply : Lane::kStream;
    outbox->post({protocol::encode_status(status, env), nullptr, lane, 0});
  }
}

std::string Service::require_case(SessionId id, const protocol::XmlElement& command) {
  if (const auto c = command.attribute("Case")) {
    check_case_id(*c);
    return *c;
  }
  std::lock_guard lock(mutex_);
  const auto c = case_of_locked(id);
  if (!c) throw JobError(ErrorKind::kNotReady, "no case selected (send SelectCase or give Case=\"...\")");
  return *c;
}

void Service::on_command(SessionId id, const protocol::CommandRequest& request) {
  CommandOutcome outcome;
  try {
    outcome = run_command(id, request);
  } catch (const std::exception& e) {
    outcome = CommandOutcome{protocol::CommandReply{false, e.what(), {}}, nullptr};
  }
  const protocol::CommandReply& reply = outcome.reply;
  if (!reply.success) spdlog::warn("session {}: command {} failed: {}", id, request.name, reply.message);
  post(id, OutgoingMessage{protocol::encode_command_reply(request, reply, now_stamp()), nullptr});
  if (outcome.then) {
    try {
      outcome.then();
    } catch (const std::exception& e) {
      send_error(id, kJobDevice, ErrorKind::kShuttingDown, std::string("job not started: ") + e.what());
    }
  }
}

// The command table: every command the daemon takes, with its attributes and effect (the
// peer-facing documentation is server/README.md, "Commands"; keep the two in step).
const std::vector<Service::CommandSpec>& Service::commands() {
  static const std::vector<CommandSpec> table = {
      {"ListCases", "the stored cases: Cases=\"a,b\", Message = JSON list (id, has_model, model_bytes, preop)",
       &Service::command_list_cases},
      {"SelectCase", "Case: sets the session's and the active case (created if new); HasModel",
       &Service::command_select_case},
      {"BuildModel", "[Case]: builds the model from the uploaded preop data on the build lane; JobId",
       &Service::command_build_model},
      {"StartRegistration", "[Case]: registers the last acquisition again; JobId",
       &Service::command_start_registration},
      {"Cancel", "[JobId] or [Case]: cancels one job, or every job of the case, its unpaired US halves and its open "
                 "acquisition of 2D frames",
       &Service::command_cancel},
      {"StartAcquisition", "[Case]: opens an acquisition of tracked 2D frames (US_BMODE_FRAME, US_DOPPLER_FRAME); "
                           "restarts an open one",
       &Service::command_start_acquisition},
      {"StopAcquisition", "[Case]: closes it; reconstructs and registers its frames; JobId, BmodeFrames, DopplerFrames, "
                          "DroppedFrames",
       &Service::command_stop_acquisition},
      {"ContinueFromLast", "[Case]: later acquisitions start from the last result; HasResult",
       &Service::command_continue_or_reset},
      {"ResetToPreop", "[Case]: later acquisitions start from the preop model again",
       &Service::command_continue_or_reset},
      {"Subscribe", "[Case]: this session receives the case's results and job STATUS; Subscriptions",
       &Service::command_subscription},
      {"Unsubscribe", "[Case]: undoes Subscribe; Subscriptions", &Service::command_subscription},
      {"GetStatus", "Message = the GET_STATUS JSON", &Service::command_get_status},
      {"GetParameters", "[Case]: every parameter as section.key=\"value\", the case's or the daemon defaults",
       &Service::command_get_parameters},
      {"SetParameters", "[Case], section.key=\"value\"..., [Rebuild=\"true\"]: all or nothing, saved with the case",
       &Service::command_set_parameters},
      {"SetDeviceRole", "Device, Role, [Pose]: maps a third-party device name to a role (empty Role removes)",
       &Service::command_set_device_role},
      {"Help", "Message = JSON object: every command and its usage", &Service::command_help},
  };
  return table;
}

Service::CommandOutcome Service::run_command(SessionId id, const protocol::CommandRequest& request) {
  spdlog::info("session {}: command {}", id, request.name);
  std::vector<std::string> known;
  for (const CommandSpec& command : commands()) {
    if (request.name == command.name) return (this->*command.run)(id, request);
    known.emplace_back(command.name);
  }
  throw JobError(ErrorKind::kUnknownCommand,
                 "unknown command '" + request.name + "' (known: " + join(known, ", ") + ")");
}

Service::CommandOutcome Service::command_help(SessionId /*id*/, const protocol::CommandRequest& /*request*/) {
  json usage = json::object();
  for (const CommandSpec& command : commands()) usage[command.name] = command.usage;
  return {true, usage.dump(), {}};
}

Service::CommandOutcome Service::command_list_cases(SessionId /*id*/, const protocol::CommandRequest& /*request*/) {
  std::vector<std::string> ids;
  json list = json::array();
  for (const auto& s : store_.list()) {
    ids.push_back(s.id);
    list.push_back(case_json(s));
  }
  return {true, list.dump(), {{"Cases", join(ids, ",")}}};
}

Service::CommandOutcome Service::command_select_case(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  const auto c = x.attribute("Case");
  if (!c) throw std::invalid_argument("SelectCase needs Case=\"...\"");
  check_case_id(*c);
  const bool stored = store_.find(*c).has_value();
  const bool has_model = store_.has_model(*c);
  bool changed = false;
  {
    std::lock_guard lock(mutex_);
    changed = select_locked(id, *c);
    case_state_locked(*c);
  }
  if (changed) on_active_case_changed(*c);
  return {true, (stored ? "selected case " : "selected new case ") + *c,
          {{"Case", *c}, {"HasModel", has_model ? "true" : "false"}}};
}

Service::CommandOutcome Service::command_build_model(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  const std::string c = require_case(id, x);
  const auto summary = store_.find(c);
  const auto has = [&](const char* n) {
    return summary && std::find(summary->preop.begin(), summary->preop.end(), n) != summary->preop.end();
  };
  if (!has(kMri) || !has(kLabels) || (!has(kMra) && !has(kMraVessels))) {
    throw JobError(ErrorKind::kNotReady, "case " + c + " needs MRI, LABELS and MRA (or MRA_VESSELS) uploaded; has: " +
                                             (summary ? join(summary->preop, ", ") : std::string("nothing")));
  }
  bool changed = false;
  {
    std::lock_guard lock(mutex_);
    changed = select_locked(id, c);
  }
  if (changed) on_active_case_changed(c);
  const std::uint64_t job = jobs_->reserve_id();
  return {{true, "building the model of case " + c, {{"Case", c}, {"JobId", std::to_string(job)}}},
          [this, id, c, job] { submit_build(id, c, job); }};
}

Service::CommandOutcome Service::command_start_registration(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  const std::string c = require_case(id, x);
  StampedAcquisition acquisition;
  {
    std::lock_guard lock(mutex_);
    acquisition = case_state_locked(c).last_acquisition;
  }
  if (!acquisition.acquisition) throw JobError(ErrorKind::kNotReady, "case " + c + " has no acquisition yet (send US_DOPPLER and US_BMODE)");
  if (!store_.has_model(c)) throw JobError(ErrorKind::kNotReady, "case " + c + " has no model");
  const std::uint64_t job = jobs_->reserve_id();
  return {{true, "registering the last acquisition of case " + c, {{"Case", c}, {"JobId", std::to_string(job)}}},
          [this, id, c, acquisition, job] { submit_registration(id, c, acquisition, job); }};
}

Service::CommandOutcome Service::command_cancel(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  std::size_t n = 0;
  const std::string reason = "cancelled by session " + std::to_string(id);
  if (const auto job = x.attribute("JobId")) {
    std::uint64_t jid = 0;
    try {
      jid = std::stoull(*job);
    } catch (const std::exception&) {
      throw std::invalid_argument("JobId '" + *job + "' is not a job number");
    }
    n = jobs_->cancel(jid, reason) ? 1 : 0;
  } else {
    const std::string c = require_case(id, x);
    n = jobs_->cancel_case(c, reason);
    std::lock_guard lock(mutex_);
    CaseState& cs = case_state_locked(c);
    cs.doppler.reset();
    cs.bmode.reset();
    cs.stream.reset();
  }
  return {true, std::to_string(n) + " job(s) cancelled", {{"Cancelled", std::to_string(n)}}};
}

Service::CommandOutcome Service::command_continue_or_reset(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  const std::string& name = request.name;
  const std::string c = require_case(id, x);
  std::lock_guard lock(mutex_);
  CaseState& cs = case_state_locked(c);
  if (name == "ContinueFromLast") {
    cs.continue_from_last = true;
    return {true, cs.last_result ? "the next acquisition continues from the last result"
                                 : "no result yet: the next acquisition starts from the preop model, later ones continue",
            {{"HasResult", cs.last_result ? "true" : "false"}}};
  }
  cs.continue_from_last = false;
  cs.last_result.reset();
  cs.doppler.reset();
  cs.bmode.reset();
  return {true, "case " + c + " returned to the preop model", {}};
}

Service::CommandOutcome Service::command_subscription(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  const std::string& name = request.name;
  const std::string c = require_case(id, x);
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) throw std::runtime_error("session " + std::to_string(id) + " is closed");
  std::set<std::string>& subscriptions = it->second.subscriptions;
  if (name == "Subscribe") {
    subscriptions.insert(c);
  } else {
    subscriptions.erase(c);
  }
  const std::vector<std::string> list(subscriptions.begin(), subscriptions.end());
  return {true, (name == "Subscribe" ? "this session receives the results of case " : "unsubscribed from case ") + c,
          {{"Case", c}, {"Subscriptions", join(list, ",")}}};
}

Service::CommandOutcome Service::command_get_status(SessionId /*id*/, const protocol::CommandRequest& /*request*/) {
  return {true, status_json(), {}};
}

Service::CommandOutcome Service::command_get_parameters(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  Parameters p = defaults_;
  std::string whose = "daemon defaults";
  {
    std::lock_guard lock(mutex_);
    std::optional<std::string> c = case_of_locked(id);
    if (const auto a = x.attribute("Case")) {
      check_case_id(*a);
      c = *a;
    }
    if (c) {
      p = case_state_locked(*c).parameters;
      whose = "case " + *c;
    }
  }
  const ParameterEntries entries = parameter_entries(p);
  return {true, std::to_string(entries.size()) + " parameters of " + whose, entries};
}

Service::CommandOutcome Service::command_set_parameters(SessionId id, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  const std::string c = require_case(id, x);
  ParameterEntries changes;
  for (const auto& [key, value] : x.attributes) {
    if (key != "Name" && key != "Case" && key != "Rebuild") changes.emplace_back(key, value);
  }
  if (changes.empty()) throw std::invalid_argument("SetParameters names no parameter (give section.key=\"value\")");
  const bool rebuild = x.attribute("Rebuild").value_or("false") == "true";
  // Without a model there is nothing to rebuild: every key is taken for the next build.
  const bool has_model = store_.has_model(c);
  ParameterChangeOutcome outcome;
  {
    std::lock_guard lock(mutex_);
    CaseState& cs = case_state_locked(c);
    outcome = apply_parameter_changes(cs.parameters, changes, rebuild || !has_model);
    cs.parameters = outcome.parameters;
  }
  store_.save_parameters(c, outcome.parameters);
  std::vector<std::string> keys;
  for (const auto& [k, v] : changes) keys.push_back(k + "=" + v);
  if (has_model && !outcome.rebuild_keys.empty()) {
    const std::uint64_t job = jobs_->reserve_id();
    return {{true, "case " + c + ": set " + join(keys, ", ") + "; rebuilding the model", {{"JobId", std::to_string(job)}}},
            [this, id, c, job] { submit_build(id, c, job); }};
  }
  return {true, "case " + c + ": set " + join(keys, ", "), {}};
}

Service::CommandOutcome Service::command_set_device_role(SessionId /*id*/, const protocol::CommandRequest& request) {
  const protocol::XmlElement& x = request.xml;
  const auto device = x.attribute("Device");
  if (!device) throw std::invalid_argument("SetDeviceRole needs Device=\"...\"");
  protocol::check_device_name(*device);
  const std::string role = x.attribute("Role").value_or("");
  const std::string pose = x.attribute("Pose").value_or("");
  std::lock_guard lock(mutex_);
  if (role.empty()) {
    aliases_.erase(*device);
    return {true, "device " + *device + " has no role any more", {}};
  }
  if (!is_preop_image(role) && !is_preop_mesh(role) && !is_us(role) && !is_us_frame(role) && role != kReferenceToRasRole) {
    throw std::invalid_argument("role '" + role + "' is not one of MRI, LABELS, MRA, BRAIN_MESH, TUMOR_MESH, "
                                "MRA_VESSELS, US_DOPPLER, US_BMODE, US_DOPPLER_FRAME, US_BMODE_FRAME, REFERENCE_TO_RAS");
  }
  if (role == kReferenceToRasRole) {
    if (!pose.empty()) throw std::invalid_argument("role REFERENCE_TO_RAS names a TRANSFORM; it takes no Pose");
    for (auto it = aliases_.begin(); it != aliases_.end();) {  // one device holds it
      it = it->second.role == kReferenceToRasRole ? aliases_.erase(it) : std::next(it);
    }
  }
  aliases_[*device] = DeviceRole{role, pose};
  return {true, "device " + *device + " is " + role + (pose.empty() ? "" : " posed by TRANSFORM " + pose), {}};
}

std::string Service::status_json() const {
  const auto snapshot = jobs_->snapshot();
  const MemoryUse memory = memory_use();
  json jobs = json::array();
  for (const auto& j : snapshot) {
    jobs.push_back({{"job", j.id}, {"kind", job_kind_name(j.kind)}, {"case", j.case_id},
                    {"state", job_state_name(j.state)}, {"stage", j.stage}, {"fraction", j.fraction}});
  }
  json cases = json::array();
  for (const auto& s : store_.list()) cases.push_back(case_json(s));
  std::lock_guard lock(mutex_);
  json acquisitions = json::array();
  for (const auto& [id, cs] : cases_) {
    if (!cs.stream && cs.frames_ignored == 0) continue;
    json a{{"case", id}, {"open", cs.stream != nullptr}, {"frames_ignored", cs.frames_ignored}};
    if (cs.stream) {
      a["bmode_frames"] = cs.stream->frames(FrameChannel::kBmode);
      a["doppler_frames"] = cs.stream->frames(FrameChannel::kDoppler);
      a["frames_dropped"] = cs.stream->dropped();
      a["megabytes"] = static_cast<double>(cs.stream->bytes()) / 1e6;
    }
    acquisitions.push_back(a);
  }
  return json{{"daemon", "brainshift"},
              {"pipeline", pipeline_.name()},
              {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count()},
              {"sessions", sessions_.size()},
              {"active_case", active_case_.value_or("")},
              {"cases", cases},
              {"jobs", jobs},
              {"acquisitions", acquisitions},
              {"transforms_received", transforms_received_},
              {"rss_kib", memory.rss_kib},
              {"peak_rss_kib", memory.peak_rss_kib}}
      .dump();
}

}  // namespace brainshift::server
