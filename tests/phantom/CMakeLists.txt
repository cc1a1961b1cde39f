# Unit tests of the phantom generator (Catch2 2.13, one executable, discovered by ctest).
add_executable(phantom_tests
  analytic_truth_test.cc
  anatomy_test.cc
  colin27_anatomy_test.cc
  freehand_sweep_test.cc
  ground_truth_test.cc
  mra_contrast_test.cc
  mra_test.cc
  phantom_case_test.cc
  skeleton_noise_test.cc
  ultrasound_test.cc
  tumor_test.cc
  vascular_tree_test.cc
)
target_link_libraries(phantom_tests PRIVATE brainshift_phantom brainshift_preop nlohmann_json::nlohmann_json Catch2::Catch2WithMain)
catch_discover_tests(phantom_tests EXTRA_ARGS -w NoTests)
