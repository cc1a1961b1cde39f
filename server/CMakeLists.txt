# server/: the daemon of `brainshift serve` (sockets, sessions, job lanes, case store,
# recording and replay). No ITK and no Eigen in these files: the computation is behind
# pipeline.h, implemented elsewhere and handed in by the caller; only the reconstruction of
# streamed 2D frames (reconstruction/, plain geometry) runs here, on the register lane.
add_library(brainshift_server STATIC
  atomic_file.cc
  case_id.cc
  case_store.cc
  connection.cc
  daemon.cc
  daemon_bench.cc
  frame_stream.cc
  job_queue.cc
  local_transport.cc
  parameter_entries.cc
  pipeline.cc
  replay.cc
  result_writer.cc
  send_gate.cc
  service.cc
  service_stream.cc
  session_builder.cc
  wire_volumes.cc
)
target_include_directories(brainshift_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_server
  PUBLIC brainshift_protocol brainshift_core brainshift_reconstruction Threads::Threads
  PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json yaml-cpp)
