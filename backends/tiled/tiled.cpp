#include "tiled.h"
#include "error.h"

#include <algorithm>
#include <fmt/core.h>

namespace slc {

namespace {
constexpr uint32_t kDefaultBatch = 2048;  // 2 lists of 256 bytes: one batch for 65536 VPLs at N = 8
constexpr uint32_t kSharedReserve = 64;   // the group's depth bounds
constexpr uint32_t kMaxTile = 128;        // at most 16 pixels of state per thread at 1024 threads

struct Tiled : Backend {
  Device& device;
  FrameLayout layout;
  uint32_t tile, threads, batch;
  Pipeline cull, cull_stats;

  Tiled(Device& d, const FrameLayout& l, const BackendOptions& o, uint32_t batch_size)
      : device(d), layout(l), tile(o.at("tile")) {
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(device.physical, &props);
    uint32_t max_threads =
        std::min(props.limits.maxComputeWorkGroupInvocations, props.limits.maxComputeWorkGroupSize[0]);
    // One thread per pixel where the device allows it, else each thread covers several.
    threads = uint32_t(std::min<uint64_t>(uint64_t(tile) * tile, max_threads));
    uint32_t fits = (device.info.shared_memory - kSharedReserve) / (2 * sizeof(uint32_t)) * 32;  // two bit masks
    batch = batch_size ? batch_size : std::min(kDefaultBatch, fits);
    if (batch < 32 || batch % 32 || batch > fits)
      throw Error(
          fmt::format("tiled: a batch of {} VPLs must be a multiple of 32 whose lists fit in {} bytes of shared memory",
                      batch, device.info.shared_memory));
    std::vector<VkDescriptorType> bindings(9, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
    cull = create_compute_pipeline(device, "tile_cull.comp", bindings, 0, {threads, tile, batch, 0});
    cull_stats = create_compute_pipeline(device, "tile_cull.comp", bindings, 0, {threads, tile, batch, 1});
  }
  ~Tiled() override {
    destroy_pipeline(device, cull);
    destroy_pipeline(device, cull_stats);
  }
  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    timer_begin(cmd, timer, "tile_cull");
    bind(device, cmd, stats ? cull_stats : cull,
         {in.frame, in.samples, in.materials, in.vpls, in.bounds, in.counts, in.shading, in.stats, in.spheres});
    uint32_t n = layout.interleave;
    vkCmdDispatch(cmd, groups(layout.sub_width, tile) * n, groups(layout.sub_height, tile) * n, 1);
    timer_end(cmd, timer);
  }
  uint64_t memory_bytes() const override { return 0; }
  nlohmann::json report() override { return {{"tile", tile}, {"threads", threads}, {"batch", batch}}; }
};
}  // namespace

const std::vector<Parameter> kTiledParameters = {
    {.key = "tile",
     .flag = "--tile",
     .plan = "tile",
     .rule = {.kind = Rule::Integer, .min = 0, .max = kMaxTile},
     .fallback = 0,
     .help = "tiled: tile side in sub-image pixels (N x that in screen pixels; 0: by the interleave, 8 at N >= 8, "
             "else 16)",
     .resolve = resolve_tile},
};

std::unique_ptr<Backend> create_tiled(Device& device, const FrameLayout& layout, const BackendOptions& options,
                                      uint32_t batch) {
  return std::make_unique<Tiled>(device, layout, backend_options(options, layout), batch);
}

}  // namespace slc
