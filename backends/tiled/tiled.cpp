#include "tiled.h"
#include "config.h"
#include "error.h"
#include "submit_bands.h"

#include <algorithm>
#include <fmt/core.h>

namespace slc {

namespace {
constexpr uint32_t kDefaultBatch = 2048;  // 2 lists of 256 bytes: one batch for 65536 VPLs at N = 8
constexpr uint32_t kSharedReserve = 64;   // the group's depth bounds
constexpr uint32_t kMaxTile = 128;        // at most 16 pixels of state per thread at 1024 threads

// Ballot list bits ("auto") where the device has them, but not on a CPU device: there a subgroup
// operation is a loop over the lanes, and the pass ran 1.1x slower with them (lavapipe, glossy-ring 640x360).
bool use_ballot(const Device& device, const std::string& list_bits, uint32_t threads) {
  const DeviceInfo& i = device.info;
  std::string lacks =
      !i.subgroup_ballot ? "no subgroup ballot in compute with full subgroups"
      : threads % i.max_subgroup_size
          ? fmt::format("{} threads a group, not a multiple of its largest subgroup ({})", threads, i.max_subgroup_size)
          : "";
  if (list_bits == "ballot" && !lacks.empty())
    throw Error(fmt::format("tiled: --list-bits ballot: device {} has {}", i.name, lacks));
  return list_bits == "ballot" || (list_bits == "auto" && lacks.empty() && i.type != "cpu");
}

// The tests after the bounding sphere's, by --tile-test: the paper's AABB of the frustum in the
// spheroid's test space, plane tests (the spheroid against the frustum's planes, the VPL's
// tangent plane against its corners, the volume against the slab of the tile's pixels), or all.
uint32_t tile_tests(const std::string& name) {
  if (name == "aabb") return SLC_TILE_TEST_AABB;
  uint32_t planes = SLC_TILE_TEST_PLANES | SLC_TILE_TEST_TANGENT | SLC_TILE_TEST_SLAB;
  return name == "planes" ? planes : planes | SLC_TILE_TEST_AABB;
}

struct Tiled : Backend {
  Device& device;
  FrameLayout layout;
  uint32_t tile, threads, batch, tests, bins, pixel_test;
  std::string test_name;
  bool ballot;
  Pipeline cull, cull_stats;
  SubmitBands bands{"tile_cull", "rows of tiles"};  // bounded submits (submit_bands.h)

  Tiled(Device& d, const FrameLayout& l, const BackendOptions& o, uint32_t batch_size)
      : device(d),
        layout(l),
        tile(o.at("tile")),
        tests(tile_tests(o.at("tile_test"))),
        bins(o.at("depth_bins")),
        pixel_test(o.at("pixel_test") == "volume"),
        test_name(o.at("tile_test")) {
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
    ballot = use_ballot(device, o.at("list_bits"), threads);
    const char* shader = ballot ? "tile_cull_ballot.comp" : "tile_cull.comp";
    cull = create_compute_pipeline(device, shader, sizeof(uint32_t), {threads, tile, batch, 0, tests, bins, pixel_test},
                                   ballot);
    cull_stats = create_compute_pipeline(device, shader, sizeof(uint32_t),
                                         {threads, tile, batch, 1, tests, bins, pixel_test}, ballot);
  }
  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    // Bands of rows of tiles (a group each): a tile culls and shades its pixels alone, so a
    // pixel's sum is the same whatever the band.
    uint32_t n = layout.interleave, columns = groups(layout.sub_width, tile) * n;
    double row_pairs = double(columns) * tile * tile * double(layout.vpl_slots) / (n * n);
    bands.record(device, cmd, timer, groups(layout.sub_height, tile) * n, row_pairs, [&](uint32_t first, uint32_t end) {
      bind(device, cmd, stats ? cull_stats : cull,
           {in.frame, in.samples, in.materials, in.vpls, in.bounds, in.counts, in.shading, in.stats, in.spheres},
           &first);
      vkCmdDispatch(cmd, columns, end - first, 1);
    });
  }
  uint64_t memory_bytes() const override { return 0; }
  nlohmann::json report() override {
    return {{"tile", tile},
            {"threads", threads},
            {"batch", batch},
            {"list_bits", ballot ? "ballot" : "atomic"},
            {"tile_test", test_name},
            {"depth_bins", bins},
            {"pixel_test", pixel_test ? "volume" : "none"}};
  }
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
    {.key = "list_bits",
     .flag = "--list-bits",
     .plan = "list_bits",
     .rule = {.kind = Rule::Text, .choices = {"ballot", "atomic", "auto"}},
     .fallback = "auto",
     .help = "tiled: light-list bits set by a subgroup ballot or by an atomic per hit; auto: ballot where the device "
             "has it, except on CPU devices (measured slower there)"},
    {.key = "tile_test",
     .flag = "--tile-test",
     .plan = "tile_test",
     .rule = {.kind = Rule::Text, .choices = {"aabb", "planes", "all"}},
     .fallback = "aabb",
     .help = "tiled: tests after the bounding sphere's: aabb (the paper's: the frustum's AABB in the spheroid's "
             "unit-sphere space), planes (the spheroid against the frustum's planes, the VPL's tangent plane against "
             "its corners, the volume against the slab of the tile's pixels along one of their normals), all (both; "
             "-1.6 % VPLs/pixel on roughness-plane, not faster on lavapipe)"},
    {.key = "depth_bins",
     .flag = "--depth-bins",
     .plan = "depth_bins",
     .rule = {.kind = Rule::Integer, .min = 0, .max = 32},
     .fallback = 0,
     .help = "tiled: 2.5D culling, a mask of the depth bins holding pixels per Half-Z range (equal bins over the "
             "tile's depth range) against each volume's depth extent; 0: none"},
    {.key = "pixel_test",
     .flag = "--pixel-test",
     .plan = "pixel_test",
     .rule = {.kind = Rule::Text, .choices = {"volume", "none"}},
     .fallback = "none",
     .help = "tiled: volume: a list entry reaches a pixel's exact test only if the pixel's point is inside its volume "
             "(the per-pixel floor of VPLs/pixel; slower on lavapipe, whose SIMD lanes run the exact test when any "
             "lane needs it); none: every entry of the tile's list does (the paper)"},
};

std::unique_ptr<Backend> create_tiled(Device& device, const FrameLayout& layout, const BackendOptions& options,
                                      uint32_t batch) {
  return std::make_unique<Tiled>(device, layout, options, batch);
}

}  // namespace slc
