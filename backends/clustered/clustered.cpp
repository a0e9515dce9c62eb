#include "clustered.h"
#include "proxy_mesh.h"
#include "config.h"
#include "error.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <fmt/core.h>
#include <glm/glm.hpp>

namespace slc {

namespace {

const VkDescriptorType kBuf = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
const uint32_t kNone = 0xffffffffu;

// Mirrors ClusterPush in shaders/cluster_common.glsl.
struct ClusterPush {
  glm::uvec4 grid;     // tiles_x, tiles_y, slices, tile side
  glm::uvec4 lists;    // node capacity, subset, clusters, proxy triangles
  glm::vec4 viewport;  // the subset's viewport in the tile raster
};

// The proxy polytope (backends/proxy_mesh.h; 1e-5 of slack keeps every float face outside the
// unit sphere): the triangles' vertices (3 per triangle), then each triangle's unit-space
// plane (n, d), n.u = d on the face.
std::vector<glm::vec4> cluster_proxy_mesh() {
  std::vector<glm::dvec3> tris = proxy_mesh(1, 1e-5);
  std::vector<glm::vec4> verts, planes;
  for (size_t i = 0; i < tris.size(); i += 3) {
    glm::dvec3 n = glm::normalize(glm::cross(tris[i + 1] - tris[i], tris[i + 2] - tris[i]));
    for (int k = 0; k < 3; ++k) verts.push_back(glm::vec4(glm::vec3(tris[i + k]), 1));
    planes.push_back(glm::vec4(glm::vec3(n), float(glm::dot(n, tris[i]))));
  }
  verts.insert(verts.end(), planes.begin(), planes.end());
  return verts;
}

struct Clustered : Backend {
  Device& device;
  FrameLayout layout;
  ClusterGrid grid;
  bool emulated = false;
  uint32_t triangles = 0;
  uint64_t capacity = 0;
  uint32_t tile_side = 0;
  Buffer mesh, ranges, heads, overflowed, nodes, info, readback;
  Pipeline raster, assign, sort, shade, shade_stats;
  bool warned = false;

  Clustered(Device& d, const FrameLayout& l, const BackendOptions& o) : device(d), layout(l) {
    check_clustered_options(o);
    if (o.conservative == "ext") {
      if (!device.conservative_raster)
        throw Error(fmt::format("--conservative ext: device {} has no VK_EXT_conservative_rasterization "
                                "(use emulated or auto)", device.info.name));
    } else if (o.conservative == "emulated") {
      emulated = true;
    } else {
      emulated = !device.conservative_raster;  // auto
    }
    if (emulated && !device.info.geometry_shader)
      throw Error(fmt::format("clustered: device {} has neither VK_EXT_conservative_rasterization nor geometry "
                              "shaders for the emulation", device.info.name));
    if (!device.info.fragment_atomics)
      throw Error(fmt::format("clustered: device {} lacks fragmentStoresAndAtomics", device.info.name));
    tile_side = o.cluster_tile;
    grid = cluster_grid(layout, o);
    uint64_t tiles = uint64_t(grid.tiles_x) * grid.tiles_y;
    uint64_t range = device.info.max_storage_buffer_range;
    if (grid.clusters() * 4 > range)
      throw Error(fmt::format("clustered: {} clusters exceed the device's maxStorageBufferRange ({} MiB); "
                              "raise --cluster-tile or lower --cluster-slices", grid.clusters(), range >> 20));
    if (layout.vpl_slots * tiles * 8 > range)
      throw Error(fmt::format("clustered: tile ranges of {} VPL slots x {} tiles ({} MiB) exceed the device's "
                              "maxStorageBufferRange ({} MiB); raise --cluster-tile or --interleave",
                              layout.vpl_slots, tiles, (layout.vpl_slots * tiles * 8) >> 20, range >> 20));
    // Nodes: 64 per VPL slot, or the worst case (every VPL in every cluster of its subset) when
    // that is smaller; a default beyond maxStorageBufferRange is cut to it, an explicit one is an error.
    uint64_t clusters_per_subset = tiles * grid.slices;
    if (o.node_buffer) {
      capacity = o.node_buffer;
      if (capacity * 8 > range)
        throw Error(fmt::format("--node-buffer: {}: {} MiB of nodes exceed the device's maxStorageBufferRange ({} MiB)",
                                capacity, (capacity * 8) >> 20, range >> 20));
    } else {
      capacity = std::min({64 * uint64_t(layout.vpl_slots), clusters_per_subset * layout.vpl_slots, range / 8});
    }
    capacity = std::clamp<uint64_t>(capacity, 1, 0x7fffffff);

    std::vector<glm::vec4> m = cluster_proxy_mesh();
    triangles = uint32_t(m.size() / 4);
    Buffer staging = create_buffer(device, m.size() * 16, true);
    memcpy(staging.data, m.data(), m.size() * 16);
    mesh = create_buffer(device, m.size() * 16);
    copy_buffer(begin_commands(device), staging, mesh, m.size() * 16);
    submit_and_wait(device);
    destroy_buffer(device, staging);
    ranges = create_buffer(device, std::max<uint64_t>(layout.vpl_slots * tiles * 8, 16));
    heads = create_buffer(device, grid.clusters() * 4);
    overflowed = create_buffer(device, grid.clusters() * 4);
    nodes = create_buffer(device, capacity * 8);
    info = create_buffer(device, 16);
    readback = create_buffer(device, 16, true);
    memset(readback.data, 0, 16);

    GraphicsState state;
    state.vert = "cluster_raster.vert";
    state.geom = emulated ? "cluster_raster.geom" : nullptr;
    state.frag = "cluster_raster.frag";
    state.conservative = !emulated;
    raster = create_graphics_pipeline(device, state, {kBuf, kBuf, kBuf, kBuf, kBuf}, sizeof(ClusterPush), {emulated});
    assign = create_compute_pipeline(device, "cluster_assign.comp", std::vector(7, kBuf), sizeof(ClusterPush));
    sort = create_compute_pipeline(device, "cluster_sort.comp", std::vector(3, kBuf), sizeof(ClusterPush));
    shade = create_compute_pipeline(device, "cluster_shade.comp", std::vector(11, kBuf), sizeof(ClusterPush), {0});
    shade_stats = create_compute_pipeline(device, "cluster_shade.comp", std::vector(11, kBuf), sizeof(ClusterPush), {1});
  }

  ~Clustered() override {
    for (Buffer* b : {&mesh, &ranges, &heads, &overflowed, &nodes, &info, &readback}) destroy_buffer(device, *b);
    for (Pipeline* p : {&raster, &assign, &sort, &shade, &shade_stats}) destroy_pipeline(device, *p);
  }

  ClusterPush push() const {
    return {{grid.tiles_x, grid.tiles_y, grid.slices, tile_side},
            {uint32_t(capacity), 0, uint32_t(grid.clusters()), triangles},
            glm::vec4(0)};
  }

  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    uint32_t n = layout.interleave;
    ClusterPush p = push();

    timer_begin(cmd, timer, "cluster_raster");
    fill_buffer(cmd, ranges, kNone);
    pass_barrier(cmd);
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, {grid.tiles_x * n, grid.tiles_y * n}};
    rendering.layerCount = 1;
    vkCmdBeginRendering(cmd, &rendering);
    bind(device, cmd, raster, {in.frame, in.bounds, in.counts, mesh, ranges});
    // One viewport per subset: its block of tiles_x x tiles_y tile pixels.
    float vw = float(grid.tiles_x), vh = float(grid.tiles_y);
    for (uint32_t s = 0; s < n * n && s < layout.vpl_slots; ++s) {
      uint32_t bx = s % n, by = s / n;
      p.lists.y = s;
      p.viewport = glm::vec4(float(bx * grid.tiles_x), float(by * grid.tiles_y), vw, vh);
      VkViewport viewport{p.viewport.x, p.viewport.y, vw, vh, 0, 1};
      VkRect2D scissor{{int32_t(bx * grid.tiles_x), int32_t(by * grid.tiles_y)}, {grid.tiles_x, grid.tiles_y}};
      vkCmdSetViewport(cmd, 0, 1, &viewport);
      vkCmdSetScissor(cmd, 0, 1, &scissor);
      vkCmdPushConstants(cmd, raster.layout, raster.stages, 0, sizeof p, &p);
      vkCmdDraw(cmd, 3 * triangles, (layout.vpl_slots - s + n * n - 1) / (n * n), 0, 0);  // VPLs s + N^2 i
    }
    vkCmdEndRendering(cmd);
    timer_end(cmd, timer);

    p = push();
    timer_begin(cmd, timer, "cluster_assign");
    fill_buffer(cmd, heads, kNone);
    fill_buffer(cmd, overflowed, 0);
    fill_buffer(cmd, info, 0);
    pass_barrier(cmd);
    bind(device, cmd, assign, {in.frame, in.counts, ranges, heads, nodes, overflowed, info}, &p);
    vkCmdDispatch(cmd, groups(layout.vpl_slots, SLC_GROUP_1D), grid.tiles_x * grid.tiles_y, 1);
    pass_barrier(cmd);
    bind(device, cmd, sort, {heads, nodes, info}, &p);
    vkCmdDispatch(cmd, groups(uint32_t(grid.clusters()), SLC_GROUP_1D), 1, 1);
    timer_end(cmd, timer);
    pass_barrier(cmd);

    timer_begin(cmd, timer, "cluster_shade");
    bind(device, cmd, stats ? shade_stats : shade,
         {in.frame, in.samples, in.materials, in.vpls, in.bounds, in.counts, in.shading, in.stats, heads, nodes,
          overflowed},
         &p);
    vkCmdDispatch(cmd, groups(layout.shading_width, SLC_GROUP_2D), groups(layout.shading_height, SLC_GROUP_2D), 1);
    timer_end(cmd, timer);
    pass_barrier(cmd);
    copy_buffer(cmd, info, readback, 16);
  }

  uint64_t memory_bytes() const override {
    uint64_t bytes = 0;
    for (const Buffer* b : {&mesh, &ranges, &heads, &overflowed, &nodes, &info, &readback}) bytes += b->size;
    return bytes;
  }

  nlohmann::json report() override {
    const uint32_t* r = static_cast<const uint32_t*>(readback.data);
    uint64_t requested = r[0], used = std::min<uint64_t>(requested, capacity), touched = r[1];
    uint64_t overflow = requested - used;
    if (overflow && !warned) {
      fmt::print(stderr, "warning: clustered: node buffer overflow: {} of {} list nodes did not fit ({} nodes); "
                 "the clusters concerned fell back to their whole VPL subset. Raise --node-buffer.\n",
                 overflow, requested, capacity);
      warned = true;
    }
    return {{"status", overflow ? "overflow" : "ok"},
            {"conservative", emulated ? "emulated" : "ext"},
            {"grid", {grid.tiles_x, grid.tiles_y, grid.slices}},
            {"clusters", grid.clusters()},
            {"clusters_touched", touched},
            {"node_buffer_nodes", capacity},
            {"nodes_used", used},
            {"overflow_nodes", overflow},
            {"mean_list_length", touched ? double(used) / double(touched) : 0.0},
            {"max_list_length", r[2]},
            {"memory_bytes", memory_bytes()}};
  }
};

} // namespace

ClusterGrid cluster_grid(const FrameLayout& layout, const BackendOptions& o) {
  uint32_t t = std::max(o.cluster_tile, 1u);
  return {(layout.sub_width + t - 1) / t, (layout.sub_height + t - 1) / t, o.cluster_slices,
          layout.interleave * layout.interleave};
}

void check_clustered_options(const BackendOptions& o) {
  if (o.cluster_tile < 1) throw Error(fmt::format("--cluster-tile: {}: must be >= 1", o.cluster_tile));
  if (o.cluster_slices < 1 || o.cluster_slices > 1024)
    throw Error(fmt::format("--cluster-slices: {}: must be in 1..1024", o.cluster_slices));
  if (o.conservative != "ext" && o.conservative != "emulated" && o.conservative != "auto")
    throw Error(fmt::format("--conservative: {}: must be ext, emulated or auto", o.conservative));
}

std::unique_ptr<Backend> create_clustered(Device& device, const FrameLayout& layout, const BackendOptions& options) {
  return std::make_unique<Clustered>(device, layout, options);
}

std::vector<std::vector<uint32_t>> read_cluster_lists(Device& device, Backend& backend) {
  auto& c = dynamic_cast<Clustered&>(backend);
  Buffer h = create_buffer(device, c.heads.size, true), n = create_buffer(device, c.nodes.size, true);
  VkCommandBuffer cmd = begin_commands(device);
  copy_buffer(cmd, c.heads, h, c.heads.size);
  copy_buffer(cmd, c.nodes, n, c.nodes.size);
  submit_and_wait(device);
  const uint32_t* heads = static_cast<const uint32_t*>(h.data);
  const glm::uvec2* nodes = static_cast<const glm::uvec2*>(n.data);
  std::vector<std::vector<uint32_t>> lists(c.grid.clusters());
  for (size_t i = 0; i < lists.size(); ++i)
    for (uint32_t node = heads[i]; node != kNone && lists[i].size() <= c.capacity; node = nodes[node].y)
      lists[i].push_back(nodes[node].x);
  destroy_buffer(device, h);
  destroy_buffer(device, n);
  return lists;
}

} // namespace slc
