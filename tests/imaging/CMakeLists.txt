# Unit tests of the image-processing layer (Catch2 2.13, one executable, discovered by ctest).
add_executable(imaging_tests
  image_io_test.cc
)
target_link_libraries(imaging_tests PRIVATE brainshift_imaging Catch2::Catch2WithMain)
target_compile_definitions(imaging_tests PRIVATE BRAINSHIFT_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
catch_discover_tests(imaging_tests)
