# hunter-can: encode/decode Hunter SE frames, dump/send over either CAN backend (see main.cpp).
add_executable(hunter-can main.cpp)
target_link_libraries(hunter-can PRIVATE cahsor_bridge_can)
cahsor_target_warnings(hunter-can)
install(TARGETS hunter-can RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
