# The phantom generator (GitHub issue 4; paper §7.2; DESIGN.md section 6). Plain C++ and
# Eigen on core/volume.h volumes; no ITK in this target (file I/O goes through brainshift_imaging,
# the 2D sweep's PLUS sequence files through brainshift_reconstruction).
add_library(brainshift_phantom STATIC
  anatomy.cc
  colin27_anatomy.cc
  ellipsoid_anatomy.cc
  analytic_truth.cc
  freehand_sweep.cc
  ground_truth_simulation.cc
  landmarks.cc
  mra_rendering.cc
  phantom_case.cc
  skeleton_noise.cc
  tube_painter.cc
  ultrasound_rendering.cc
  ultrasound_simulation.cc
  tumor.cc
  vascular_tree.cc
  voxel_tet_mesh.cc
)
target_include_directories(brainshift_phantom PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_phantom PUBLIC brainshift_core brainshift_imaging brainshift_reconstruction PRIVATE nlohmann_json::nlohmann_json)
