# Unit tests of the intraop stages (craniotomy, registration, image update, landmark
# metrics, markups) and the image-update benchmark (prints figures, no pass/fail).
add_executable(intraop_tests
  craniotomy_test.cc
  elastix_reference_test.cc
  image_update_test.cc
  intraop_registration_test.cc
  landmark_metrics_test.cc
  markups_io_test.cc
  us_extraction_test.cc
)
target_link_libraries(intraop_tests PRIVATE brainshift_intraop Catch2::Catch2WithMain)
catch_discover_tests(intraop_tests EXTRA_ARGS -w NoTests)

add_executable(image_update_bench image_update_bench.cc)
target_link_libraries(image_update_bench PRIVATE brainshift_intraop)

add_executable(field_spacing_bench field_spacing_bench.cc)
target_link_libraries(field_spacing_bench PRIVATE brainshift_intraop)
