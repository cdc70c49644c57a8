#include "cahsor/dataset/strip.hpp"

#include <algorithm>
#include <fstream>
#include <stdexcept>

namespace cahsor::dataset {

StripResult strip_channels(const std::string& in, const std::string& out,
                           const std::vector<std::string>& drop) {
  LogFile log(in);
  std::ofstream f(out, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error(out + ": cannot write");
  StripResult r;
  LogParser& p = log.parser();
  LogEvent ev;
  while (p.next(ev)) {
    if (std::find(drop.begin(), drop.end(), ev.channel) != drop.end()) {
      ++r.dropped;
      continue;
    }
    const std::size_t len = kLcmEventHeader + ev.channel.size() + ev.data.size();
    f.write(reinterpret_cast<const char*>(p.bytes().data() + ev.offset),
            static_cast<std::streamsize>(len));
    ++r.kept;
  }
  r.errors = p.errors();
  f.close();
  if (!f) throw std::runtime_error(out + ": cannot write");
  return r;
}

}  // namespace cahsor::dataset
