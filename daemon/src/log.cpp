#include "cahsor/daemon/log.hpp"

#include <cstdarg>
#include <cstdio>

namespace cahsor::daemon {
namespace {
// format(printf, 2, 0): fmt is checked at the callers (log.hpp), as clang's -Wformat-nonliteral
// wants for a va_list forwarder.
__attribute__((format(printf, 2, 0))) void vlog(const char* level, const char* fmt, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  // sd-daemon(3) priority prefixes: journald files the line at that level.
  std::fprintf(stderr, "%scahsord: %s\n", level, buf);
}
}  // namespace

void log_info(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog("<6>", fmt, ap);
  va_end(ap);
}
void log_warn(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog("<4>", fmt, ap);
  va_end(ap);
}
void log_error(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vlog("<3>", fmt, ap);
  va_end(ap);
}

}  // namespace cahsor::daemon
