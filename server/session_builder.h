// A session recording written from volumes, without a live console: what a navigation
// console would send for one case (server/README.md), for `brainshift replay` and the
// benchmark. Used to make the colin27 phantom session at first run (deterministic: fixed
// time stamps, the same volumes give the same bytes).
//
// Messages, all header v1, direction "received", time stamps 1 ms apart from `start_ns`:
//   COMMAND SelectCase Case=<case_id>
//   [COMMAND SetParameters with `parameter_overrides`]
//   IMAGE MRI (float32), IMAGE LABELS (uint16), IMAGE MRA (float32, if not empty)
//   [POLYDATA MRA_VESSELS, if given]
//   COMMAND BuildModel
//   per acquisition: IMAGE US_DOPPLER, IMAGE US_BMODE (float32; the pair starts a
//   registration), with ContinueFromLast before the second one if `continue_from_last`;
//   then, with a `sweep`, the acquisition as a stream of tracked 2D frames in PLUS's way
//   (server/README.md, "Tracked 2D frames"):
//     TRANSFORM ReferenceToRas
//     COMMAND SetDeviceRole Device=Bmode_Probe Role=US_BMODE_FRAME Pose=ProbeToReference
//     COMMAND SetDeviceRole Device=Doppler_Probe Role=US_DOPPLER_FRAME Pose=ProbeToReference
//     COMMAND StartAcquisition
//     per frame, stamped at the frame's time: TRANSFORM ProbeToReference (only when the
//     tracker saw the probe; stamped tracker_offset_s later), IMAGE Bmode_Probe, IMAGE
//     Doppler_Probe (uint8, W x H x 1, matrix = ImageToProbe)
//     COMMAND StopAcquisition
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "reconstruction/tracked_frame.h"

namespace brainshift::server {

// A freehand sweep of tracked 2D frames: B-mode and Doppler frame f were taken together,
// at bmode[f].timestamp_s (s, from any origin), with the pose ProbeToReference in their
// image_to_reference_mm (pose_valid false: the tracker lost the probe for that frame).
struct SweepStream {
  std::vector<TrackedFrame> bmode, doppler;
  Matrix4Rows image_to_probe = kIdentity4;    // the calibration, mm per pixel in its first two columns
  Matrix4Rows reference_to_ras = kIdentity4;  // the navigation system's patient registration
  // The tracker's clock ahead of the video's: each pose TRANSFORM is stamped this much
  // after its frames (the daemon undoes it with reconstruction.time_offset_s), s.
  double tracker_offset_s = 0;
};

struct SessionSpec {
  std::string case_id;
  ScalarVolume mri;
  LabelVolume labels;
  ScalarVolume mra;                           // may be empty if mra_vessels is given
  std::optional<SkeletonGraph> mra_vessels;   // RAS mm
  std::vector<std::pair<ScalarVolume, ScalarVolume>> acquisitions;  // (Doppler, B-mode), RAS
  std::vector<std::pair<std::string, std::string>> parameter_overrides;  // section.key, value
  bool continue_from_last = false;
  std::optional<SweepStream> sweep;           // streamed after the acquisitions
  std::int64_t start_ns = 1'700'000'000'000'000'000;  // first time stamp, ns since the epoch
};

// Throws std::invalid_argument for a bad case id or empty MRI/LABELS, protocol::ProtocolError
// for a volume the wire cannot carry, and the recording writer's errors.
void write_session_recording(const std::filesystem::path& path, const SessionSpec& spec);

}  // namespace brainshift::server
