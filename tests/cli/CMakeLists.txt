# Tests of the brainshift commands as a user runs them (the binary in a child process).
add_library(brainshift_cli_test_fixture STATIC cli_fixture.cc ${PROJECT_SOURCE_DIR}/tests/support/child_process.cc)
target_include_directories(brainshift_cli_test_fixture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_cli_test_fixture PUBLIC Catch2::Catch2)
target_compile_definitions(brainshift_cli_test_fixture PRIVATE BRAINSHIFT_BINARY="$<TARGET_FILE:brainshift>")
add_dependencies(brainshift_cli_test_fixture brainshift)

add_executable(brainshift_cli_tests reconstruct_test.cc register_bad_input_test.cc register_phantom_test.cc
               replay_product_test.cc robustness_sweep_test.cc localization_sweep_test.cc validate_suite_test.cc)
target_link_libraries(brainshift_cli_tests PRIVATE brainshift_cli_test_fixture brainshift_imaging
  nlohmann_json::nlohmann_json Catch2::Catch2WithMain)
catch_discover_tests(brainshift_cli_tests TEST_PREFIX "cli/" EXTRA_ARGS -w NoTests)

# Runs `brainshift serve` itself, so it needs the binary's path (as the fixture does).
add_executable(brainshift_cli_status_test status_command_test.cc)
target_link_libraries(brainshift_cli_status_test PRIVATE brainshift_cli_test_fixture Catch2::Catch2WithMain)
target_compile_definitions(brainshift_cli_status_test PRIVATE BRAINSHIFT_BINARY="$<TARGET_FILE:brainshift>")
catch_discover_tests(brainshift_cli_status_test TEST_PREFIX "cli/" EXTRA_ARGS -w NoTests)

# The heap policy of the brainshift process, compiled in (cli/ is the executable's folder).
add_executable(brainshift_cli_heap_test heap_policy_test.cc ${PROJECT_SOURCE_DIR}/cli/heap_policy.cc)
target_include_directories(brainshift_cli_heap_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_cli_heap_test PRIVATE Catch2::Catch2WithMain)
catch_discover_tests(brainshift_cli_heap_test TEST_PREFIX "cli/" EXTRA_ARGS -w NoTests)
