#include "progress.h"

#include <cstdlib>
#include <fmt/core.h>

namespace slc {

double env_seconds(const char* name, double scale, double fallback) {
  const char* text = getenv(name);
  double value = text ? std::atof(text) * scale : fallback;
  return value >= 0 ? value : fallback;
}

ProgressLine::ProgressLine(std::string w)
    : what(std::move(w)), interval(env_seconds("SLC_PROGRESS_INTERVAL_S", 1, 10)) {}

void ProgressLine::update(uint64_t done, uint64_t total, const std::string& unit, double elapsed) {
  if (done == 0 || elapsed - printed < interval) return;
  printed = elapsed;
  fmt::print(stderr, "  {}: {}/{} {}, {:.0f} s, about {:.0f} s left\n", what, done, total, unit, elapsed,
             elapsed / double(done) * double(total - done));
}

}  // namespace slc
