#include "submit_bands.h"

#include "progress.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/core.h>

namespace slc {

namespace {
constexpr double kFirstRate = 1e6;  // pairs/s: the first band's guess, below any device's

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
}  // namespace

SubmitBands::SubmitBands(std::string p, std::string u)
    : pass(std::move(p)), unit(std::move(u)), bound(env_seconds("SLC_SUBMIT_BOUND_MS", 1e-3, 0.1)), rate(kFirstRate) {
  if (!(bound > 0)) bound = 0.1;
}

void SubmitBands::record(Device& device, VkCommandBuffer cmd, GpuTimer& timer, uint32_t count, double item_pairs,
                         const std::function<void(uint32_t, uint32_t)>& band) {
  auto start = Clock::now();
  ProgressLine progress(pass);
  uint32_t bands = 0;
  // Each band is a timed pass: at most a quarter of the timer's free slots go to this call, so a
  // backend that calls once per batch (clustered) leaves room for its other passes.
  uint32_t free_passes = timer.capacity / 2 - uint32_t(timer.passes.size());
  double least = double(count) / std::max(free_passes / 4, 1u);
  for (uint32_t first = 0; first < count;) {
    double fit = item_pairs > 0 ? rate * bound / item_pairs : double(count);
    uint32_t end = first + uint32_t(std::clamp(std::max(fit, std::ceil(least)), 1.0, double(count - first)));
    timer_begin(cmd, timer, pass);
    band(first, end);
    timer_end(cmd, timer);
    ++bands;
    if (end == count) break;  // the last band goes with the rest of the frame
    auto submitted = Clock::now();
    flush_commands(device);
    double took = seconds_since(submitted);
    if (took > 0) rate = double(end - first) * item_pairs / took;
    first = end;
    progress.update(first, count, fmt::format("{} in {} bands", unit, bands), seconds_since(start));
  }
}

}  // namespace slc
