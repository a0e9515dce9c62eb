#include "clustered.h"
#include "proxy_mesh.h"
#include "config.h"
#include "error.h"
#include "submit_bands.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <fmt/core.h>
#include <glm/glm.hpp>

namespace slc {

namespace {

// Device memory for the two cluster masks; the batch size is the largest that fits.
constexpr uint64_t kMaskBudget = 12ull << 20;

// Mirrors ClusterPush in shaders/clustered/cluster_common.glsl.
struct ClusterPush {
  glm::uvec4 grid;     // tiles_x, tiles_y, slices, tile side
  glm::uvec4 batch;    // rank of the batch's first VPL in its subset, batch size, words, subsets
  glm::uvec4 draw;     // subset (raster draw; cluster_cull: the band's first), proxy triangles, first batch, last batch
  glm::vec4 viewport;  // the subset's viewport in the tile raster
  glm::uvec4 rows;     // cluster_shade: first and end shading row of the band
};

struct ArgsPush {
  uint32_t subsets, batches, batch_size, vertices;  // vertices: of one proxy instance
};

// The proxy polytope (backends/proxy_mesh.h; 1e-5 of slack keeps every float face outside the
// unit sphere): the triangles' vertices (3 per triangle), then each triangle's unit-space
// plane (n, d), n.u = d on the face. The plain icosahedron by measurement: its 20 faces against
// the split one's 80 cut whole clustered runs from 10.3 to 4.4 CPU seconds (glossy-ring) and from
// 7.8 to 3.3 (cornell-box) at 640x360, RSM 128 on lavapipe, for 7% more VPLs per pixel.
std::vector<glm::vec4> cluster_proxy_mesh() {
  std::vector<glm::dvec3> tris = proxy_triangles(0, 1e-5);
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
  // How volumes reach froxels: "raster" (proxies rasterized conservatively) or "compute" (cluster_cull.comp).
  std::string assign;
  std::string path;  // raster: conservative rasterization by "ext", "emulated" (geometry shader) or "vertex" (pulling)
  uint32_t triangles = 0;
  uint32_t tile_side = 0;
  uint32_t batch = 0, batches = 0;  // VPLs of a subset per batch; batches of the largest subset
  Buffer mesh, args, starts, ends, info, readback;
  Pipeline draw_args, raster, marks, cull, shade, shade_stats;  // marks: cluster_assign.comp
  SubmitBands raster_bands{"cluster_raster", "subsets"}, cull_bands{"cluster_cull", "subsets"};  // submit_bands.h
  SubmitBands bands{"cluster_shade", "rows"};

  Clustered(Device& d, const FrameLayout& l, const BackendOptions& o, uint32_t batch_size) : device(d), layout(l) {
    assign = o.at("cluster_assign");
    path = assign == "compute" ? "none" : o.at("conservative");
    if (path == "auto") path = device.conservative_raster ? "ext" : device.info.geometry_shader ? "emulated" : "vertex";
    if (path == "ext" && !device.conservative_raster)
      throw Error(
          fmt::format("--conservative ext: device {} has no VK_EXT_conservative_rasterization "
                      "(use emulated, vertex or auto)",
                      device.info.name));
    if (path == "emulated" && !device.info.geometry_shader)
      throw Error(fmt::format("--conservative emulated: device {} has no geometry shaders (use vertex or auto)",
                              device.info.name));
    if (assign == "raster" && !device.info.fragment_atomics)
      throw Error(fmt::format("clustered: device {} lacks fragmentStoresAndAtomics (use --cluster-assign compute)",
                              device.info.name));
    tile_side = o.at("cluster_tile");
    grid = cluster_grid(layout, o);
    // One mask of 32-bit words per cluster and batch: B / 32 words, two masks.
    uint64_t subsets = grid.subsets, largest = (layout.vpl_slots + subsets - 1) / subsets;
    uint64_t fits = std::min(kMaskBudget / 2, device.info.max_storage_buffer_range) * 8 / grid.clusters() / 32 * 32;
    if (batch_size && batch_size % 32)
      throw Error(fmt::format("clustered: a batch of {} VPLs must be a multiple of 32", batch_size));
    uint64_t whole = (largest + 31) / 32 * 32;  // one batch for the largest subset
    batch = batch_size ? batch_size : uint32_t(std::clamp<uint64_t>(std::min(fits, whole), 32, 1u << 20));
    if (grid.clusters() * (batch / 32) * 4 > device.info.max_storage_buffer_range)
      throw Error(
          fmt::format("clustered: {} clusters x {} VPLs exceed the device's maxStorageBufferRange ({} MiB); "
                      "raise --cluster-tile or lower --cluster-slices",
                      grid.clusters(), batch, device.info.max_storage_buffer_range >> 20));
    batches = uint32_t(std::max<uint64_t>((largest + batch - 1) / batch, 1));

    starts = create_buffer(device, "clustered.starts", grid.clusters() * (batch / 32) * 4);
    info = create_buffer(device, "clustered.info", 16);
    readback = create_buffer(device, "clustered.readback", 16, true);
    memset(readback.data, 0, 16);
    shade = create_compute_pipeline(device, "cluster_shade.comp", sizeof(ClusterPush), {0});
    shade_stats = create_compute_pipeline(device, "cluster_shade.comp", sizeof(ClusterPush), {1});
    if (assign == "compute") {
      cull = create_compute_pipeline(device, "cluster_cull.comp", sizeof(ClusterPush));
      return;
    }
    std::vector<glm::vec4> m = cluster_proxy_mesh();
    triangles = uint32_t(m.size() / 4);
    mesh = upload_buffer(device, "clustered.mesh", m.data(), m.size() * 16);
    args = create_buffer(device, "clustered.args", uint64_t(batches) * subsets * sizeof(VkDrawIndirectCommand));
    ends = create_buffer(device, "clustered.ends", grid.clusters() * (batch / 32) * 4);
    GraphicsState state;
    state.vert = path == "vertex" ? "cluster_raster_pull.vert" : "cluster_raster.vert";
    state.geom = path == "emulated" ? "cluster_raster.geom" : nullptr;
    state.frag = "cluster_raster.frag";
    state.conservative = path == "ext";
    draw_args = create_compute_pipeline(device, "cluster_args.comp", sizeof(ArgsPush));
    raster = create_graphics_pipeline(device, state, sizeof(ClusterPush),
                                      {path != "ext"});  // the fragment shader cuts to the dilated box
    marks = create_compute_pipeline(device, "cluster_assign.comp", sizeof(ClusterPush));
  }

  // The batch's membership masks in starts, from the volumes by cluster_cull.comp, in bands of subsets.
  void record_cull(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, ClusterPush& p, uint32_t b) {
    uint32_t subsets = layout.interleave * layout.interleave;
    double subset_pairs = double(batch) * grid.tiles_x * grid.tiles_y;
    cull_bands.record(device, cmd, timer, subsets, subset_pairs, [&](uint32_t first, uint32_t end) {
      if (first == 0) {
        if (b == 0) fill_buffer(cmd, info, 0);
        fill_buffer(cmd, starts, 0);
        pass_barrier(cmd);
      }
      p.draw.x = first;
      bind(device, cmd, cull, {in.frame, in.bounds, in.counts, in.spheres, starts, info}, &p);
      vkCmdDispatch(cmd, grid.tiles_x, grid.tiles_y, end - first);
    });
  }

  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    uint32_t n = layout.interleave, subsets = n * n;
    for (uint32_t b = 0; b < batches; ++b) {
      ClusterPush p{{grid.tiles_x, grid.tiles_y, grid.slices, tile_side},
                    {b * batch, batch, batch / 32, subsets},
                    {0, triangles, b == 0, b + 1 == batches},
                    glm::vec4(0),
                    glm::uvec4(0)};
      if (assign == "compute") {
        record_cull(cmd, in, timer, p, b);
      } else {
        record_raster(cmd, in, timer, p, b);
      }
      // Bands of rows: each pixel walks its cluster's mask of this batch whole, in VPL order.
      double row_pairs = double(layout.shading_width) * batch;
      bands.record(device, cmd, timer, layout.shading_height, row_pairs, [&](uint32_t first, uint32_t end) {
        p.rows = glm::uvec4(first, end, 0, 0);
        bind(device, cmd, stats ? shade_stats : shade,
             {in.frame, in.samples, in.materials, in.vpls, in.counts, in.shading, in.stats, starts}, &p);
        vkCmdDispatch(cmd, groups(layout.shading_width, SLC_GROUP_2D), groups(end - first, SLC_GROUP_2D), 1);
      });
    }
    pass_barrier(cmd);
    copy_buffer(cmd, info, readback, 16);
  }

  // The batch's start and end marks by the proxies' conservative raster, then membership by
  // cluster_assign.comp.
  void record_raster(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, ClusterPush& p, uint32_t b) {
    uint32_t n = layout.interleave, subsets = n * n;
    // Bands of subsets: the raster only ORs marks into the masks, in any order. Its work grows
    // with the VPLs times the tiles they cover (lavapipe, glossy-ring 640x360, RSM 128: 1.9 s,
    // more than the shading), the assign's with the masks' words (52 ms there): not banded.
    double subset_pairs = double(batch) * grid.tiles_x * grid.tiles_y;
    raster_bands.record(device, cmd, timer, subsets, subset_pairs, [&](uint32_t first, uint32_t end) {
      if (first == 0) {
        if (b == 0) {
          ArgsPush a{subsets, batches, batch, triangles * (path == "vertex" ? 6 : 3)};
          bind(device, cmd, draw_args, {in.counts, args}, &a);
          vkCmdDispatch(cmd, groups(subsets * batches, SLC_GROUP_1D), 1, 1);
          fill_buffer(cmd, info, 0);
        }
        fill_buffer(cmd, starts, 0);
        fill_buffer(cmd, ends, 0);
        pass_barrier(cmd);
      }
      VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
      rendering.renderArea = {{0, 0}, {grid.tiles_x * n, grid.tiles_y * n}};
      rendering.layerCount = 1;
      vkCmdBeginRendering(cmd, &rendering);
      bind(device, cmd, raster, {in.frame, in.bounds, in.counts, mesh, starts, ends});
      // One viewport per subset: its block of tiles_x x tiles_y tile pixels.
      float vw = float(grid.tiles_x), vh = float(grid.tiles_y);
      for (uint32_t s = first; s < end; ++s) {
        uint32_t bx = s % n, by = s / n;
        p.draw.x = s;
        p.viewport = glm::vec4(float(bx * grid.tiles_x), float(by * grid.tiles_y), vw, vh);
        VkViewport viewport{p.viewport.x, p.viewport.y, vw, vh, 0, 1};
        VkRect2D scissor{{int32_t(bx * grid.tiles_x), int32_t(by * grid.tiles_y)}, {grid.tiles_x, grid.tiles_y}};
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &scissor);
        vkCmdPushConstants(cmd, raster.layout, raster.stages, 0, sizeof p, &p);
        vkCmdDrawIndirect(cmd, args.buffer, (uint64_t(b) * subsets + s) * sizeof(VkDrawIndirectCommand), 1,
                          sizeof(VkDrawIndirectCommand));
      }
      vkCmdEndRendering(cmd);
    });

    timer_begin(cmd, timer, "cluster_assign");
    bind(device, cmd, marks, {starts, ends, info}, &p);
    vkCmdDispatch(cmd, groups(grid.tiles_x * grid.tiles_y * subsets * (batch / 32), SLC_GROUP_1D), 1, 1);
    timer_end(cmd, timer);
  }

  uint64_t memory_bytes() const override {
    uint64_t bytes = 0;
    for (const Buffer* b : {&mesh, &args, &starts, &ends, &info, &readback}) bytes += b->size;
    return bytes;
  }

  nlohmann::json report() override {
    uint64_t entries = static_cast<const uint32_t*>(readback.data)[0];
    return {{"assign", assign},
            {"conservative", path},
            {"grid", {grid.tiles_x, grid.tiles_y, grid.slices}},
            {"clusters", grid.clusters()},
            {"batch", batch},
            {"batches", batches},
            {"list_entries", entries},
            {"mean_list_length", double(entries) / double(grid.clusters())},
            {"memory_bytes", memory_bytes()}};
  }
};

}  // namespace

ClusterGrid cluster_grid(const FrameLayout& layout, const BackendOptions& o) {
  uint32_t t = o.at("cluster_tile");
  return {(layout.sub_width + t - 1) / t, (layout.sub_height + t - 1) / t, o.at("cluster_slices"),
          layout.interleave * layout.interleave};
}

const std::vector<Parameter> kClusteredParameters = {
    {.key = "cluster_tile",
     .flag = "--cluster-tile",
     .plan = "cluster_tile",
     .rule = {.kind = Rule::Integer, .min = 0, .max = 1024},
     .fallback = 0,
     .help = "clustered: froxel tile side in sub-image pixels (N x that in screen pixels; 0: as --tile 0)",
     .resolve = resolve_tile},
    {.key = "cluster_slices",
     .flag = "--cluster-slices",
     .plan = "cluster_slices",
     .rule = {.kind = Rule::Integer, .min = 1, .max = 1024},
     .fallback = 16,
     .help = "clustered: exponential depth slices"},
    {.key = "cluster_assign",
     .flag = "--cluster-assign",
     .plan = "cluster_assign",
     .rule = {.kind = Rule::Text, .choices = {"raster", "compute"}},
     .fallback = "raster",
     .help = "clustered: how volumes reach froxels: raster (each volume's proxy rasterized conservatively over the "
             "tiles, the paper's) or compute (each volume tested against the froxels of its depth extent, tile by "
             "tile, in a compute pass: no rasterizer)"},
    {.key = "conservative",
     .flag = "--conservative",
     .plan = "conservative",
     .rule = {.kind = Rule::Text, .choices = {"ext", "emulated", "vertex", "auto"}},
     .fallback = "auto",
     .help = "clustered: conservative rasterization: the extension, emulated in a geometry shader, by vertex "
             "pulling (no geometry shader), or auto (the first of these the device has)"},
};

std::unique_ptr<Backend> create_clustered(Device& device, const FrameLayout& layout, const BackendOptions& options,
                                          uint32_t batch) {
  return std::make_unique<Clustered>(device, layout, options, batch);
}

std::vector<std::vector<uint32_t>> read_cluster_lists(Device& device, Backend& backend) {
  auto& c = dynamic_cast<Clustered&>(backend);
  Buffer masks = create_buffer(device, "clustered.masks", c.starts.size, true);
  copy_buffer(begin_commands(device), c.starts, masks, c.starts.size);
  submit_and_wait(device);
  const uint32_t* words = static_cast<const uint32_t*>(masks.data);
  uint32_t per_cluster = c.batch / 32, first = (c.batches - 1) * c.batch;
  std::vector<std::vector<uint32_t>> lists(c.grid.clusters());
  for (size_t i = 0; i < lists.size(); ++i)
    for (uint32_t w = 0; w < per_cluster; ++w)
      for (uint32_t bit = 0; bit < 32; ++bit)
        if (words[i * per_cluster + w] >> bit & 1u) lists[i].push_back(first + w * 32 + bit);
  return lists;
}

}  // namespace slc
