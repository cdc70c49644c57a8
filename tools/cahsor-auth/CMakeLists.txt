add_executable(cahsor-auth main.cpp)
target_link_libraries(cahsor-auth PRIVATE cahsor_bridge_auth cahsor_daemon_lcmtypes)
cahsor_target_warnings(cahsor-auth)
install(TARGETS cahsor-auth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CAHSOR_TESTS)
  # keygen as a user runs it: a key file the daemon's loader accepts, never overwritten.
  add_test(NAME cahsor_auth_keygen
    COMMAND sh -c "f=$(mktemp -u) && $<TARGET_FILE:cahsor-auth> keygen $f && \
test \"$(stat -c %a $f)\" = 600 && ! $<TARGET_FILE:cahsor-auth> keygen $f 2>/dev/null && rm -f $f")
  set_tests_properties(cahsor_auth_keygen PROPERTIES LABELS unit)
endif()
