#pragma once
// Progress lines of long work, one format for a run's frames and a pass's bands:
//   "  WHAT: DONE/TOTAL UNIT, ELAPSED s, about LEFT s left"
// printed at most every SLC_PROGRESS_INTERVAL_S seconds (default 10).
#include <cstdint>
#include <string>

namespace slc {

// The environment variable NAME times SCALE, or FALLBACK where it is unset or negative.
double env_seconds(const char* name, double scale, double fallback);

struct ProgressLine {
  std::string what;    // "cornell-box unculled", "reference"
  double interval;     // seconds between lines: SLC_PROGRESS_INTERVAL_S
  double printed = 0;  // elapsed at the last line
  explicit ProgressLine(std::string what);
  // A line if INTERVAL has passed since the last; the time left is extrapolated from DONE.
  void update(uint64_t done, uint64_t total, const std::string& unit, double elapsed);
};

}  // namespace slc
