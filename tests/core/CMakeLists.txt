# Unit tests of the engine (Catch2 2.13, one executable, discovered by ctest).
add_executable(core_tests
  barycentric_mapping_test.cc
  compliance_test.cc
  constraint_detection_test.cc
  contact_force_bound_test.cc
  corotational_fem_test.cc
  parameters_test.cc
  pn_triangle_surface_test.cc
  projected_gauss_seidel_test.cc
  active_set_solver_test.cc
  registration_engine_test.cc
  rigid_icp_test.cc
  spatial_search_test.cc
  tet_mesh_test.cc
)
target_link_libraries(core_tests PRIVATE brainshift_core Catch2::Catch2WithMain)
target_compile_definitions(core_tests PRIVATE BRAINSHIFT_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/brainshift.yaml")
# -w NoTests (in every catch_discover_tests here): a ctest entry whose name matches no
# test fails instead of passing silently, as 13 names with ';' did (CMake split them).
catch_discover_tests(core_tests EXTRA_ARGS -w NoTests)
