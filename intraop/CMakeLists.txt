# Intraoperative outputs (§6.3, §7.2): displacement field and image update from the
# deformed mesh, landmark metrics, 3D Slicer markups. Eigen only, no ITK (DESIGN.md §3).
add_library(brainshift_intraop STATIC
  image_update.cc
  landmark_metrics.cc
  markups_io.cc
  parallel_for.cc
  tet_rasterizer.cc
  volume_allocation.cc
  voxel_grid.cc
)
target_include_directories(brainshift_intraop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_intraop PUBLIC brainshift_core PRIVATE Threads::Threads nlohmann_json::nlohmann_json)
