// cahsor-fault-matrix: the rows of the fault matrix and the table a set of HIL recordings gives.
// tools/fault-matrix/run drives it (it runs hunter-sim, cahsord and this recorder per row):
//   cahsor-fault-matrix rows [--rows A,B]      one line per row to run: NAME TAB --fault ... TAB
//                                              --set ... TAB hunter-sim driver args TAB
//                                              THREAD:SECONDS to stall after autonomy engaged
//                                              ("-" for none; rows that cannot run are left out)
//   cahsor-fault-matrix record --out FILE      records every CAHSOR_* channel in lcm-logger's
//                                              format until SIGINT/SIGTERM (below: why not
//                                              lcm-logger itself)
//   cahsor-fault-matrix check --out DIR --rows A   exit 3 when A's recording did not measure the
//                                              row (no injection, or not ACTIVE at it)
//   cahsor-fault-matrix report --out DIR [--rows A,B] [--ci]
//                                              reads DIR/NAME/run.lcmlog for each row, prints the
//                                              table, writes DIR/matrix.csv and DIR/matrix.md
// Exit status of report: 1 when a row fails; with --ci, only when a reaction, a reason or the
// recording is wrong (latency is reported, never asserted: the CI machine is shared).

#include <lcm/lcm.h>
#include <lcm/lcm-cpp.hpp>

#include <cctype>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "matrix.hpp"

namespace fm = cahsor::fault_matrix;

namespace {

std::vector<const fm::Row*> select(const std::string& list) {
  std::vector<const fm::Row*> out;
  if (list.empty()) {
    for (const auto& r : fm::rows())
      out.push_back(&r);
    return out;
  }
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const fm::Row* r = fm::find_row(name);
    if (r == nullptr) {
      std::string all;
      for (const auto& x : fm::rows())
        all += " " + x.name;
      throw std::runtime_error("--rows: no row '" + name + "' (rows:" + all + ")");
    }
    out.push_back(r);
  }
  return out;
}

std::string opt_ms(const std::optional<double>& v, const std::optional<double>& from = 0.0) {
  if (!v || !from) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.0f", *v - *from);
  return b;
}

// The UDP counters of the row's network namespace before and after it (run writes udp.txt):
// datagrams refused by a full receive buffer, and receive errors, during the row.
std::string udp_losses(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::vector<std::vector<long long>> values;
  std::vector<std::string> names;
  while (std::getline(f, line)) {
    std::stringstream ss(line.substr(line.find(':') + 1));
    std::vector<std::string> w;
    for (std::string x; ss >> x;)
      w.push_back(x);
    if (!w.empty() && !std::isdigit(static_cast<unsigned char>(w[0][0]))) {
      names = w;
      continue;
    }
    std::vector<long long> v;
    for (const auto& x : w)
      v.push_back(std::stoll(x));
    values.push_back(v);
  }
  if (values.size() != 2 || values[0].size() != names.size() || values[1].size() != names.size())
    return "";
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const long long d = values[1][i] - values[0][i];
    if ((names[i] == "RcvbufErrors" || names[i] == "InErrors") && d > 0)
      out += (out.empty() ? "" : ", ") + names[i] + " +" + std::to_string(d);
  }
  return out.empty() ? "UDP: no receive-buffer overflow in the namespace" : "UDP: " + out;
}

std::string expected(const fm::Row& r) {
  std::string s = fm::to_string(r.reaction);
  if (r.reaction == fm::Reaction::kStop) s += r.state == 6 ? " (FAULT)" : " (CONTROLLED_STOP)";
  if (r.reaction == fm::Reaction::kDegrade) {
    char b[32];
    std::snprintf(b, sizeof b, " (cap %.1f)", r.cap_mps);
    s += b;
  }
  return s;
}

std::string csv_field(std::string s) {
  std::string o = "\"";
  for (char c : s)
    o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

// lcm-logger (LCM 1.3.1) subscribes with LCM's default queue of 30 messages per subscription: a
// burst of more (the daemon's telemetry draining its rings after the machine held it off the
// CPU) is dropped before the logger's main loop sees it, and nothing says so. This recorder is
// lcm-logger with a queue that holds any burst: the same file format, the same receive stamps.
volatile std::sig_atomic_t g_stop = 0;

void on_message(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
  auto* log = static_cast<lcm::LogFile*>(user);
  lcm::LogEvent ev{};
  ev.timestamp = rbuf->recv_utime;
  ev.channel = channel;
  ev.datalen = static_cast<std::int32_t>(rbuf->data_size);
  ev.data = rbuf->data;
  log->writeEvent(&ev);
}

int record(const std::string& path) {
  lcm::LCM lcm("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304");
  lcm::LogFile log(path, "w");
  if (!lcm.good() || !log.good()) throw std::runtime_error("record: LCM or " + path + " not ready");
  lcm_subscription_t* sub = lcm_subscribe(lcm.getUnderlyingLCM(), "CAHSOR_.*", &on_message, &log);
  lcm_subscription_set_queue_capacity(sub, 1 << 20);
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::signal(SIGTERM, [](int) { g_stop = 1; });
  while (g_stop == 0)
    lcm.handleTimeout(50);
  while (lcm.handleTimeout(0) > 0) {
  }
  lcm_unsubscribe(lcm.getUnderlyingLCM(), sub);
  return 0;
}

int report(const std::string& dir, const std::string& list, bool ci) {
  const auto sel = select(list);
  std::vector<fm::Result> res;
  for (const fm::Row* r : sel) {
    res.push_back(fm::analyze(*r, dir + "/" + r->name + "/run.lcmlog"));
    std::ifstream att(dir + "/" + r->name + "/attempts");
    if (!res.back().complete && res.back().recorded) {
      const std::string u = udp_losses(dir + "/" + r->name + "/udp.txt");
      if (!u.empty()) res.back().notes += "; " + u;
    }
    int n = 1;
    if (att >> n && n > 1) {
      auto& notes = res.back().notes;
      notes = "attempt " + std::to_string(n) + " (the earlier ones were not driving at the " +
              "injection)" + (notes.empty() ? "" : "; ") + notes;
    }
  }
  std::ofstream csv(dir + "/matrix.csv"), md(dir + "/matrix.md");
  csv << "row,fault,expected,expected_reason,published_reason,reason_text,inject_to_detect_ms,"
         "detect_to_reaction_ms,detect_to_safe_ms,recovered,complete,completeness,verdict,notes\n";
  md << "| row | fault | expected | reason expected | reason published | inj→det ms | "
        "det→reaction ms | det→safe ms | complete | verdict |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  std::printf("%-18s %-22s %-22s %-18s %-18s %7s %7s %7s %4s %s\n", "row", "fault", "expected",
              "reason expected", "reason published", "inj>det", "det>rea", "det>safe", "cmpl",
              "verdict");
  int failed = 0;
  for (std::size_t i = 0; i < sel.size(); ++i) {
    const fm::Row& row = *sel[i];
    const fm::Result& x = res[i];
    const std::string fault = !row.faults.empty()         ? row.faults[0]
                              : !row.stall_thread.empty() ? "stall:" + row.stall_thread
                                                          : "-";
    const std::string exp_reason = row.reason ? fm::reason_name(row.reason) : "-";
    const std::string pub_reason = x.reason ? fm::reason_name(x.reason) : "-";
    const std::string det = opt_ms(x.detect_ms), rea = opt_ms(x.react_ms, x.detect_ms),
                      safe = opt_ms(x.safe_ms, x.detect_ms);
    const std::string cmpl = x.verdict == "N/A" ? "-" : x.complete ? "yes" : "NO";
    std::printf("%-18s %-22s %-22s %-18s %-18s %7s %7s %7s %4s %s\n", row.name.c_str(),
                fault.c_str(), expected(row).c_str(), exp_reason.c_str(), pub_reason.c_str(),
                det.c_str(), rea.c_str(), safe.c_str(), cmpl.c_str(), x.verdict.c_str());
    if (!x.notes.empty()) std::printf("    %s\n", x.notes.c_str());
    csv << row.name << ',' << csv_field(fault) << ',' << csv_field(expected(row)) << ','
        << exp_reason << ',' << pub_reason << ',' << csv_field(x.reason_text) << ',' << det << ','
        << rea << ',' << safe << ',' << (x.recovered ? 1 : 0) << ',' << cmpl << ','
        << csv_field(x.completeness) << ',' << x.verdict << ',' << csv_field(x.notes) << '\n';
    md << "| " << row.name << " | `" << fault << "` | " << expected(row) << " | " << exp_reason
       << " | " << pub_reason << " | " << det << " | " << rea << " | " << safe << " | " << cmpl
       << " | " << x.verdict << " |\n";
    if (x.verdict == "FAIL" && (!ci || !x.pass)) ++failed;
  }
  md << "\nNotes per row:\n\n";
  for (std::size_t i = 0; i < sel.size(); ++i) {
    md << "- **" << sel[i]->name << "** — expected: " << sel[i]->why << ".";
    if (!res[i].notes.empty()) md << " Seen: " << res[i].notes << ".";
    md << "\n";
  }
  std::printf(
      "\n%d of %zu rows failed%s; inj>det: injection -> first supervisor message with the "
      "reason's flag; det>rea: -> the command in the reaction's state (stop ramp or cap); "
      "det>safe: -> zero at measured standstill (stop) / under the cap (degrade). Tables: "
      "%s/matrix.csv, %s/matrix.md\n",
      failed, sel.size(), ci ? " (--ci: latency not judged)" : "", dir.c_str(), dir.c_str());
  return failed == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2) throw std::runtime_error("usage: cahsor-fault-matrix rows|report [options]");
    const std::string cmd = argv[1];
    std::string list, out;
    bool ci = false;
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      auto val = [&]() -> std::string {
        if (i + 1 >= argc) throw std::runtime_error(a + ": needs a value");
        return argv[++i];
      };
      if (a == "--rows")
        list = val();
      else if (a == "--out")
        out = val();
      else if (a == "--ci")
        ci = true;
      else
        throw std::runtime_error("unknown option '" + a + "'");
    }
    if (cmd == "rows") {
      for (const fm::Row* r : select(list)) {
        if (r->reaction == fm::Reaction::kNotApplicable) continue;
        std::string f, d, sim;
        // Appended piece by piece: `literal + std::string&&` trips GCC 12's -Wrestrict (bug
        // 105651).
        for (const auto& s : r->faults)
          f.append(f.empty() ? "" : " ").append("--fault ").append(s);
        for (const auto& s : r->daemon_sets)
          d.append(d.empty() ? "" : " ").append("--set ").append(s);
        for (const auto& s : r->sim_args)
          sim.append(sim.empty() ? "" : " ").append(s);
        if (sim.empty()) {
          char line[48];
          std::snprintf(line, sizeof line, "--driver line:%.1f", fm::kDriveSpeed);
          sim = line;
        }
        std::printf("%s\t%s\t%s\t%s\t%s", r->name.c_str(), f.empty() ? "-" : f.c_str(),
                    d.empty() ? "-" : d.c_str(), sim.c_str(),
                    r->stall_thread.empty() ? "-" : r->stall_thread.c_str());
        if (!r->stall_thread.empty()) std::printf(":%.1f", fm::kStallAfterEngageS);
        std::printf("\n");
      }
      return 0;
    }
    if (cmd == "record") {
      if (out.empty()) throw std::runtime_error("record: --out FILE is needed");
      return record(out);
    }
    if (cmd == "check") {
      if (out.empty() || list.empty()) throw std::runtime_error("check: --out DIR --rows NAME");
      for (const fm::Row* r : select(list)) {
        const fm::Result x = fm::analyze(*r, out + "/" + r->name + "/run.lcmlog");
        if (r->reaction != fm::Reaction::kNotApplicable &&
            !(x.recorded && x.engaged_at_injection)) {
          std::fprintf(stderr, "cahsor-fault-matrix: %s: %s\n", r->name.c_str(), x.notes.c_str());
          return 3;
        }
      }
      return 0;
    }
    if (cmd == "report") {
      if (out.empty()) throw std::runtime_error("report: --out DIR is needed");
      return report(out, list, ci);
    }
    throw std::runtime_error("unknown command '" + cmd + "' (rows, record, check, report)");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cahsor-fault-matrix: %s\n", e.what());
    return 2;
  }
}
