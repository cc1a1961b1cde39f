add_subdirectory(core)
if(BRAINSHIFT_WITH_PROTOCOL)
  add_subdirectory(protocol)
endif()
