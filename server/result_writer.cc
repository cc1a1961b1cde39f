#include "server/result_writer.h"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "protocol/message.h"

namespace brainshift::server {

RawMessageWriter::RawMessageWriter(std::filesystem::path out_dir) : out_dir_(std::move(out_dir)) {
  std::filesystem::create_directories(out_dir_);
}

std::string RawMessageWriter::job_dir_name(const ReplayJob& job) {
  char n[16];
  std::snprintf(n, sizeof n, "%03d", job.ordinal);
  return "job_" + std::string(n) + "_" + job.kind + "_" + job.case_id;
}

void RawMessageWriter::write_job(const ReplayJob& job) {
  const std::filesystem::path dir = out_dir_ / job_dir_name(job);
  std::filesystem::create_directories(dir);
  nlohmann::json outputs = nlohmann::json::array();
  for (const auto& f : job.results) {
    const std::filesystem::path path = dir / (f.header.device_name + ".igtl");
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(f.raw_header.data()), static_cast<std::streamsize>(f.raw_header.size()));
    out.write(reinterpret_cast<const char*>(f.body.data()), static_cast<std::streamsize>(f.body.size()));
    if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
    std::string description;
    try {
      description = protocol::describe(protocol::decode_message(f));
    } catch (const std::exception& e) {
      description = std::string("undecodable: ") + e.what();
    }
    outputs.push_back({{"device", f.header.device_name}, {"file", path.filename().string()},
                       {"bytes", f.body.size() + f.raw_header.size()}, {"describe", description}});
  }
  nlohmann::json j{{"job", job.daemon_job_id}, {"kind", job.kind},     {"case", job.case_id},
                   {"state", job.state},       {"latency_s", job.latency_s}, {"outputs", outputs}};
  try {
    j["status"] = nlohmann::json::parse(job.final_status_json);
  } catch (const std::exception&) {
    j["status"] = job.final_status_json;
  }
  std::ofstream(dir / "job.json") << j.dump(2) << "\n";
}

}  // namespace brainshift::server
