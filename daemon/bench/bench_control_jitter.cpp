// Control-loop timing: the daemon's loop shape (clock_nanosleep TIMER_ABSTIME, PeriodicSchedule
// overrun accounting) at 50 Hz and at 1 kHz, with SCHED_FIFO + mlockall where permitted. Prints
// wake-up lateness percentiles, period percentiles and counted overruns.
//   bench_control_jitter [ticks_50hz] [ticks_1khz] [fifo_priority]
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#include "bench_util.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/schedule.hpp"

using namespace cahsor;
using namespace std::chrono_literals;

namespace {
void sleep_until(MonoTime t) {
  const std::int64_t ns = to_ns(t);
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void run(const char* name, Duration period, int ticks) {
  const Clock& clock = SteadyClock::instance();
  daemon::PeriodicSchedule sched(clock.now() + period, period);
  std::vector<double> late, per;
  late.reserve(static_cast<std::size_t>(ticks));
  MonoTime prev{};
  for (int i = 0; i < ticks; ++i) {
    sleep_until(sched.next());
    const MonoTime wake = clock.now();
    late.push_back(std::chrono::duration<double, std::micro>(wake - sched.next()).count());
    if (prev != MonoTime{})
      per.push_back(std::chrono::duration<double, std::micro>(wake - prev).count());
    prev = wake;
    sched.advance(clock.now());
  }
  char label[96];
  std::snprintf(label, sizeof label, "%s wake-up lateness", name);
  bench::print_row(label, late.size(), bench::percentiles(late), "us");
  std::snprintf(label, sizeof label, "%s period", name);
  bench::print_row(label, per.size(), bench::percentiles(per), "us");
  std::printf("%-44s %llu\n", "  overruns (missed deadlines, skipped)",
              static_cast<unsigned long long>(sched.overruns()));
}
}  // namespace

int main(int argc, char** argv) {
  const int t50 = argc > 1 ? std::atoi(argv[1]) : 1000;
  const int t1k = argc > 2 ? std::atoi(argv[2]) : 10000;
  const int prio = argc > 3 ? std::atoi(argv[3]) : 80;
  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  sched_param sp{};
  sp.sched_priority = prio;
  const int rc = prio > 0 ? pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) : -1;
  std::printf("control-loop timing, %u CPUs, mlockall %s, SCHED_FIFO %d %s\n",
              std::thread::hardware_concurrency(), locked ? "ok" : "refused", prio,
              rc == 0 ? "granted" : (prio > 0 ? std::strerror(rc) : "not asked"));
  run("50 Hz", 20ms, t50);
  run("1 kHz", 1ms, t1k);
  std::printf(
      "note: shared 2-core VM without PREEMPT_RT: no tail-latency claim (the vehicle's figure is "
      "cyclictest on its own PREEMPT_RT kernel, as OSADL's QA Farm measures it).\n");
  return 0;
}
