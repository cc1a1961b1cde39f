# Tests of protocol/ (Catch2 2.13). Unit tests are discovered test by test; the interop test
# with the openigtlink-examples reference programs is one ctest that builds the examples
# itself and returns 77 (skipped) only if the examples are not installed.

add_executable(brainshift_protocol_tests
  header_test.cc
  crc64_test.cc
  frame_reader_test.cc
  image_codec_test.cc
  transform_codec_test.cc
  polydata_codec_test.cc
  string_status_query_test.cc
  command_codec_test.cc
  library_compat_test.cc
  recording_test.cc
  recording_tool_test.cc
  tcp_socket_test.cc
)
target_link_libraries(brainshift_protocol_tests PRIVATE brainshift_protocol Catch2::Catch2WithMain)
target_compile_definitions(brainshift_protocol_tests PRIVATE
  BRAINSHIFT_RECORDING_TOOL="$<TARGET_FILE:brainshift_recording>")
add_dependencies(brainshift_protocol_tests brainshift_recording)
catch_discover_tests(brainshift_protocol_tests TEST_PREFIX "protocol/" EXTRA_ARGS -w NoTests)

add_executable(brainshift_protocol_interop_test interop_test.cc
  ${PROJECT_SOURCE_DIR}/tests/support/child_process.cc ${PROJECT_SOURCE_DIR}/tests/support/openigtlink_examples.cc)
target_link_libraries(brainshift_protocol_interop_test PRIVATE brainshift_protocol Catch2::Catch2)
target_compile_definitions(brainshift_protocol_interop_test PRIVATE
  BRAINSHIFT_IGTL_EXAMPLES_DIR="/usr/share/doc/openigtlink-examples/examples"
  BRAINSHIFT_INTEROP_BUILD_DIR="${PROJECT_BINARY_DIR}/tests/igtl_examples"
  BRAINSHIFT_CMAKE_COMMAND="${CMAKE_COMMAND}")
add_test(NAME protocol/interop_openigtlink_examples COMMAND brainshift_protocol_interop_test)
set_tests_properties(protocol/interop_openigtlink_examples PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                     RESOURCE_LOCK igtl_examples)
