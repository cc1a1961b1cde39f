// brainshift_recording: list or export the messages of a session recording (.igtlrec).
//
//   brainshift_recording list FILE          one line per record: index, offset, direction,
//                                           arrival time (ns), header version, type, device,
//                                           body bytes, and a decoded summary
//   brainshift_recording export FILE DIR    writes each message, exactly as on the wire, to
//                                           DIR/NNNNNN_<in|out>_<TYPE>_<device>.igtl
// A torn tail is reported on stderr and is not an error (exit 0); a file that is not a
// recording exits 1; bad usage exits 2.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "protocol/error.h"
#include "protocol/message.h"
#include "protocol/recording_reader.h"

namespace bp = brainshift::protocol;

namespace {

std::string safe_file_part(std::string s) {
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  }
  return s;
}

int run(const std::string& mode, const std::filesystem::path& file, const std::filesystem::path& dir) {
  bp::RecordingReader reader(file);
  std::uint64_t index = 0;
  if (mode == "export") std::filesystem::create_directories(dir);
  while (auto rec = reader.next()) {
    const char* dir_name = rec->direction == bp::Direction::kReceived ? "in" : "out";
    std::string line = std::to_string(index) + "\t" + std::to_string(rec->file_offset) + "\t" +
                       dir_name + "\t" + std::to_string(rec->arrival_time_ns);
    std::string type = "?", device;
    try {
      const bp::Frame frame = bp::frame_of(*rec);
      type = frame.header.type;
      device = frame.header.device_name;
      line += "\tv" + std::to_string(static_cast<int>(frame.header.version)) + "\t" + type + "\t" +
              device + "\t" + std::to_string(frame.header.body_size);
      try {
        line += "\t" + bp::describe(bp::decode_message(frame));
      } catch (const bp::ProtocolError& e) {
        line += std::string("\tundecodable: ") + e.what();
      }
    } catch (const bp::ProtocolError& e) {
      line += std::string("\tbad message: ") + e.what();
    }
    if (mode == "list") {
      std::cout << line << "\n";
    } else {
      char prefix[16];
      std::snprintf(prefix, sizeof prefix, "%06llu", static_cast<unsigned long long>(index));
      const auto path = dir / (std::string(prefix) + "_" + dir_name + "_" + safe_file_part(type) + "_" +
                               safe_file_part(device) + ".igtl");
      std::ofstream out(path, std::ios::binary);
      out.write(reinterpret_cast<const char*>(rec->message.data()),
                static_cast<std::streamsize>(rec->message.size()));
      if (!out) throw bp::ProtocolError("cannot write " + path.string());
      std::cout << path.string() << "\n";
    }
    ++index;
  }
  if (reader.torn_tail()) {
    std::cerr << "torn tail at offset " << reader.torn_tail()->offset << ": " << reader.torn_tail()->reason
              << " (skipped)\n";
  }
  std::cerr << index << " records\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string usage = "usage: brainshift_recording list FILE | export FILE DIR\n";
  if (argc < 3) {
    std::cerr << usage;
    return 2;
  }
  const std::string mode = argv[1];
  if (!((mode == "list" && argc == 3) || (mode == "export" && argc == 4))) {
    std::cerr << usage;
    return 2;
  }
  try {
    return run(mode, argv[2], argc == 4 ? argv[3] : "");
  } catch (const std::exception& e) {
    std::cerr << "brainshift_recording: " << e.what() << "\n";
    return 1;
  }
}
