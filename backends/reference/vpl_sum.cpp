#include "vpl_sum.h"
#include "config.h"

namespace slc {

namespace {
struct VplSum : Backend {
  Device& device;
  FrameLayout layout;
  bool exact;
  Pipeline shade, shade_stats;

  VplSum(Device& d, const FrameLayout& l, bool e) : device(d), layout(l), exact(e) {
    std::vector<VkDescriptorType> bindings(7, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
    shade = create_compute_pipeline(device, "vpl_sum.comp", bindings, 0, {exact, 0});
    shade_stats = create_compute_pipeline(device, "vpl_sum.comp", bindings, 0, {exact, 1});
  }
  ~VplSum() override {
    destroy_pipeline(device, shade);
    destroy_pipeline(device, shade_stats);
  }
  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    timer_begin(cmd, timer, exact ? "reference" : "unculled");
    bind(device, cmd, stats ? shade_stats : shade,
         {in.frame, in.samples, in.materials, in.vpls, in.counts, in.shading, in.stats});
    vkCmdDispatch(cmd, groups(layout.shading_width, SLC_GROUP_2D), groups(layout.shading_height, SLC_GROUP_2D), 1);
    timer_end(cmd, timer);
  }
  uint64_t memory_bytes() const override { return 0; }
};
}  // namespace

std::unique_ptr<Backend> create_vpl_sum(Device& device, const FrameLayout& layout, bool exact) {
  return std::make_unique<VplSum>(device, layout, exact);
}

}  // namespace slc
