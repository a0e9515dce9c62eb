#include "vpl_sum.h"
#include "config.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>

namespace slc {

namespace {
// Bounded submits. Every shading pixel sums every VPL of its subset: pixels x VPLs pairs in one
// dispatch, which at 1920x1080 with RSM 256 outlasts a display driver's watchdog (about 2 s) and
// loses the device. So the pass is split into bands of rows, each submitted and waited for, each
// to take about the bound: 100 ms, or SLC_SUBMIT_BOUND_MS. The first band holds the pairs a
// device of 1e6 pairs/s (slower than lavapipe on a loaded CPU) does in the bound, at least a row;
// each next band as many rows as the rate measured on the band before fits in the bound (the
// rate carries over to the next frame). The last band goes with the rest of the frame's submit,
// so work that fits in the first band is one dispatch as before. Each pixel sums its VPLs in
// subset order whatever the band, so a banded pass's images equal one dispatch's bit for bit.
double submit_bound_seconds() {
  const char* ms = getenv("SLC_SUBMIT_BOUND_MS");
  double bound = ms ? std::atof(ms) : 100.0;
  return (bound > 0 ? bound : 100.0) / 1000.0;
}

struct Band {
  uint32_t first_row, end_row;
};

struct VplSum : Backend {
  Device& device;
  FrameLayout layout;
  bool exact;
  Pipeline shade, shade_stats;
  double bound = submit_bound_seconds();
  uint32_t band_rows = 0;  // rows of the next band: as many as the last one's rate fits in the bound

  VplSum(Device& d, const FrameLayout& l, bool e) : device(d), layout(l), exact(e) {
    shade = create_compute_pipeline(device, "vpl_sum.comp", sizeof(Band), {exact, 0});
    shade_stats = create_compute_pipeline(device, "vpl_sum.comp", sizeof(Band), {exact, 1});
  }
  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    uint32_t rows = layout.shading_height, subsets = layout.interleave * layout.interleave;
    double row_pairs = double(layout.shading_width) * double(layout.vpl_slots) / subsets;
    if (band_rows == 0) band_rows = uint32_t(std::clamp(bound * 1e6 / row_pairs, 1.0, double(rows)));
    for (uint32_t first = 0; first < rows;) {
      Band band{first, std::min(rows, first + band_rows)};
      timer_begin(cmd, timer, exact ? "reference" : "unculled");
      bind(device, cmd, stats ? shade_stats : shade,
           {in.frame, in.samples, in.materials, in.vpls, in.counts, in.shading, in.stats}, &band);
      vkCmdDispatch(cmd, groups(layout.shading_width, SLC_GROUP_2D), groups(band.end_row - first, SLC_GROUP_2D), 1);
      timer_end(cmd, timer);
      first = band.end_row;
      if (first == rows) break;  // the last band goes with the rest of the frame
      auto start = std::chrono::steady_clock::now();
      flush_commands(device);
      std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
      band_rows = uint32_t(std::clamp(bound / took.count() * (band.end_row - band.first_row), 1.0, double(rows)));
    }
  }
  uint64_t memory_bytes() const override { return 0; }
};
}  // namespace

std::unique_ptr<Backend> create_vpl_sum(Device& device, const FrameLayout& layout, bool exact) {
  return std::make_unique<VplSum>(device, layout, exact);
}

}  // namespace slc
