#include "server/frame_stream.h"

#include "server/wire_volumes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace brainshift::server {
namespace {

const char* scalar_name(protocol::ScalarType type) {
  switch (type) {
    case protocol::ScalarType::kInt8: return "int8";
    case protocol::ScalarType::kUint8: return "uint8";
    case protocol::ScalarType::kInt16: return "int16";
    case protocol::ScalarType::kUint16: return "uint16";
    case protocol::ScalarType::kInt32: return "int32";
    case protocol::ScalarType::kUint32: return "uint32";
    case protocol::ScalarType::kFloat32: return "float32";
    case protocol::ScalarType::kFloat64: return "float64";
  }
  return "unknown";
}

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

}  // namespace

double stamp_seconds(std::uint64_t igtl_timestamp) {
  if (igtl_timestamp == 0) {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  }
  return static_cast<double>(igtl_timestamp >> 32) + static_cast<double>(igtl_timestamp & 0xffffffffu) / 4294967296.0;
}

FrameStream::FrameStream(const ReconstructionParameters& limits)
    : limits_(limits),
      poses_per_device_(static_cast<std::size_t>(std::ceil(kMaxPoseRateHz * limits.max_duration_s)) + 2) {}

std::string FrameStream::add_frame(FrameChannel channel, const protocol::ImageVolume& image, const std::string& device,
                                   const std::string& pose_device, double t_s) {
  const auto& d = image.dims_ijk;
  if (d[2] != 1 || d[0] < 1 || d[1] < 1) {
    throw std::invalid_argument("IMAGE '" + device + "': a tracked frame is one 2D image, W x H x 1; got " +
                                std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]));
  }
  if (image.scalar_type != protocol::ScalarType::kUint8 || (image.components != 1 && image.components != 3)) {
    throw std::invalid_argument("IMAGE '" + device + "': a tracked frame must be 8-bit, uint8 with 1 (grey) or 3 (RGB) "
                                "components; got " + std::string(scalar_name(image.scalar_type)) + " with " +
                                std::to_string(image.components) + " components");
  }
  const std::size_t pixels = static_cast<std::size_t>(d[0] * d[1]);
  const int held = frames(FrameChannel::kBmode) + frames(FrameChannel::kDoppler);
  const double span_s = held == 0 ? 0 : std::max(t_s, last_time_s_) - first_time_s_;
  std::string limit;
  if (held >= limits_.max_frames) {
    limit = "the limit of " + std::to_string(limits_.max_frames) + " frames (reconstruction.max_frames)";
  } else if (static_cast<double>(bytes_ + pixels) > limits_.max_megabytes * 1e6) {
    limit = "the limit of " + number(limits_.max_megabytes) + " MB of frames (reconstruction.max_megabytes)";
  } else if (span_s > limits_.max_duration_s) {
    limit = "the limit of " + number(limits_.max_duration_s) + " s from the first frame (reconstruction.max_duration_s)";
  }
  if (!limit.empty()) {
    ++dropped_;
    return "acquisition reached " + limit + "; later frames are dropped until StopAcquisition";
  }
  HeldFrame h;
  h.frame.columns = static_cast<int>(d[0]);
  h.frame.rows = static_cast<int>(d[1]);
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(image.voxels.data());
  if (image.components == 3) {
    h.frame.pixels = intensity_from_rgb(bytes, pixels, channel);
  } else {
    h.frame.pixels.assign(bytes, bytes + pixels);
  }
  h.frame.image_to_reference_mm = image.X_ras_ijk;
  h.frame.timestamp_s = t_s;
  h.pose_device = pose_device;
  if (held == 0) first_time_s_ = t_s;
  last_time_s_ = std::max(last_time_s_, t_s);
  bytes_ += pixels;
  (channel == FrameChannel::kBmode ? bmode_ : doppler_).push_back(std::move(h));
  return "";
}

void FrameStream::add_pose(const std::string& device, double t_s, const Matrix4Rows& pose) {
  auto it = poses_.find(device);
  if (it == poses_.end()) {
    if (poses_.size() >= kMaxPoseDevices) return;
    it = poses_.emplace(device, PoseHistory(poses_per_device_)).first;
  }
  it->second.add(t_s, pose);
}

PosedFrames FrameStream::take_posed_frames() {
  PosedFrames out;
  const auto pose_all = [&](std::vector<HeldFrame>& held, std::vector<TrackedFrame>& frames) {
    frames.reserve(held.size());
    for (HeldFrame& h : held) {
      if (!h.pose_device.empty()) {
        const auto history = poses_.find(h.pose_device);
        const std::optional<Matrix4Rows> pose =
            history == poses_.end()
                ? std::nullopt
                : history->second.at(h.frame.timestamp_s + limits_.time_offset_s, limits_.max_pose_gap_s);
        if (pose) {
          h.frame.image_to_reference_mm = compose(*pose, h.frame.image_to_reference_mm);
        } else {
          h.frame.pose_valid = false;
          ++out.unposed;
        }
      }
      frames.push_back(std::move(h.frame));
    }
    held.clear();
  };
  pose_all(bmode_, out.bmode);
  pose_all(doppler_, out.doppler);
  bytes_ = 0;
  return out;
}

int FrameStream::frames(FrameChannel channel) const {
  return static_cast<int>(channel == FrameChannel::kBmode ? bmode_.size() : doppler_.size());
}

}  // namespace brainshift::server
