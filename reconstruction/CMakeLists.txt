# Freehand tracked 2D ultrasound to volumes (issue 16). Its own folder: it is neither the
# intraop engine (core/: meshes, FEM, constraints) nor ITK image processing (imaging/):
# plain geometry and voxel arrays (Eigen), and the PLUS file formats (zlib).
find_package(ZLIB REQUIRED)
add_library(brainshift_reconstruction STATIC
  frame_intensity.cc
  plus_sequence.cc
  pose_history.cc
  volume_reconstruction.cc
)
target_include_directories(brainshift_reconstruction PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_reconstruction PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
