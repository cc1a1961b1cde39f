# The intraoperative engine: Eigen only, no ITK in these files (DESIGN.md section 3).
add_library(brainshift_core STATIC
  barycentric_mapping.cc
  collision_models.cc
  compliance.cc
  constraint_detection.cc
  contact_force_bound.cc
  constraints.cc
  dense_cholesky.cc
  corotational_fem.cc
  geometry.cc
  mesh_quality.cc
  parameters.cc
  point_decimation.cc
  pn_triangle_surface.cc
  procedural_mesh.cc
  projected_gauss_seidel.cc
  active_set_solver.cc
  registration_engine.cc
  rigid_icp.cc
  smoothing_spline.cc
  sparse_cholesky.cc
  spatial_search.cc
  synthetic_scene.cc
  tet_mesh.cc
  version.cc
)
target_include_directories(brainshift_core PUBLIC ${PROJECT_SOURCE_DIR})
set_source_files_properties(version.cc PROPERTIES COMPILE_DEFINITIONS BRAINSHIFT_VERSION="${PROJECT_VERSION}")
target_link_libraries(brainshift_core PUBLIC Eigen3::Eigen PRIVATE SuiteSparse::CHOLMOD LAPACK::LAPACK yaml-cpp)
