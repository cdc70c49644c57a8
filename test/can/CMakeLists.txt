# CAN tests. Every binary here opens loopback UDP sockets, so each runs (for discovery and for
# every test) inside tools/netns-run: a private network namespace with only lo.
#   test_can_unit      pure codec/parser/frame/uri tests
#   test_can_contract  the CanPort contract against every backend, plus UDP specifics
#   test_can_threads   concurrent receive/send/read on one port (also built and run under TSan:
#                      label tsan)
set(_netns ${CMAKE_SOURCE_DIR}/tools/netns-run)

# Prefix "can:" so `ctest -R "^can:"` selects this area.
cahsor_catch_test(test_can_unit ${CMAKE_CURRENT_SOURCE_DIR}/unit
  LIBS cahsor_bridge_can LABELS unit PREFIX "can:" NETNS)
cahsor_catch_test(test_can_contract ${CMAKE_CURRENT_SOURCE_DIR}/contract
  LIBS cahsor_bridge_can LABELS contract PREFIX "can:" NETNS)
cahsor_catch_test(test_can_threads ${CMAKE_CURRENT_SOURCE_DIR}/threads
  LIBS cahsor_bridge_can LABELS tsan PREFIX "can:" NETNS)

# The hunter-can tool, run as a user would.
if(TARGET hunter-can)
  set(_hc $<TARGET_FILE:hunter-can>)
  function(hunter_can_encode_test name expect)
    add_test(NAME "can:hunter-can ${name}" COMMAND ${_hc} ${ARGN})
    set_tests_properties("can:hunter-can ${name}" PROPERTIES LABELS integration
      PASS_REGULAR_EXPRESSION "(^|\n)${expect}\n")
  endfunction()
  hunter_can_encode_test("encode motion 1.2 0.3" "111#04B000000000012C"
    encode motion --speed 1.2 --steer 0.3)
  hunter_can_encode_test("encode motion reverse" "111#FE0C00000000FF06"
    encode motion --speed -0.5 --steer -0.25)
  hunter_can_encode_test("encode motion rounds 0.251" "111#00000000000000FB"
    encode motion --speed 0 --steer 0.251)
  hunter_can_encode_test("encode motion clamps" "111#12C000000000FE70"
    encode motion --speed 9 --steer -1)
  hunter_can_encode_test("encode mode" "421#0100000000000000" encode mode)
  hunter_can_encode_test("encode mode standby" "421#0000000000000000" encode mode standby)
  hunter_can_encode_test("encode fault-clear" "441#0000000000000000" encode fault-clear)
  hunter_can_encode_test("encode fault-clear code" "441#0600000000000000"
    encode fault-clear --code 0x06)
  hunter_can_encode_test("encode light on" "121#0101000000000007"
    encode light --front on --count 7)
  hunter_can_encode_test("encode light release" "121#0000000000000000" encode light --release)
  hunter_can_encode_test("encode version-request" "4A1#01" encode version-request)

  add_test(NAME "can:hunter-can bad arguments exit 2" COMMAND ${_hc} encode motion --speed x)
  set_tests_properties("can:hunter-can bad arguments exit 2" PROPERTIES LABELS integration
    WILL_FAIL TRUE)

  add_test(NAME "can:hunter-can decode mixed good and bad lines"
    COMMAND sh -c "\"$1\" decode < \"$2\" | diff -u \"$3\" -" sh ${_hc}
      ${CMAKE_CURRENT_SOURCE_DIR}/tool/decode_mixed.candump
      ${CMAKE_CURRENT_SOURCE_DIR}/tool/decode_mixed.expected.jsonl)
  set_tests_properties("can:hunter-can decode mixed good and bad lines" PROPERTIES
    LABELS integration)

  add_test(NAME "can:hunter-can send to dump over udp"
    COMMAND ${_netns} ${CMAKE_CURRENT_SOURCE_DIR}/tool/send_dump.sh ${_hc}
      ${CMAKE_CURRENT_BINARY_DIR}/send_dump)
  set_tests_properties("can:hunter-can send to dump over udp" PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "send -> dump ok")
endif()
