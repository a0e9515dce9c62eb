#include "vpl_sum.h"
#include "config.h"
#include "submit_bands.h"

namespace slc {

namespace {
struct Band {
  uint32_t first_row, end_row;
};

struct VplSum : Backend {
  Device& device;
  FrameLayout layout;
  bool exact;
  Pipeline shade, shade_stats;
  SubmitBands bands{exact ? "reference" : "unculled", "rows"};  // bounded submits (submit_bands.h)

  VplSum(Device& d, const FrameLayout& l, bool e) : device(d), layout(l), exact(e) {
    shade = create_compute_pipeline(device, "vpl_sum.comp", sizeof(Band), {exact, 0});
    shade_stats = create_compute_pipeline(device, "vpl_sum.comp", sizeof(Band), {exact, 1});
  }
  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    // Bands of rows: every pixel sums its subset's VPLs in subset order whatever its band.
    uint32_t subsets = layout.interleave * layout.interleave;
    double row_pairs = double(layout.shading_width) * double(layout.vpl_slots) / subsets;
    bands.record(device, cmd, timer, layout.shading_height, row_pairs, [&](uint32_t first, uint32_t end) {
      Band band{first, end};
      bind(device, cmd, stats ? shade_stats : shade,
           {in.frame, in.samples, in.materials, in.vpls, in.counts, in.shading, in.stats}, &band);
      vkCmdDispatch(cmd, groups(layout.shading_width, SLC_GROUP_2D), groups(end - first, SLC_GROUP_2D), 1);
    });
  }
  uint64_t memory_bytes() const override { return 0; }
};
}  // namespace

std::unique_ptr<Backend> create_vpl_sum(Device& device, const FrameLayout& layout, bool exact) {
  return std::make_unique<VplSum>(device, layout, exact);
}

}  // namespace slc
