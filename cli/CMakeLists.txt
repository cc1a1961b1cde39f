add_executable(brainshift
  main.cc
  heap_policy.cc
  ablate_command.cc
  bench_engine.cc
  case_scoring.cc
  build_model_command.cc
  command_line.cc
  evaluate_command.cc
  phantom_command.cc
  product_pipeline.cc
  reconstruct_command.cc
  register_command.cc
  replay_command.cc
  serve_command.cc
  session_command.cc
  status_command.cc
  sweep_command.cc
  localization_sweep.cc
  speed_accuracy_sweep.cc
  validate_command.cc
)
target_compile_definitions(brainshift PRIVATE BRAINSHIFT_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/brainshift.yaml"
                           BRAINSHIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(brainshift PRIVATE brainshift_core brainshift_reconstruction brainshift_intraop brainshift_preop brainshift_phantom brainshift_imaging brainshift_server spdlog::spdlog nlohmann_json::nlohmann_json)
