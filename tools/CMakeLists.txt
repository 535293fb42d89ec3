# Separate programs: benchmark helpers and sequence generators. Each folder
# with a main.cpp becomes build/<folder-name>.
file(GLOB tool_mains CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*/main.cpp")
foreach(main IN LISTS tool_mains)
  get_filename_component(dir "${main}" DIRECTORY)
  get_filename_component(name "${dir}" NAME)
  file(GLOB tool_sources CONFIGURE_DEPENDS "${dir}/*.cpp")
  add_executable(semfuse-${name} ${tool_sources})
  target_link_libraries(semfuse-${name} PRIVATE semfuse_host semfuse_reference)
endforeach()
