# Preop model building (§5.1): model domain, CGAL meshing, collision surface, boundary
# conditions, model bundle. No ITK in these files (image I/O is in imaging/).
add_library(brainshift_preop STATIC
  label_mesher.cc
  model_domain.cc
)
target_include_directories(brainshift_preop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(brainshift_preop PUBLIC brainshift_core PRIVATE CGAL::CGAL CGAL::CGAL_ImageIO)
