# systemd units: cahsord.service (configured with the install paths) and the can0 bring-up.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/cahsord.service.in ${CMAKE_CURRENT_BINARY_DIR}/cahsord.service
               @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cahsord.service ${CMAKE_CURRENT_SOURCE_DIR}/cahsor-can0.service
              ${CMAKE_CURRENT_SOURCE_DIR}/cahsor-lcm-route.service
        DESTINATION lib/systemd/system)
