#include "server/session_builder.h"

#include <stdexcept>

#include "protocol/command_codec.h"
#include "protocol/image_codec.h"
#include "protocol/polydata_codec.h"
#include "protocol/recording_writer.h"
#include "protocol/xml_element.h"
#include "server/case_id.h"
#include "server/wire_volumes.h"

namespace brainshift::server {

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
  auto add = [&](const protocol::WireMessage& m) {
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
}

}  // namespace brainshift::server
