# Unit tests of the freehand reconstruction (Catch2 2.13, discovered by ctest).
add_executable(reconstruction_tests frame_intensity_test.cc plus_sequence_test.cc pose_history_test.cc
               volume_reconstruction_test.cc)
target_link_libraries(reconstruction_tests PRIVATE brainshift_reconstruction ZLIB::ZLIB Catch2::Catch2WithMain)
catch_discover_tests(reconstruction_tests TEST_PREFIX "reconstruction/" EXTRA_ARGS -w NoTests)

# Benchmark (prints figures, no pass/fail): issue 16's 600 frames of 256 x 256.
add_executable(reconstruction_bench reconstruction_bench.cc)
target_link_libraries(reconstruction_bench PRIVATE brainshift_reconstruction)
