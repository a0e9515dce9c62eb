#include "tiled.h"
#include "config.h"
#include "error.h"
#include "submit_bands.h"

#include <algorithm>
#include <cstring>
#include <fmt/core.h>

namespace slc {

namespace {
constexpr uint32_t kDefaultBatch = 2048;  // 2 lists of 256 bytes: one batch for 65536 VPLs at N = 8
constexpr uint32_t kSharedReserve = 128;  // the group's depth bounds, bins, slab and list counts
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
// ellipsoid's test space, plane tests (the ellipsoid against the frustum's planes, the VPL's
// tangent plane against its corners, the volume against the slab of the tile's pixels), or all.
uint32_t tile_tests(const std::string& name) {
  if (name == "aabb") return SLC_TILE_TEST_AABB;
  uint32_t planes = SLC_TILE_TEST_PLANES | SLC_TILE_TEST_TANGENT | SLC_TILE_TEST_SLAB;
  return name == "planes" ? planes : planes | SLC_TILE_TEST_AABB;
}

// Threads of a group of tiles' workgroup: a multiple of 32 (its kept bits are words), one per
// pixel up to 256 and the device's limit.
uint32_t group_threads(uint32_t side, uint32_t max_threads) {
  return std::max(32u, std::min({(side * side + 31) / 32 * 32, 256u, max_threads / 32 * 32}));
}

// Two-level culling's groups are 32 x 32 sub-image pixels: 32 / TILE tiles a side, 4 to 16.
uint32_t group_tiles(uint32_t tile) { return std::clamp(32 / tile, 4u, 16u); }

// Culling runs in two levels by default where a subset has at least one VPL slot per pixel of a
// group. Measured on lavapipe (N 8): at 1920x1080 with RSM 256 (2048 slots; 1024 on glossy-only
// roughness-plane) groups of 4 tiles of 8 made the pass 2.1x faster on glossy-ring and 1.7x on
// roughness-plane than one level; at 640x360 with RSM 128 (512) they were no faster, and slower on
// cornell-box; at 160x96 with RSM 128 and tiles of 4, one level (with the pixel test) took 0.76-0.93x
// the time of groups of 4 (medians of 5 frames, 3 alternated runs each, roughness-plane and glossy-ring).
bool two_level(uint32_t subset_slots, uint32_t tile) {
  uint32_t side = tile * group_tiles(tile);
  return subset_slots >= side * side;
}

// --tile-groups ASKED as run: 0 (auto) group_tiles where two_level, else one level; 1 one level; else ASKED.
uint32_t groups_for(uint32_t asked, uint32_t subset_slots, uint32_t tile) {
  if (asked == 0) return two_level(subset_slots, tile) ? group_tiles(tile) : 0;
  return asked == 1 ? 0 : asked;
}

// --tile 0 as run: default_tile, but tiles of 4 (in groups of 8) where tiles of 8 would run in two
// levels. Measured on lavapipe against tiles of 8 in groups of 4, N 8, alternated runs: at
// 1920x1080 with RSM 256 the pass took 0.56x and 0.90x as long on roughness-plane (alpha 0.1),
// 0.95x and 0.99x on cornell-box, 1.03x and 1.06x on glossy-ring, for 54 % of the VPLs/pixel on
// roughness-plane (FP share 83.0 -> 68.7 %), 71 % on glossy-ring and 85 % on cornell-box; at 640x360
// with RSM 256 (the scenes' own size) 0.76-0.92x on glossy-ring, 0.93-1.05x on roughness-plane and
// 0.86-0.97x on cornell-box (3 pairs). Groups of 4 tiles of 4 were slower than groups of 8 in 5 of 6 pairs.
nlohmann::json resolve_tiled_tile(const nlohmann::json& side, const FrameLayout& layout) {
  if (side != 0) return side;
  uint32_t tile = default_tile(layout.interleave), slots = layout.vpl_slots / (layout.interleave * layout.interleave);
  return tile == 8 && two_level(slots, tile) ? 4u : tile;
}

// --pixel-test ASKED as run (1: volume): auto the volume test where the frame has glossy VPLs and
// one level of culling (GROUP 0), else none. Measured on lavapipe against none, where a needle
// spheroid meets a tile's pixels in a small part of it: faster in the default plan (glossy-ring
// 160x96, tile 4: 0.71x [0.60-0.90x] at delta 4e-3, 0.85x [0.69-1.0x] at 2.5e-4); at 640x360 with
// RSM 128 no slower for a quarter to a third of the exact tests (medians of 5 alternated runs, 4
// of 5 pairs faster: 245 against 299 ms on roughness-plane at alpha 0.1, 244 against 303 on
// glossy-ring); slower where the volumes are spheres (cornell-box, 1.3x) or the group lists are
// short (roughness-plane at 1920x1080 with RSM 256, groups of 4: 1.15x).
bool pixel_test_for(const std::string& asked, bool glossy, uint32_t group) {
  return asked == "volume" || (asked == "auto" && glossy && group == 0);
}

struct Tiled : Backend {
  Device& device;
  FrameLayout layout;
  // capacity: a subset's VPL slots (vpl_slots are whole runs of N^2 texels), a group list's length.
  uint32_t tile, threads, batch, tests, bins, capacity, group, pixel_test, group_count = 0;
  std::string test_name;
  bool ballot;
  Pipeline cull, cull_stats, group_cull, group_cull_stats;
  // Two-level culling: each group's list of VPLs (capacity entries) and its length; tiny without.
  Buffer group_lists, group_counts;
  Buffer work;  // stats frames: candidate tests (both levels), covered pixels, the pixel test's list entries
  SubmitBands bands{"tile_cull", "rows of tiles"};  // bounded submits (submit_bands.h)

  Tiled(Device& d, const FrameLayout& l, const BackendOptions& o, uint32_t batch_size)
      : device(d),
        layout(l),
        tile(o.at("tile")),
        tests(tile_tests(o.at("tile_test"))),
        bins(o.at("depth_bins")),
        capacity(l.vpl_slots / (l.interleave * l.interleave)),
        group(groups_for(o.at("tile_groups"), capacity, tile)),
        pixel_test(pixel_test_for(o.at("pixel_test"), l.glossy, group)),
        test_name(o.at("tile_test")) {
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(device.physical, &props);
    uint32_t max_threads =
        std::min(props.limits.maxComputeWorkGroupInvocations, props.limits.maxComputeWorkGroupSize[0]);
    // One thread per pixel where the device allows it, else each thread covers several.
    threads = uint32_t(std::min<uint64_t>(uint64_t(tile) * tile, max_threads));
    // Bits per candidate: one in each of the two lists and, with the pixel test, a 32-bit entry in each.
    uint32_t bits = 2 + (pixel_test ? 2 * 32 : 0);
    uint32_t fits = (device.info.shared_memory - kSharedReserve) * 8 / bits / 32 * 32;
    batch = batch_size ? batch_size : std::min(kDefaultBatch, fits);
    if (batch < 32 || batch % 32 || batch > fits)
      throw Error(
          fmt::format("tiled: a batch of {} VPLs must be a multiple of 32 whose lists fit in {} bytes of shared memory",
                      batch, device.info.shared_memory));
    ballot = use_ballot(device, o.at("list_bits"), threads);
    if (group) {
      uint32_t n = l.interleave, side = tile * group;
      group_count = groups(l.sub_width, side) * groups(l.sub_height, side) * n * n;
      uint64_t bytes = uint64_t(group_count) * capacity * sizeof(uint32_t);
      if (bytes > device.info.max_storage_buffer_range)
        throw Error(
            fmt::format("tiled: --tile-groups {}: {} groups' lists of {} VPLs need {:.1f} MiB, over device "
                        "{}'s maxStorageBufferRange ({:.1f} MiB)",
                        group, group_count, capacity, double(bytes) / (1 << 20), device.info.name,
                        double(device.info.max_storage_buffer_range) / (1 << 20)));
      group_lists = create_buffer(device, "tile_group_lists", bytes);
      group_counts = create_buffer(device, "tile_group_counts", group_count * sizeof(uint32_t));
      uint32_t gt = group_threads(side, max_threads), group_tests = tests & ~uint32_t(SLC_TILE_TEST_SLAB);
      group_cull =
          create_compute_pipeline(device, "tile_group_cull.comp", 0, {gt, tile, group, capacity, group_tests, 0});
      group_cull_stats =
          create_compute_pipeline(device, "tile_group_cull.comp", 0, {gt, tile, group, capacity, group_tests, 1});
    } else {
      group_lists = create_buffer(device, "tile_group_lists", 16);
      group_counts = create_buffer(device, "tile_group_counts", 16);
    }
    work = create_buffer(device, "tile_work", 3 * sizeof(uint32_t), true);
    memset(work.data, 0, work.size);  // no count before the first stats frame
    const char* shader = ballot ? "tile_cull_ballot.comp" : "tile_cull.comp";
    SpecConstants spec = {threads, tile, batch, 0, tests, bins, pixel_test, group, capacity};
    cull = create_compute_pipeline(device, shader, sizeof(uint32_t), spec, ballot);
    spec[3] = 1;
    cull_stats = create_compute_pipeline(device, shader, sizeof(uint32_t), spec, ballot);
  }
  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    // Bands of rows of tiles (a group each): a tile culls and shades its pixels alone, so a
    // pixel's sum is the same whatever the band.
    uint32_t n = layout.interleave, columns = groups(layout.sub_width, tile) * n;
    if (stats) fill_buffer(cmd, work, 0), pass_barrier(cmd);
    if (group) {  // the first level: every group's list before any tile reads one
      timer_begin(cmd, timer, "tile_group_cull");
      bind(device, cmd, stats ? group_cull_stats : group_cull,
           {in.frame, in.samples, in.bounds, in.counts, in.spheres, group_lists, group_counts, work});
      uint32_t side = tile * group;
      vkCmdDispatch(cmd, groups(layout.sub_width, side) * n, groups(layout.sub_height, side) * n, 1);
      timer_end(cmd, timer);
      pass_barrier(cmd);
    }
    double row_pairs = double(columns) * tile * tile * double(layout.vpl_slots) / (n * n);
    bands.record(device, cmd, timer, groups(layout.sub_height, tile) * n, row_pairs, [&](uint32_t first, uint32_t end) {
      bind(device, cmd, stats ? cull_stats : cull,
           {in.frame, in.samples, in.materials, in.vpls, in.bounds, in.counts, in.shading, in.stats, in.spheres,
            group_lists, group_counts, work},
           &first);
      vkCmdDispatch(cmd, columns, end - first, 1);
    });
  }
  uint64_t memory_bytes() const override { return group_lists.size + group_counts.size + work.size; }
  // After a stats frame, over covered pixels: candidate_tests_per_pixel, the volume tests of both
  // levels; pixel_tests_per_pixel, the list entries the pixel test tested (the pixels' whole lists).
  nlohmann::json report() override {
    nlohmann::json r = {{"tile", tile},
                        {"threads", threads},
                        {"batch", batch},
                        {"list_bits", ballot ? "ballot" : "atomic"},
                        {"tile_test", test_name},
                        {"depth_bins", bins},
                        {"pixel_test", pixel_test ? "volume" : "none"},
                        {"tile_groups", group}};
    const uint32_t* counted = static_cast<const uint32_t*>(work.data);
    if (counted[1] > 0) r["candidate_tests_per_pixel"] = double(counted[0]) / counted[1];
    if (counted[1] > 0 && pixel_test) r["pixel_tests_per_pixel"] = double(counted[2]) / counted[1];
    return r;
  }
};
}  // namespace

const std::vector<Parameter> kTiledParameters = {
    {.key = "tile",
     .flag = "--tile",
     .plan = "tile",
     .rule = {.kind = Rule::Integer, .min = 0, .max = kMaxTile},
     .fallback = 0,
     .help = "tiled: tile side in sub-image pixels (N x that in screen pixels; 0: by the interleave and the VPLs, 8 "
             "at N >= 8, or 4 there where a subset has at least 1024 VPL slots (culled in groups of 8 tiles), else 16)",
     .resolve = resolve_tiled_tile},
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
     .help = "tiled: tests after the bounding sphere's: aabb (the paper's: the frustum's AABB in the ellipsoid's "
             "unit-sphere space), planes (the ellipsoid against the frustum's planes, the VPL's tangent plane against "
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
     .rule = {.kind = Rule::Text, .choices = {"volume", "none", "auto"}},
     .fallback = "auto",
     .help = "tiled: volume: a list entry reaches a pixel's exact test only if the pixel's point is inside its volume "
             "and in front of its VPL's surface (the per-pixel floor of VPLs/pixel; each pixel marks its entries, then "
             "shades its marks); none: every entry of the tile's list does (the paper); auto: volume where the frame "
             "has glossy VPLs and one level of culling (measured as fast or faster there), else none"},
    {.key = "tile_groups",
     .flag = "--tile-groups",
     .plan = "tile_groups",
     .rule = {.kind = Rule::Integer, .min = 0, .max = 16},
     .fallback = 0,
     .help = "tiled: two-level culling: groups of N x N tiles cull the subset first, over their pixels' depth "
             "range, and each tile culls only its group's list; 1: one level (the paper's); 0: groups of 32 x 32 "
             "sub-image pixels (32 / tile tiles a side, 4 to 16) where a subset has at least one VPL slot per pixel of "
             "a group (measured faster there), else one level"},
};

std::unique_ptr<Backend> create_tiled(Device& device, const FrameLayout& layout, const BackendOptions& options,
                                      uint32_t batch) {
  return std::make_unique<Tiled>(device, layout, options, batch);
}

}  // namespace slc
