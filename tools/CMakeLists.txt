# Command-line tools, the simulator and the lcm-spy jar. Each tool lives in its own folder with
# its own CMakeLists.txt; a folder without one (python, scripts) is not built.
file(GLOB _tool_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_d IN LISTS _tool_dirs)
  if(IS_DIRECTORY ${_d} AND EXISTS ${_d}/CMakeLists.txt)
    get_filename_component(_name ${_d} NAME)
    if(_name STREQUAL "sim" AND NOT CAHSOR_SIM)
      continue()
    endif()
    add_subdirectory(${_d})
  endif()
endforeach()

install(PROGRAMS ${CMAKE_CURRENT_SOURCE_DIR}/lcm-spy DESTINATION ${CMAKE_INSTALL_BINDIR}
        OPTIONAL)
