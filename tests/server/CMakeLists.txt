# Tests of server/ (Catch2 2.13) with the FakePipeline test double.
add_library(brainshift_server_test_support STATIC fake_pipeline.cc test_support.cc)
target_link_libraries(brainshift_server_test_support PUBLIC brainshift_server Catch2::Catch2
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(brainshift_server_tests
  case_id_test.cc
  case_store_test.cc
  job_queue_test.cc
  daemon_test.cc
  fault_test.cc
)
target_link_libraries(brainshift_server_tests PRIVATE brainshift_server_test_support Catch2::Catch2WithMain nlohmann_json::nlohmann_json)
catch_discover_tests(brainshift_server_tests TEST_PREFIX "server/")
