#include "cahsor/daemon/thread_runner.hpp"

#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

using namespace std::chrono_literals;

void SteadyPacer::sleep_until(MonoTime t) {
  const std::int64_t ns = to_ns(t);
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void SteadyPacer::sleep_for(Duration d) {
  sleep_until(SteadyClock::instance().now() + d);
}

SteadyPacer& SteadyPacer::instance() {
  static SteadyPacer p;
  return p;
}

StallHook StallHook::from_environment() {
  StallHook h;
#ifdef CAHSOR_TEST_HOOKS
  if (const char* v = std::getenv("CAHSOR_TEST_STALL")) {
    const std::string s(v);
    const auto colon = s.find(':');
    if (colon != std::string::npos) {
      h.thread = s.substr(0, colon);
      if (s.compare(colon + 1, 1, "@") == 0)
        h.when_exists = s.substr(colon + 2);
      else
        h.after = std::chrono::milliseconds{std::strtoll(s.c_str() + colon + 1, nullptr, 10)};
    }
  }
#endif
  return h;
}

ThreadRunner::ThreadRunner(const Clock& clock, Pacer& pacer, MonoTime start, StallHook stall)
    : clock_(clock), pacer_(pacer), start_(start), stall_(std::move(stall)) {}

ThreadRunner::~ThreadRunner() {
  request_stop();
  join();
}

bool ThreadRunner::stall([[maybe_unused]] const char* name, [[maybe_unused]] MonoTime now) {
#ifdef CAHSOR_TEST_HOOKS
  if (stall_.thread != name) return false;
  const bool due = stall_.when_exists.empty() ? now - start_ >= stall_.after
                                              : ::access(stall_.when_exists.c_str(), F_OK) == 0;
  if (!due) return false;
  log_warn("test fault hook: thread '%s' stalls now (CAHSOR_TEST_STALL) t_ns=%lld", name,
           static_cast<long long>(to_ns(now)));
  while (running())
    pacer_.sleep_until(clock_.now() + 50ms);
  return true;
#else
  return false;
#endif
}

void ThreadRunner::spawn(const std::string& name, std::size_t stack, std::function<void()> body) {
  auto arg = std::make_unique<Thread>(Thread{name, std::move(body)});
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, stack);
  pthread_t t;
  const int rc = pthread_create(
      &t, &attr,
      [](void* p) -> void* {
        auto* a = static_cast<Thread*>(p);
        pthread_setname_np(pthread_self(), a->name.substr(0, 15).c_str());
        a->body();
        return nullptr;
      },
      arg.get());
  pthread_attr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("pthread_create(" + name + "): " + std::strerror(rc));
  threads_.push_back(t);
  args_.push_back(std::move(arg));
}

void ThreadRunner::join() {
  for (pthread_t t : threads_)
    pthread_join(t, nullptr);
  threads_.clear();
}

}  // namespace cahsor::daemon
