#pragma once
// Catch2 v2 has no skip. A test that cannot run here (e.g. SocketCAN on a kernel without AF_CAN)
// prints this marker and returns; CTest's SKIP_REGULAR_EXPRESSION turns it into "Skipped", never
// "Passed". Set CAHSOR_REQUIRE_<WHAT>=1 to make the same situation a failure instead.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <iostream>
#include <string>

#define CAHSOR_SKIP(require_env, reason)                             \
  do {                                                               \
    const char* _req = std::getenv(require_env);                     \
    if (_req != nullptr && std::string(_req) == "1") {               \
      FAIL(std::string(reason) + " (and " require_env "=1 is set)"); \
    }                                                                \
    std::cout << "CAHSOR-SKIPPED: " << (reason) << std::endl;        \
    return;                                                          \
  } while (0)
