#include "splatting.h"
#include "proxy_mesh.h"
#include "config.h"
#include "error.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <fmt/core.h>

namespace slc {

// Relative inflation of the proxy beyond the unit sphere: covers the vertex transform's float
// error and the rasterizer's sub-pixel snapping at the silhouette.
static const double kProxyMargin = 1e-3;
static const int kProxySubdivisions = 1;  // icosahedron split once: 80 faces, face planes at >= 0.94

std::vector<glm::vec4> splat_proxy_mesh() {
  std::vector<glm::vec4> mesh;
  for (const glm::dvec3& p : proxy_mesh(kProxySubdivisions, kProxyMargin)) mesh.push_back(glm::vec4(glm::vec3(p), 1));
  return mesh;
}

namespace {

const VkDescriptorType kBuf = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;

struct Splatting : Backend {
  Device& device;
  FrameLayout layout;
  uint32_t proxy_vertices = 0;
  Buffer mesh, args;  // proxy triangle list; VkDrawIndirectCommand per subset
  Image target;       // RGBA32F, shading layout: the blended sum
  Pipeline draw_args, splat, splat_stats;

  Splatting(Device& d, const FrameLayout& l) : device(d), layout(l) {
    VkFormatProperties props;
    vkGetPhysicalDeviceFormatProperties(device.physical, VK_FORMAT_R32G32B32A32_SFLOAT, &props);
    if (!(props.optimalTilingFeatures & VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT))
      throw Error(fmt::format("splatting: device {} cannot blend into R32G32B32A32_SFLOAT render targets "
                              "(VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT)", device.info.name));
    if (!device.info.fragment_atomics)
      throw Error(fmt::format("splatting: device {} lacks fragmentStoresAndAtomics (per-pixel counts)", device.info.name));

    std::vector<glm::vec4> proxy = splat_proxy_mesh();
    proxy_vertices = uint32_t(proxy.size());
    VkDeviceSize bytes = proxy.size() * sizeof(glm::vec4);
    Buffer staging = create_buffer(device, bytes, true);
    memcpy(staging.data, proxy.data(), bytes);
    mesh = create_buffer(device, bytes);
    VkCommandBuffer cmd = begin_commands(device);
    copy_buffer(cmd, staging, mesh, bytes);
    submit_and_wait(device);
    destroy_buffer(device, staging);

    uint32_t subsets = layout.interleave * layout.interleave;
    args = create_buffer(device, subsets * sizeof(VkDrawIndirectCommand));
    target = create_image(device, layout.shading_width, layout.shading_height, VK_FORMAT_R32G32B32A32_SFLOAT,
                          VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
    draw_args = create_compute_pipeline(device, "splat_args.comp", {kBuf, kBuf}, 0, {subsets, proxy_vertices});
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
    std::vector<VkDescriptorType> bindings(7, kBuf);
    splat = create_graphics_pipeline(device, state, bindings, sizeof(uint32_t), {0});
    splat_stats = create_graphics_pipeline(device, state, bindings, sizeof(uint32_t), {1});
  }
  ~Splatting() override {
    destroy_buffer(device, mesh);
    destroy_buffer(device, args);
    destroy_image(device, target);
    for (Pipeline* p : {&draw_args, &splat, &splat_stats}) destroy_pipeline(device, *p);
  }

  void record(VkCommandBuffer cmd, const FrameInputs& in, GpuTimer& timer, bool stats) override {
    uint32_t n = layout.interleave;
    timer_begin(cmd, timer, "splat");
    bind(device, cmd, draw_args, {in.counts, args});
    vkCmdDispatch(cmd, groups(n * n, SLC_GROUP_1D), 1, 1);
    pass_barrier(cmd);

    VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    color.imageView = target.view;
    color.imageLayout = VK_IMAGE_LAYOUT_GENERAL;
    color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    color.clearValue.color = {{0, 0, 0, 1}};  // fragments add alpha 0: A stays 1, as vpl_sum.comp writes
    VkRenderingInfo info{VK_STRUCTURE_TYPE_RENDERING_INFO};
    info.renderArea = {{0, 0}, {target.width, target.height}};
    info.layerCount = 1;
    info.colorAttachmentCount = 1;
    info.pColorAttachments = &color;
    vkCmdBeginRendering(cmd, &info);
    const Pipeline& p = stats ? splat_stats : splat;
    bind(device, cmd, p, {in.frame, in.samples, in.materials, in.vpls, in.bounds, in.stats, in.counts});
    VkDeviceSize offset = 0;
    vkCmdBindVertexBuffers(cmd, 0, 1, &mesh.buffer, &offset);
    for (uint32_t by = 0; by < n; ++by)
      for (uint32_t bx = 0; bx < n; ++bx) {
        uint32_t subset = bx + n * by;
        VkRect2D rect{{int32_t(bx * layout.sub_width), int32_t(by * layout.sub_height)}, {layout.sub_width, layout.sub_height}};
        VkViewport viewport{float(rect.offset.x), float(rect.offset.y), float(layout.sub_width), float(layout.sub_height), 0, 1};
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &rect);
        vkCmdPushConstants(cmd, p.layout, p.stages, 0, sizeof(subset), &subset);
        vkCmdDrawIndirect(cmd, args.buffer, subset * sizeof(VkDrawIndirectCommand), 1, sizeof(VkDrawIndirectCommand));
      }
    vkCmdEndRendering(cmd);
    timer_end(cmd, timer);
    pass_barrier(cmd);

    // Same texel layout as inputs.shading (vec4 per pixel, rows of shading_width): a plain copy.
    timer_begin(cmd, timer, "splat_resolve");
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {target.width, target.height, 1};
    vkCmdCopyImageToBuffer(cmd, target.image, VK_IMAGE_LAYOUT_GENERAL, in.shading.buffer, 1, &region);
    timer_end(cmd, timer);
  }

  uint64_t memory_bytes() const override {
    return mesh.size + args.size + uint64_t(target.width) * target.height * 16;
  }
};

} // namespace

std::unique_ptr<Backend> create_splatting(Device& device, const FrameLayout& layout, const BackendOptions&) {
  return std::make_unique<Splatting>(device, layout);
}

} // namespace slc
