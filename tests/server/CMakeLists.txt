# Tests of server/ (Catch2 2.13) with the FakePipeline test double.
add_library(brainshift_server_test_support STATIC fake_pipeline.cc test_support.cc
  ${PROJECT_SOURCE_DIR}/tests/support/child_process.cc ${PROJECT_SOURCE_DIR}/tests/support/openigtlink_examples.cc)
target_link_libraries(brainshift_server_test_support PUBLIC brainshift_server Catch2::Catch2
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(brainshift_server_tests
  case_id_test.cc
  case_store_test.cc
  job_queue_test.cc
  daemon_test.cc
  fault_test.cc
  outbound_test.cc
  process_test.cc
  send_gate_test.cc
  session_replay_test.cc
  stream_test.cc
)
target_link_libraries(brainshift_server_tests PRIVATE brainshift_server_test_support Catch2::Catch2WithMain nlohmann_json::nlohmann_json)

# `brainshift serve` / `replay` with the FakePipeline, in a process of its own (signal and
# crash tests, the benchmark). The cli/ sources are compiled in directly.
add_executable(brainshift_fake
  fake_brainshift_main.cc
  ${PROJECT_SOURCE_DIR}/cli/serve_command.cc
  ${PROJECT_SOURCE_DIR}/cli/replay_command.cc
  ${PROJECT_SOURCE_DIR}/cli/command_line.cc
)
target_compile_definitions(brainshift_fake PRIVATE BRAINSHIFT_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/brainshift.yaml")
target_link_libraries(brainshift_fake PRIVATE brainshift_server_test_support spdlog::spdlog nlohmann_json::nlohmann_json)

target_compile_definitions(brainshift_server_tests PRIVATE BRAINSHIFT_FAKE_BINARY="$<TARGET_FILE:brainshift_fake>")
add_dependencies(brainshift_server_tests brainshift_fake)
catch_discover_tests(brainshift_server_tests TEST_PREFIX "server/" EXTRA_ARGS -w NoTests)

# Interop with Debian's openigtlink-examples (one ctest; builds the examples itself, exits 77
# = skipped only if package openigtlink-examples is not installed).
add_executable(brainshift_server_interop_test interop_test.cc)
target_link_libraries(brainshift_server_interop_test PRIVATE brainshift_server_test_support nlohmann_json::nlohmann_json)
target_compile_definitions(brainshift_server_interop_test PRIVATE
  BRAINSHIFT_IGTL_EXAMPLES_DIR="/usr/share/doc/openigtlink-examples/examples"
  BRAINSHIFT_INTEROP_BUILD_DIR="${PROJECT_BINARY_DIR}/tests/igtl_examples"
  BRAINSHIFT_CMAKE_COMMAND="${CMAKE_COMMAND}")
add_test(NAME server/interop_openigtlink_examples COMMAND brainshift_server_interop_test)
set_tests_properties(server/interop_openigtlink_examples PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                     RESOURCE_LOCK igtl_examples)

# The daemon benchmark with the FakePipeline (prints figures; not a test).
add_executable(brainshift_daemon_bench daemon_bench_main.cc ${PROJECT_SOURCE_DIR}/cli/heap_policy.cc)
target_link_libraries(brainshift_daemon_bench PRIVATE brainshift_server_test_support spdlog::spdlog)
