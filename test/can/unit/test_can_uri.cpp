// parse_can_uri / open_can_port: every wrong part gets an error that names it.
#include <catch2/catch.hpp>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/socketcan_port.hpp"
#include "cahsor/bridge/can/udp_can_port.hpp"

using namespace cahsor::bridge;

TEST_CASE("good uris", "[uri]") {
  const CanUri s = parse_can_uri("socketcan:can0");
  CHECK(s.kind == CanUri::Kind::kSocketCan);
  CHECK(s.socketcan.interface == "can0");
  const CanUri u = parse_can_uri("udp:20001:127.0.0.1:20000");
  CHECK(u.kind == CanUri::Kind::kUdp);
  CHECK(u.udp.local_port == 20001);
  CHECK(u.udp.peer_host == "127.0.0.1");
  CHECK(u.udp.peer_port == 20000);
  CHECK(parse_can_uri("udp:0:localhost:1").udp.local_port == 0);
  CHECK(parse_can_uri("udp:65535:10.1.2.3:65535").udp.peer_host == "10.1.2.3");
}

TEST_CASE("bad uris name the wrong part", "[uri]") {
  struct C {
    const char* uri;
    const char* msg;
  };
  const C cases[] = {
      {"can0",
       "can uri 'can0': no scheme (expected socketcan:IFACE or "
       "udp:LOCAL_PORT:PEER_HOST:PEER_PORT)"},
      {"tcp:1:2",
       "can uri 'tcp:1:2': scheme 'tcp' is unknown (expected socketcan:IFACE or "
       "udp:LOCAL_PORT:PEER_HOST:PEER_PORT)"},
      {"socketcan:", "can uri 'socketcan:': IFACE is empty"},
      {"socketcan:averyveryverylongname",
       "can uri 'socketcan:averyveryverylongname': IFACE 'averyveryverylongname' is longer than "
       "15 chars"},
      {"socketcan:can 0", "can uri 'socketcan:can 0': IFACE 'can 0' contains an invalid character"},
      {"udp:1:127.0.0.1",
       "can uri 'udp:1:127.0.0.1': udp needs exactly "
       "LOCAL_PORT:PEER_HOST:PEER_PORT"},
      {"udp:1:127.0.0.1:2:3",
       "can uri 'udp:1:127.0.0.1:2:3': udp needs exactly "
       "LOCAL_PORT:PEER_HOST:PEER_PORT"},
      {"udp:70000:127.0.0.1:1",
       "can uri 'udp:70000:127.0.0.1:1': LOCAL_PORT '70000' is not a port number (0..65535)"},
      {"udp:x:127.0.0.1:1",
       "can uri 'udp:x:127.0.0.1:1': LOCAL_PORT 'x' is not a port number (0..65535)"},
      {"udp::127.0.0.1:1",
       "can uri 'udp::127.0.0.1:1': LOCAL_PORT '' is not a port number (0..65535)"},
      {"udp:-1:127.0.0.1:1",
       "can uri 'udp:-1:127.0.0.1:1': LOCAL_PORT '-1' is not a port number (0..65535)"},
      {"udp:1:127.0.0.1:0",
       "can uri 'udp:1:127.0.0.1:0': PEER_PORT '0' is not a port number (1..65535)"},
      {"udp:1:127.0.0.1:2x",
       "can uri 'udp:1:127.0.0.1:2x': PEER_PORT '2x' is not a port number (1..65535)"},
      {"udp:1:hunter.local:2",
       "can uri 'udp:1:hunter.local:2': PEER_HOST 'hunter.local' is not a dotted IPv4 address "
       "or localhost"},
      {"udp:1:256.0.0.1:2",
       "can uri 'udp:1:256.0.0.1:2': PEER_HOST '256.0.0.1' is not a dotted IPv4 address or "
       "localhost"},
  };
  for (const C& c : cases) {
    INFO(c.uri);
    try {
      parse_can_uri(c.uri);
      FAIL("accepted");
    } catch (const CanPortError& e) {
      CHECK(std::string(e.what()) == c.msg);
    }
  }
}

TEST_CASE("udp refuses non-loopback addresses unless asked", "[uri]") {
  CHECK_THROWS_WITH(open_can_port("udp:0:10.0.0.1:20000"),
                    "can uri 'udp:0:10.0.0.1:20000': PEER_HOST '10.0.0.1' is not loopback (set "
                    "udp_allow_remote for a remote bridge)");
  CanPortOptions o;
  o.udp_bind_host = "0.0.0.0";
  CHECK_THROWS_WITH(open_can_port("udp:0:127.0.0.1:20000", o),
                    "can uri 'udp:0:127.0.0.1:20000': bind host '0.0.0.0' is not loopback (set "
                    "udp_allow_remote to bind elsewhere)");
  o.udp_bind_host = "nonsense";
  CHECK_THROWS_WITH(open_can_port("udp:0:127.0.0.1:20000", o),
                    "can uri 'udp:0:127.0.0.1:20000': bind host 'nonsense' is not a dotted IPv4 "
                    "address");
}

TEST_CASE("udp reports a port already in use, naming LOCAL_PORT", "[uri]") {
  auto a = open_can_port("udp:0:127.0.0.1:9");
  const auto* udp = dynamic_cast<UdpCanPort*>(a.get());
  REQUIRE(udp != nullptr);
  const std::string p = std::to_string(udp->local_port());
  const std::string uri = "udp:" + p + ":127.0.0.1:9";
  CHECK_THROWS_WITH(open_can_port(uri), "can uri '" + uri + "': bind 127.0.0.1:" + p +
                                            " (LOCAL_PORT): Address already in use");
}

TEST_CASE("socketcan open failures say which call failed", "[uri]") {
  // Here (no AF_CAN) the socket call fails; on a CAN-capable kernel the missing interface does.
  const char* uri = "socketcan:nocan9";
  const std::string expect =
      socketcan_available()
          ? "can uri 'socketcan:nocan9': interface 'nocan9' (SIOCGIFINDEX): No such device"
          : "can uri 'socketcan:nocan9': socket(PF_CAN, SOCK_RAW, CAN_RAW): Address family not "
            "supported by protocol";
  CHECK_THROWS_WITH(open_can_port(uri), expect);
}
