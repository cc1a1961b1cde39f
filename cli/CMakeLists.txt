add_executable(brainshift
  main.cc
  bench_engine.cc
  build_model_command.cc
  command_line.cc
  evaluate_command.cc
  phantom_command.cc
  register_command.cc
)
target_compile_definitions(brainshift PRIVATE BRAINSHIFT_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/brainshift.yaml")
target_link_libraries(brainshift PRIVATE brainshift_core brainshift_intraop brainshift_preop brainshift_phantom brainshift_imaging spdlog::spdlog nlohmann_json::nlohmann_json)
