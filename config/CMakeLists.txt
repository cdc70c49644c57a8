# The profiles go to etc/cahsord, the shipped weight file to share/cahsord/weights. In the
# repository a profile names the weights relative to itself (../models/weights/...), which a clone
# or a build tree resolves; the installed copy names the installed file instead, rewritten here.
# models/weights/cahsor_e2e_vs.cahw is the experiments' end-to-end baseline (tools/experiments),
# not the product's model: it is not installed.
file(GLOB _configs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.yaml)
set(_weights ${CMAKE_SOURCE_DIR}/models/weights/cahsor_tron.cahw)
set(_weights_dir ${CMAKE_INSTALL_DATADIR}/cahsord/weights)
set(_installed ${CMAKE_CURRENT_BINARY_DIR}/installed)
set(_out)
foreach(_c IN LISTS _configs)
  get_filename_component(_name ${_c} NAME)
  file(READ ${_c} _text)
  string(REPLACE "../models/weights/" "${CMAKE_INSTALL_PREFIX}/${_weights_dir}/" _text "${_text}")
  file(CONFIGURE OUTPUT ${_installed}/${_name} CONTENT "${_text}" @ONLY)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_c})
  list(APPEND _out ${_installed}/${_name})
endforeach()
install(FILES ${_out} DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/cahsord)
install(FILES ${_weights} DESTINATION ${_weights_dir})
