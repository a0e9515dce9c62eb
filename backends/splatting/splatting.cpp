#include "splatting.h"
#include "proxy_mesh.h"
#include "config.h"
#include "error.h"
#include "submit_bands.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <fmt/core.h>

namespace slc {

// Relative inflation of the proxy beyond the unit sphere: covers the vertex transform's float
// error and the rasterizer's sub-pixel snapping at the silhouette.
static const double kProxyMargin = 1e-3;
// The plain icosahedron (20 faces, 12 vertices): the fastest by measurement, the vertex work
// outweighing the extra fragments of a looser proxy (lavapipe, 640x360, RSM 128, min of 3 runs, splat
// pass for 0 / 1 / 2 splits: glossy-ring 364 / 533 / 974 ms, cornell-box 719 / 836 / 1548 ms).
static const int kProxySubdivisions = 0;

SplatProxy splat_proxy_mesh() {
  ProxyMesh m = proxy_mesh(kProxySubdivisions, kProxyMargin);
  SplatProxy proxy{{}, m.indices};
  for (const glm::dvec3& p : m.vertices) proxy.vertices.push_back(glm::vec4(glm::vec3(p), 1));
  return proxy;
}

namespace {

struct Splatting : Backend {
  Device& device;
  FrameLayout layout;
  uint32_t proxy_indices = 0;
  Buffer vertices, indices, args;  // the indexed proxy mesh; VkDrawIndexedIndirectCommand per subset
  Image target;                    // RGBA32F, shading layout: the blended sum
  Pipeline draw_args, splat, splat_stats;
  SubmitBands bands{"splat", "instances of each subset"};  // bounded submits (submit_bands.h)

  Splatting(Device& d, const FrameLayout& l) : device(d), layout(l) {
    VkFormatProperties props;
    vkGetPhysicalDeviceFormatProperties(device.physical, VK_FORMAT_R32G32B32A32_SFLOAT, &props);
    if (!(props.optimalTilingFeatures & VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT))
      throw Error(
          fmt::format("splatting: device {} cannot blend into R32G32B32A32_SFLOAT render targets "
                      "(VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT)",
                      device.info.name));
    if (!device.info.fragment_atomics)
      throw Error(
          fmt::format("splatting: device {} lacks fragmentStoresAndAtomics (per-pixel counts)", device.info.name));

    SplatProxy proxy = splat_proxy_mesh();
    proxy_indices = uint32_t(proxy.indices.size());
    VkDeviceSize vertex_bytes = proxy.vertices.size() * sizeof(glm::vec4), index_bytes = proxy_indices * 4;
    vertices = upload_buffer(device, "splatting.vertices", proxy.vertices.data(), vertex_bytes);
    indices = upload_buffer(device, "splatting.indices", proxy.indices.data(), index_bytes);

    uint32_t subsets = layout.interleave * layout.interleave;
    args = create_buffer(device, "splatting.args", subsets * sizeof(VkDrawIndexedIndirectCommand));
    target = create_image(device, "splatting.target", layout.shading_width, layout.shading_height,
                          VK_FORMAT_R32G32B32A32_SFLOAT,
                          VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
    draw_args = create_compute_pipeline(device, "splat_args.comp", 0, {subsets, proxy_indices});
    // Back faces only, no depth test: the ray through a pixel centre leaves a convex proxy
    // through exactly one back face, camera inside it or not, so each pixel sees each VPL once.
    GraphicsState state;
    state.vert = "splat.vert";
    state.frag = "splat.frag";
    state.color_formats = {VK_FORMAT_R32G32B32A32_SFLOAT};
    state.cull = VK_CULL_MODE_FRONT_BIT;
    state.additive_blend = true;
    state.vertex_stride = sizeof(glm::vec4);
    state.vertex_attributes = 1;
    splat = create_graphics_pipeline(device, state, sizeof(uint32_t), {0});
    splat_stats = create_graphics_pipeline(device, state, sizeof(uint32_t), {1});
  }

  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    uint32_t n = layout.interleave, subsets = n * n;
    const Pipeline& p = stats ? splat_stats : splat;
    // One render pass into the target, cleared (the pass's first) or loaded: DRAW(subset) records
    // each subset's draw in its sub-image's viewport.
    auto render_subsets = [&](bool clear, const auto& draw) {
      VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
      color.imageView = target.view;
      color.imageLayout = VK_IMAGE_LAYOUT_GENERAL;
      color.loadOp = clear ? VK_ATTACHMENT_LOAD_OP_CLEAR : VK_ATTACHMENT_LOAD_OP_LOAD;
      color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
      color.clearValue.color = {{0, 0, 0, 1}};  // fragments add alpha 0: A stays 1, as vpl_sum.comp writes
      VkRenderingInfo info{VK_STRUCTURE_TYPE_RENDERING_INFO};
      info.renderArea = {{0, 0}, {target.width, target.height}};
      info.layerCount = 1;
      info.colorAttachmentCount = 1;
      info.pColorAttachments = &color;
      vkCmdBeginRendering(cmd, &info);
      bind(device, cmd, p, {in.frame, in.samples, in.materials, in.vpls, in.bounds, in.stats, in.counts});
      VkDeviceSize offset = 0;
      vkCmdBindVertexBuffers(cmd, 0, 1, &vertices.buffer, &offset);
      vkCmdBindIndexBuffer(cmd, indices.buffer, 0, VK_INDEX_TYPE_UINT32);
      for (uint32_t by = 0; by < n; ++by)
        for (uint32_t bx = 0; bx < n; ++bx) {
          uint32_t subset = bx + n * by;
          VkRect2D rect{{int32_t(bx * layout.sub_width), int32_t(by * layout.sub_height)},
                        {layout.sub_width, layout.sub_height}};
          VkViewport viewport{
              float(rect.offset.x), float(rect.offset.y), float(layout.sub_width), float(layout.sub_height), 0, 1};
          vkCmdSetViewport(cmd, 0, 1, &viewport);
          vkCmdSetScissor(cmd, 0, 1, &rect);
          vkCmdPushConstants(cmd, p.layout, p.stages, 0, sizeof(subset), &subset);
          draw(subset);
        }
      vkCmdEndRendering(cmd);
    };

    // An instance of every subset covers at most the shading pixels: so many pairs.
    double instance_pairs = double(layout.shading_width) * layout.shading_height;
    if (bands.fits(instance_pairs * layout.vpl_slots / subsets)) {  // one draw per subset, its count from the GPU
      timer_begin(cmd, timer, "splat");
      bind(device, cmd, draw_args, {in.counts, args});
      vkCmdDispatch(cmd, groups(subsets, SLC_GROUP_1D), 1, 1);
      pass_barrier(cmd);
      render_subsets(true, [&](uint32_t subset) {
        vkCmdDrawIndexedIndirect(cmd, args.buffer, subset * sizeof(VkDrawIndexedIndirectCommand), 1,
                                 sizeof(VkDrawIndexedIndirectCommand));
      });
      timer_end(cmd, timer);
    } else {
      // Bands of instances: band [first, end) draws instances first .. end - 1 of every subset, so
      // each pixel (one subset's) blends its VPLs in the order of one draw. The counts come from
      // the front end, submitted first.
      flush_commands(device);
      const uint32_t* start = static_cast<const uint32_t*>(in.counts.data) + SLC_COUNT_SUBSETS;
      uint32_t largest = 1;  // one band even with no VPL: its render pass clears the target
      for (uint32_t s = 0; s < subsets; ++s) largest = std::max(largest, start[s + 1] - start[s]);
      bands.record(device, cmd, timer, largest, instance_pairs, [&](uint32_t first, uint32_t end) {
        render_subsets(first == 0, [&](uint32_t subset) {
          uint32_t count = start[subset + 1] - start[subset];
          if (count > first) vkCmdDrawIndexed(cmd, proxy_indices, std::min(end, count) - first, 0, 0, first);
        });
      });
    }
    pass_barrier(cmd);

    // Same texel layout as inputs.shading (vec4 per pixel, rows of shading_width): a plain copy,
    // timed as a pass of its own and left out of the backend's time (harness/bench/run.cpp).
    timer_begin(cmd, timer, "splat_copy", true);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {target.width, target.height, 1};
    vkCmdCopyImageToBuffer(cmd, target.image, VK_IMAGE_LAYOUT_GENERAL, in.shading.buffer, 1, &region);
    timer_end(cmd, timer);
  }

  uint64_t memory_bytes() const override {
    return vertices.size + indices.size + args.size + uint64_t(target.width) * target.height * 16;
  }
};

}  // namespace

std::unique_ptr<Backend> create_splatting(Device& device, const FrameLayout& layout, const BackendOptions&) {
  return std::make_unique<Splatting>(device, layout);
}

}  // namespace slc
