# protocol/: OpenIGTLink framing (header v1 and v2), message codecs, the session-recording
# format, a socket helper, tools, the benchmark and the libFuzzer target.
# Depends on OpenIGTLink only (no ITK, no Eigen), so it also builds with clang.

option(BRAINSHIFT_FUZZ "Build the libFuzzer target (clang only)" OFF)
# The ASan + UBSan build of the tests is configured by fuzz/run_sanitized_tests.sh through
# CMAKE_CXX_FLAGS, so it covers the tests' own code too.

if(BRAINSHIFT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BRAINSHIFT_FUZZ needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Coverage instrumentation for everything in this directory; the fuzzer driver links below.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_library(brainshift_protocol STATIC
  crc64.cc
  header.cc
  frame.cc
  frame_reader.cc
  tcp_socket.cc
  frame_io.cc
  status_query.cc
  image_volume.cc
  library_body.cc
  image_codec.cc
  transform_codec.cc
  polydata_codec.cc
  string_codec.cc
  status_codec.cc
  query_codec.cc
  xml_element.cc
  command_codec.cc
  message.cc
  recording_writer.cc
  recording_reader.cc
)
target_include_directories(brainshift_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_protocol PUBLIC OpenIGTLink::OpenIGTLink)
target_compile_features(brainshift_protocol PUBLIC cxx_std_20)

add_executable(brainshift_recording tools/recording_tool.cc)
target_link_libraries(brainshift_recording PRIVATE brainshift_protocol)

add_executable(brainshift_protocol_bench bench/protocol_bench.cc)
target_link_libraries(brainshift_protocol_bench PRIVATE brainshift_protocol)

add_executable(brainshift_protocol_make_corpus fuzz/make_corpus.cc)
target_link_libraries(brainshift_protocol_make_corpus PRIVATE brainshift_protocol)

if(BRAINSHIFT_FUZZ)
  add_executable(brainshift_protocol_fuzz fuzz/fuzz_protocol.cc)
  target_link_libraries(brainshift_protocol_fuzz PRIVATE brainshift_protocol)
  target_link_options(brainshift_protocol_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endif()
