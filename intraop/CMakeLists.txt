# The intraoperative pipeline (§5.2, §6, §7.2): US extraction (through imaging/), craniotomy,
# registration (biomechanical or rigid), displacement field and image update from the
# deformed mesh, outputs and provenance, landmark metrics, 3D Slicer markups. Eigen only:
# ITK stays behind imaging/'s plain interfaces (DESIGN.md §3).
add_library(brainshift_intraop STATIC
  craniotomy.cc
  ground_truth.cc
  image_update.cc
  intraop_outputs.cc
  intraop_registration.cc
  landmark_metrics.cc
  markups_io.cc
  parallel_for.cc
  provenance.cc
  tet_rasterizer.cc
  us_extraction.cc
  volume_allocation.cc
  voxel_grid.cc
)
target_include_directories(brainshift_intraop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_intraop PUBLIC brainshift_core brainshift_imaging brainshift_preop PRIVATE Threads::Threads nlohmann_json::nlohmann_json)
