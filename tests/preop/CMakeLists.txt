# Unit tests of preop model building.
add_executable(preop_tests
  boundary_conditions_test.cc
  label_mesher_test.cc
  mesh_gate_test.cc
  model_builder_test.cc
  model_bundle_test.cc
  tet_flips_test.cc
  tet_splits_test.cc
  sliver_smoothing_test.cc
  ../imaging/synthetic_vessels.cc
)
target_link_libraries(preop_tests PRIVATE brainshift_preop Catch2::Catch2WithMain)
target_compile_definitions(preop_tests PRIVATE BRAINSHIFT_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/brainshift.yaml")
catch_discover_tests(preop_tests EXTRA_ARGS -w NoTests)
