# Unit tests of the image-processing layer (Catch2 2.13, one executable, discovered by ctest).
add_executable(imaging_tests
  centreline_refinement_test.cc
  doppler_mask_centring_test.cc
  doppler_vessels_test.cc
  image_io_test.cc
  mask_components_test.cc
  mra_vessels_test.cc
  point_decimation_test.cc
  probe_footprint_test.cc
  smoothing_spline_test.cc
  sweep_edge_test.cc
  synthetic_vessels.cc
  vessel_skeleton_test.cc
)
target_link_libraries(imaging_tests PRIVATE brainshift_imaging Catch2::Catch2WithMain)
target_compile_definitions(imaging_tests PRIVATE BRAINSHIFT_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
catch_discover_tests(imaging_tests EXTRA_ARGS -w NoTests)

# Timings of skeleton, MRA, Doppler and footprint extraction (prints figures, no pass/fail).
add_executable(imaging_bench imaging_bench.cc synthetic_vessels.cc)
target_link_libraries(imaging_bench PRIVATE brainshift_imaging)
