// FrameStream: one acquisition of tracked 2D ultrasound frames streamed to the daemon, from
// StartAcquisition to StopAcquisition (issue 16; server/README.md, "Tracked 2D frames").
//
// It holds, for one case:
//  - the B-mode and Doppler frames as they came, one byte a pixel (an RGB frame is mapped on
//    arrival, reconstruction/frame_intensity.h), each with its time stamp and either its
//    pose, the IMAGE matrix itself (ImageToReference: PLUS's Image_Reference), or the name
//    of the TRANSFORM its matrix is relative to (the matrix is then ImageToProbe and the
//    pose ProbeToReference is matched by time stamp when the stream is finished);
//  - the TRANSFORMs received meanwhile, by device name (reconstruction/pose_history.h), each
//    device's history seeded at the start with its last pose before it;
//  - the limits of ReconstructionParameters: frames (both channels together), bytes and
//    duration (first to last frame). A frame beyond a limit is dropped and counted.
// Memory: the frames' pixels (one byte each, bounded by the byte limit) plus at most
// kMaxPoseDevices devices x kMaxPoseRateHz x max_duration_s poses of 136 bytes (33 MB at
// the default 120 s), the oldest of a device dropped first.
//
// Times are seconds on the senders' clocks (OpenIGTLink header time stamps); a message
// stamped 0 ("unused") takes its arrival time. Not thread-safe: the Service holds it under
// its lock.
#pragma once

#include "core/parameters.h"
#include "protocol/image_volume.h"
#include "reconstruction/frame_intensity.h"
#include "reconstruction/pose_history.h"
#include "reconstruction/tracked_frame.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace brainshift::server {

// An OpenIGTLink header time stamp (32.32 fixed point) in seconds; 0 ("unused") gives the
// time now, so an unstamped message is taken at its arrival.
double stamp_seconds(std::uint64_t igtl_timestamp);

// The two frame lists of a finished stream, posed, ready for reconstruct_acquisition.
struct PosedFrames {
  std::vector<TrackedFrame> bmode, doppler;
  int unposed = 0;  // frames whose TRANSFORM had no pose near their time (pose_valid false)
};

class FrameStream {
 public:
  static constexpr std::size_t kMaxPoseDevices = 8;
  static constexpr double kMaxPoseRateHz = 250;  // the fastest optical trackers (NDI Vega: 250 Hz)

  explicit FrameStream(const ReconstructionParameters& limits);

  // Adds one frame. `image` must be one 8-bit frame: size W x H x 1, scalar type uint8 with
  // 1 component (grey) or 3 (RGB); anything else throws std::invalid_argument naming
  // `device`. Returns "" when the frame is kept, else why it was dropped (a limit).
  std::string add_frame(FrameChannel channel, const protocol::ImageVolume& image, const std::string& device,
                        const std::string& pose_device, double t_s);

  // Records a TRANSFORM of `device` at t_s (see PoseHistory::add; beyond kMaxPoseDevices
  // devices, new ones are not recorded).
  void add_pose(const std::string& device, double t_s, const Matrix4Rows& pose);

  // Poses every frame (a frame stamped t posed by TRANSFORM P gets P's pose at
  // t + limits.time_offset_s, or pose_valid false, reconstruction/pose_history.h) and hands
  // the frames out; the stream is empty afterwards.
  PosedFrames take_posed_frames();

  int frames(FrameChannel channel) const;
  int dropped() const { return dropped_; }
  std::uint64_t bytes() const { return bytes_; }
  double last_time_s() const { return last_time_s_; }

 private:
  struct HeldFrame {
    TrackedFrame frame;       // image_to_reference_mm: the IMAGE matrix (ImageToReference or ImageToProbe)
    std::string pose_device;  // "" when the matrix is the pose
  };
  ReconstructionParameters limits_;
  std::size_t poses_per_device_;
  std::vector<HeldFrame> bmode_, doppler_;
  std::map<std::string, PoseHistory> poses_;
  std::uint64_t bytes_ = 0;
  int dropped_ = 0;
  double first_time_s_ = 0, last_time_s_ = 0;
};

}  // namespace brainshift::server
