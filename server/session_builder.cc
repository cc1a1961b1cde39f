#include "server/session_builder.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "protocol/command_codec.h"
#include "protocol/image_codec.h"
#include "protocol/polydata_codec.h"
#include "protocol/recording_writer.h"
#include "protocol/transform_codec.h"
#include "protocol/xml_element.h"
#include "server/case_id.h"
#include "server/wire_volumes.h"

namespace brainshift::server {
namespace {

// One frame as an IMAGE body: uint8, W x H x 1, its matrix ImageToProbe. The frame normal
// (the third column) is made non-zero, one pixel long, if the calibration leaves it out.
protocol::ImageVolume frame_image(const TrackedFrame& frame, const Matrix4Rows& image_to_probe) {
  protocol::ImageVolume image;
  image.dims_ijk = {frame.columns, frame.rows, 1};
  image.scalar_type = protocol::ScalarType::kUint8;
  image.X_ras_ijk = image_to_probe;
  auto& m = image.X_ras_ijk;
  if (std::hypot(m[2], m[6], m[10]) < 1e-6) {
    const double n[3] = {m[4] * m[9] - m[8] * m[5], m[8] * m[1] - m[0] * m[9], m[0] * m[5] - m[4] * m[1]};
    const double length = std::hypot(n[0], n[1], n[2]), pixel = std::hypot(m[0], m[4], m[8]);
    for (int r = 0; r < 3; ++r) m[4 * r + 2] = length > 0 ? n[r] / length * pixel : 0;
  }
  const auto* p = reinterpret_cast<const std::byte*>(frame.pixels.data());
  image.voxels.assign(p, p + frame.pixels.size());
  return image;
}

template <typename Add, typename Command>
void write_sweep(const SweepStream& sweep, std::int64_t& t_ns, const Add& add, const Command& command) {
  if (sweep.bmode.size() != sweep.doppler.size() || sweep.bmode.empty()) {
    throw std::invalid_argument("session sweep: " + std::to_string(sweep.bmode.size()) + " B-mode and " +
                                std::to_string(sweep.doppler.size()) + " Doppler frames (the same number > 0 needed)");
  }
  const auto stamped = [&](const std::string& device, std::int64_t at_ns) {
    return protocol::Envelope{protocol::HeaderVersion::kV1, device, protocol::timestamp_from_ns(at_ns), 0, {}};
  };
  add(protocol::encode_transform(protocol::Pose{sweep.reference_to_ras}, stamped("ReferenceToRas", t_ns)), t_ns);
  command("SetDeviceRole", {{"Device", "Bmode_Probe"}, {"Role", "US_BMODE_FRAME"}, {"Pose", "ProbeToReference"}});
  command("SetDeviceRole", {{"Device", "Doppler_Probe"}, {"Role", "US_DOPPLER_FRAME"}, {"Pose", "ProbeToReference"}});
  command("StartAcquisition", {});
  const std::int64_t start_ns = t_ns;
  const double first_s = sweep.bmode.front().timestamp_s;
  for (std::size_t f = 0; f < sweep.bmode.size(); ++f) {
    const TrackedFrame& b = sweep.bmode[f];
    const std::int64_t at_ns = start_ns + static_cast<std::int64_t>(std::llround((b.timestamp_s - first_s) * 1e9));
    if (b.pose_valid) {
      const std::int64_t pose_ns = at_ns + static_cast<std::int64_t>(std::llround(sweep.tracker_offset_s * 1e9));
      add(protocol::encode_transform(protocol::Pose{b.image_to_reference_mm}, stamped("ProbeToReference", pose_ns)), at_ns);
    }
    add(protocol::encode_image(frame_image(b, sweep.image_to_probe), stamped("Bmode_Probe", at_ns)), at_ns);
    add(protocol::encode_image(frame_image(sweep.doppler[f], sweep.image_to_probe), stamped("Doppler_Probe", at_ns)), at_ns);
  }
  t_ns = std::max(t_ns, start_ns + static_cast<std::int64_t>(std::llround((sweep.bmode.back().timestamp_s - first_s) * 1e9)) +
                            1'000'000);
  command("StopAcquisition", {});
}

}  // namespace

void write_session_recording(const std::filesystem::path& path, const SessionSpec& spec) {
  check_case_id(spec.case_id);
  if (spec.mri.voxels.empty() || spec.labels.voxels.empty()) {
    throw std::invalid_argument("session of case " + spec.case_id + ": MRI and LABELS must not be empty");
  }
  std::filesystem::remove(path);
  protocol::RecordingWriter recording(path);
  std::int64_t t_ns = spec.start_ns;
  std::uint32_t command_id = 0;
  auto envelope = [&](const std::string& device) {
    return protocol::Envelope{protocol::HeaderVersion::kV1, device, protocol::timestamp_from_ns(t_ns), 0, {}};
  };
  // A message recorded at t_ns, or at `at_ns` (a streamed frame's time), then 1 ms on.
  auto add = [&](const protocol::WireMessage& m, std::optional<std::int64_t> at_ns = std::nullopt) {
    if (at_ns) t_ns = std::max(t_ns, *at_ns);
    recording.append(protocol::Direction::kReceived, t_ns, m);
    t_ns += 1'000'000;
  };
  auto command = [&](const std::string& name, const std::vector<std::pair<std::string, std::string>>& attributes) {
    protocol::XmlElement x;
    x.name = "Command";
    x.attributes.emplace_back("Name", name);
    for (const auto& a : attributes) x.attributes.push_back(a);
    const protocol::CommandMessage c{++command_id, name, 3, protocol::write_xml_element(x)};
    add(protocol::encode_command("COMMAND", c, envelope("CONSOLE")));
  };
  auto image = [&](const std::string& device, const protocol::ImageVolume& v) { add(protocol::encode_image(v, envelope(device))); };

  command("SelectCase", {{"Case", spec.case_id}});
  if (!spec.parameter_overrides.empty()) command("SetParameters", spec.parameter_overrides);
  image("MRI", from_scalar_volume(spec.mri));
  image("LABELS", from_label_volume(spec.labels));
  if (!spec.mra.voxels.empty()) image("MRA", from_scalar_volume(spec.mra));
  if (spec.mra_vessels) add(protocol::encode_polydata(skeleton_to_mesh(*spec.mra_vessels), envelope("MRA_VESSELS")));
  command("BuildModel", {});
  for (std::size_t i = 0; i < spec.acquisitions.size(); ++i) {
    if (i == 1 && spec.continue_from_last) command("ContinueFromLast", {});
    image("US_DOPPLER", from_scalar_volume(spec.acquisitions[i].first));
    image("US_BMODE", from_scalar_volume(spec.acquisitions[i].second));
  }
  if (spec.sweep) write_sweep(*spec.sweep, t_ns, add, command);
}

}  // namespace brainshift::server
