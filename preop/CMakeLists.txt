# Preop model building (§5.1): model domain, CGAL meshing, collision surface, boundary
# conditions, MRA vessels (through imaging/), model bundle and its export. No ITK here.
add_library(brainshift_preop STATIC
  boundary_conditions.cc
  case_manifest.cc
  collision_surface.cc
  label_mesher.cc
  mesh_gate.cc
  tet_flips.cc
  tet_splits.cc
  tet_stars.cc
  sliver_smoothing.cc
  model_builder.cc
  model_bundle.cc
  model_domain.cc
  model_export.cc
  vtk_files.cc
)
target_include_directories(brainshift_preop PUBLIC ${PROJECT_SOURCE_DIR})
# OpenSSL: SHA-256 of bundles and inputs (provenance checksums a user can verify with sha256sum).
find_package(OpenSSL REQUIRED)
target_link_libraries(brainshift_preop PUBLIC brainshift_core brainshift_imaging
                      PRIVATE CGAL::CGAL CGAL::CGAL_ImageIO ${VTK_LIBRARIES} OpenSSL::Crypto nlohmann_json::nlohmann_json)
vtk_module_autoinit(TARGETS brainshift_preop MODULES ${VTK_LIBRARIES})
