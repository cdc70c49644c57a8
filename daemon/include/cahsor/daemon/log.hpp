#pragma once
// Log lines to stderr (journald adds time and unit). One line per call; never from a hot loop.

namespace cahsor::daemon {

void log_info(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void log_warn(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void log_error(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace cahsor::daemon
