# Tests of the brainshift commands as a user runs them (the binary in a child process).
add_executable(brainshift_cli_tests register_bad_input_test.cc ${PROJECT_SOURCE_DIR}/tests/support/child_process.cc)
target_include_directories(brainshift_cli_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_cli_tests PRIVATE brainshift_imaging Catch2::Catch2WithMain)
target_compile_definitions(brainshift_cli_tests PRIVATE BRAINSHIFT_BINARY="$<TARGET_FILE:brainshift>")
add_dependencies(brainshift_cli_tests brainshift)
catch_discover_tests(brainshift_cli_tests TEST_PREFIX "cli/")
