// The Service's input of tracked 2D ultrasound frames (issue 16; server/README.md, "Tracked
// 2D frames"): StartAcquisition opens a FrameStream for the case, US_BMODE_FRAME and
// US_DOPPLER_FRAME IMAGEs fill it (TRANSFORMs are recorded into it by on_transform),
// StopAcquisition closes it and queues one register-lane job that reconstructs the two
// volumes (reconstruction/volume_reconstruction.h), sends them back as RECON_BMODE and
// RECON_DOPPLER, and registers them as an acquisition of volumes would be.
#include "server/service.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "protocol/header.h"
#include "protocol/image_codec.h"
#include "reconstruction/volume_reconstruction.h"
#include "server/device_names.h"
#include "server/wire_volumes.h"

namespace brainshift::server {

using protocol::ErrorKind;
using json = nlohmann::json;

std::optional<protocol::Pose> Service::reference_to_ras_locked() const {
  std::string device = kReferenceToRas;
  for (const auto& [name, role] : aliases_) {
    if (role.role == kReferenceToRasRole) device = name;
  }
  const auto it = poses_.find(device);
  if (it == poses_.end()) return std::nullopt;
  return it->second.pose;
}

void Service::on_us_frame(SessionId id, const std::string& case_id, const DeviceRole& role, const protocol::Frame& frame,
                          const protocol::ImageVolume& image) {
  const std::string& device = frame.header.device_name;
  const FrameChannel channel = role.role == kBmodeFrame ? FrameChannel::kBmode : FrameChannel::kDoppler;
  const double t_s = stamp_seconds(frame.header.timestamp);
  ErrorKind kind = ErrorKind::kOk;
  std::string answer;
  {
    std::lock_guard lock(mutex_);
    CaseState& cs = case_state_locked(case_id);
    if (!cs.stream) {
      // A live source streams all the time: frames between acquisitions are counted, and
      // only the first is answered, so a source that never reads is not flooded.
      ++cs.frames_ignored;
      if (cs.told_ignored) return;
      cs.told_ignored = true;
      kind = ErrorKind::kNotReady;
      answer = "IMAGE '" + device + "': case " + case_id + " has no acquisition open; frames are ignored until " +
               "StartAcquisition (this is said once)";
    } else {
      const std::string dropped = cs.stream->add_frame(channel, image, device, role.pose_device, t_s);
      cs.stream_stamp = std::max(cs.stream_stamp, frame.header.timestamp);
      if (dropped.empty() || cs.told_limit) return;
      cs.told_limit = true;
      kind = ErrorKind::kTooLarge;
      answer = "IMAGE '" + device + "': case " + case_id + ": " + dropped;
    }
  }
  send_error(id, device, kind, answer);
}

Service::CommandOutcome Service::command_start_acquisition(SessionId id, const protocol::CommandRequest& request) {
  const std::string c = require_case(id, request.xml);
  if (!store_.has_model(c)) {
    throw JobError(ErrorKind::kNotReady,
                   "case " + c + " has no model yet (upload the preop images and send BuildModel)");
  }
  int restarted = 0;
  bool changed = false;
  {
    std::lock_guard lock(mutex_);
    changed = select_locked(id, c);
    CaseState& cs = case_state_locked(c);
    if (cs.stream) restarted = cs.stream->frames(FrameChannel::kBmode) + cs.stream->frames(FrameChannel::kDoppler);
    cs.stream = std::make_shared<FrameStream>(cs.parameters.reconstruction);
    // The last pose of every device before the start, so the first frames have a pose before them.
    for (const auto& [device, latest] : poses_) cs.stream->add_pose(device, latest.t_s, latest.pose.X_ras_device);
    cs.stream_stamp = 0;
    cs.told_ignored = false;
    cs.told_limit = false;
  }
  if (changed) on_active_case_changed(c);
  std::string message = "acquisition of case " + c + " open: send US_BMODE_FRAME and US_DOPPLER_FRAME, then StopAcquisition";
  if (restarted > 0) message += " (the acquisition open before was restarted: its " + std::to_string(restarted) + " frames dropped)";
  return {true, message, {{"Case", c}}};
}

Service::CommandOutcome Service::command_stop_acquisition(SessionId id, const protocol::CommandRequest& request) {
  const std::string c = require_case(id, request.xml);
  std::shared_ptr<FrameStream> stream;
  std::uint64_t stamp = 0;
  Parameters parameters;
  std::optional<protocol::Pose> reference_to_ras;
  {
    std::lock_guard lock(mutex_);
    CaseState& cs = case_state_locked(c);
    if (!cs.stream) throw JobError(ErrorKind::kNotReady, "case " + c + " has no acquisition open (send StartAcquisition)");
    stream = std::move(cs.stream);
    cs.stream.reset();
    stamp = cs.stream_stamp;
    parameters = cs.parameters;
    reference_to_ras = reference_to_ras_locked();
    cs.told_ignored = false;
  }
  const int bmode = stream->frames(FrameChannel::kBmode), doppler = stream->frames(FrameChannel::kDoppler);
  if (!store_.has_model(c)) throw JobError(ErrorKind::kNotReady, "case " + c + " has no model");
  const std::uint64_t job = jobs_->reserve_id();
  const std::vector<std::pair<std::string, std::string>> attributes = {{"Case", c},
                                                                     {"JobId", std::to_string(job)},
                                                                     {"BmodeFrames", std::to_string(bmode)},
                                                                     {"DopplerFrames", std::to_string(doppler)},
                                                                     {"DroppedFrames", std::to_string(stream->dropped())}};
  auto start = [this, id, c, stream, stamp, parameters, reference_to_ras, job] {
    submit_register_job(id, c, job,
                        [this, c, stream, stamp, parameters, reference_to_ras](const ProgressCallback& progress,
                                                                               const CancelToken& cancel) {
                          stream_work(c, stream, stamp, reference_to_ras, parameters, progress, cancel);
                        });
  };
  return {{true,
           "reconstructing and registering " + std::to_string(bmode) + " B-mode and " + std::to_string(doppler) +
               " Doppler frames of case " + c,
           attributes},
          start};
}

void Service::stream_work(const std::string& case_id, const std::shared_ptr<FrameStream>& stream, std::uint64_t stamp,
                          const std::optional<protocol::Pose>& reference_to_ras, const Parameters& parameters,
                          const ProgressCallback& progress, const CancelToken& cancel) {
  progress("reconstruct", 0.0, "reconstructing the Doppler and B-mode volumes from the tracked frames");
  const int dropped = stream->dropped();
  PosedFrames posed = stream->take_posed_frames();
  const int unposed = posed.unposed;
  const Matrix4Rows reference = reference_to_ras ? reference_to_ras->X_ras_device : kIdentity4;
  SweepVolumes volumes =
      reconstruct_acquisition(posed.bmode, posed.doppler, reference, reconstruction_options(parameters.reconstruction));
  posed = PosedFrames{};  // the frames' memory goes before the registration's
  cancel.throw_if_stopped();
  const json report = {
      {"bmode", report_json(volumes.bmode_report)},
      {"doppler", report_json(volumes.doppler_report)},
      {"frames_without_pose", unposed},
      {"frames_dropped_at_limits", dropped},
      {"grid", {{"size", volumes.bmode.size}, {"spacing_mm", parameters.reconstruction.spacing_mm}}},
      {"reference_to_ras", reference_to_ras ? "TRANSFORM " + std::string(kReferenceToRas)
                                            : "none received: the tracker's Reference frame is taken as RAS"}};
  auto acquisition = std::make_shared<Acquisition>();
  acquisition->bmode = std::move(volumes.bmode);
  acquisition->doppler = std::move(volumes.doppler);
  acquisition->timestamp_ns = protocol::timestamp_to_ns(stamp);
  const StampedAcquisition stamped{acquisition, stamp, report.dump()};
  {
    std::lock_guard lock(mutex_);
    case_state_locked(case_id).last_acquisition = stamped;
  }
  spdlog::info("case {}: reconstructed {} of {} B-mode and {} of {} Doppler frames onto {}x{}x{} voxels", case_id,
               volumes.bmode_report.frames_used, volumes.bmode_report.frames, volumes.doppler_report.frames_used,
               volumes.doppler_report.frames, acquisition->bmode.size[0], acquisition->bmode.size[1],
               acquisition->bmode.size[2]);
  progress("send_reconstruction", 0.1, "queueing RECON_BMODE and RECON_DOPPLER");
  const std::uint64_t result_set = new_result_set();
  send_reconstruction(case_id, *acquisition, stamp, result_set);
  register_work(case_id, stamped, parameters, progress, cancel, result_set);
}

void Service::send_reconstruction(const std::string& case_id, const Acquisition& acquisition, std::uint64_t stamp,
                                  std::uint64_t result_set) {
  auto bmode = std::make_shared<protocol::ImageVolume>(from_scalar_volume(acquisition.bmode));
  auto doppler = std::make_shared<protocol::ImageVolume>(from_scalar_volume(acquisition.doppler));
  post_result_set(case_id, [&](protocol::HeaderVersion version) {
    std::vector<OutgoingMessage> messages;
    messages.push_back({protocol::encode_image(*bmode, {version, kReconBmode, stamp, 0, {}}), bmode, Lane::kStream, result_set});
    messages.push_back(
        {protocol::encode_image(*doppler, {version, kReconDoppler, stamp, 0, {}}), doppler, Lane::kStream, result_set});
    return messages;
  });
}

}  // namespace brainshift::server
