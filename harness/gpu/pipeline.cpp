// Shader modules, pipelines and the binding of their resources.
#include "vk.h"
#include "error.h"

#include <fmt/core.h>
#include <cstdlib>
#include <fstream>

namespace slc {

std::string spirv_dir() {
  const char* dir = getenv("SLC_SPIRV_DIR");
  return dir && *dir ? dir : SLC_SPIRV_DIR;
}

static VkShaderModule load_shader(Device& device, const char* name) {
  std::string path = spirv_dir() + "/" + name + ".spv";
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  if (!file) throw Error(fmt::format("{}: SPIR-V not found (was the project built?)", path));
  std::vector<char> code(size_t(file.tellg()));
  file.seekg(0);
  file.read(code.data(), std::streamsize(code.size()));
  VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  info.codeSize = code.size();
  info.pCode = reinterpret_cast<const uint32_t*>(code.data());
  VkShaderModule module;
  VK_CHECK(vkCreateShaderModule(device.device, &info, nullptr, &module));
  return module;
}

static void create_layout(Device& device, Pipeline& pipeline, VkShaderStageFlags stages) {
  pipeline.stages = stages;
  std::vector<VkDescriptorSetLayoutBinding> bindings;
  for (uint32_t i = 0; i < pipeline.bindings.size(); ++i)
    bindings.push_back({i, pipeline.bindings[i], 1, stages, nullptr});
  VkDescriptorSetLayoutCreateInfo set{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  if (device.push_descriptor_set) set.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  set.bindingCount = uint32_t(bindings.size());
  set.pBindings = bindings.data();
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &set, nullptr, &pipeline.set_layout));
  VkPushConstantRange range{stages, 0, pipeline.push_size};
  VkPipelineLayoutCreateInfo layout{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  layout.setLayoutCount = 1;
  layout.pSetLayouts = &pipeline.set_layout;
  layout.pushConstantRangeCount = pipeline.push_size ? 1 : 0;
  layout.pPushConstantRanges = &range;
  VK_CHECK(vkCreatePipelineLayout(device.device, &layout, nullptr, &pipeline.layout));
}

struct Specialization {
  std::vector<VkSpecializationMapEntry> entries;
  VkSpecializationInfo info{};
  explicit Specialization(const SpecConstants& spec) {
    for (uint32_t i = 0; i < spec.size(); ++i) entries.push_back({i, i * 4, 4});
    info.mapEntryCount = uint32_t(entries.size());
    info.pMapEntries = entries.data();
    info.dataSize = spec.size() * 4;
    info.pData = spec.data();
  }
};

Pipeline create_compute_pipeline(Device& device, const char* shader, std::vector<VkDescriptorType> bindings,
                                 uint32_t push_size, const SpecConstants& spec, bool full_subgroups) {
  Pipeline pipeline;
  pipeline.bindings = std::move(bindings);
  pipeline.push_size = push_size;
  create_layout(device, pipeline, VK_SHADER_STAGE_COMPUTE_BIT);
  Specialization specialization(spec);
  VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  if (full_subgroups) info.stage.flags = VK_PIPELINE_SHADER_STAGE_CREATE_REQUIRE_FULL_SUBGROUPS_BIT;
  info.stage.module = load_shader(device, shader);
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = &specialization.info;
  info.layout = pipeline.layout;
  VK_CHECK(vkCreateComputePipelines(device.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline.pipeline));
  set_name(device, VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline.pipeline), shader);
  vkDestroyShaderModule(device.device, info.stage.module, nullptr);
  return pipeline;
}

Pipeline create_graphics_pipeline(Device& device, const GraphicsState& state, std::vector<VkDescriptorType> bindings,
                                  uint32_t push_size, const SpecConstants& spec) {
  Pipeline pipeline;
  pipeline.bind_point = VK_PIPELINE_BIND_POINT_GRAPHICS;
  pipeline.bindings = std::move(bindings);
  pipeline.push_size = push_size;
  VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  if (state.geom) stages |= VK_SHADER_STAGE_GEOMETRY_BIT;
  create_layout(device, pipeline, stages);
  Specialization specialization(spec);

  std::vector<VkPipelineShaderStageCreateInfo> shader_stages;
  auto add_stage = [&](VkShaderStageFlagBits stage, const char* name) {
    if (!name) return;
    VkPipelineShaderStageCreateInfo s{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    s.stage = stage;
    s.module = load_shader(device, name);
    s.pName = "main";
    s.pSpecializationInfo = &specialization.info;
    shader_stages.push_back(s);
  };
  add_stage(VK_SHADER_STAGE_VERTEX_BIT, state.vert);
  add_stage(VK_SHADER_STAGE_GEOMETRY_BIT, state.geom);
  add_stage(VK_SHADER_STAGE_FRAGMENT_BIT, state.frag);

  VkVertexInputBindingDescription vertex_binding{0, state.vertex_stride, VK_VERTEX_INPUT_RATE_VERTEX};
  std::vector<VkVertexInputAttributeDescription> attributes;
  for (uint32_t i = 0; i < state.vertex_attributes; ++i)
    attributes.push_back({i, 0, VK_FORMAT_R32G32B32A32_SFLOAT, i * 16});
  VkPipelineVertexInputStateCreateInfo vertex_input{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  if (state.vertex_stride) {
    vertex_input.vertexBindingDescriptionCount = 1;
    vertex_input.pVertexBindingDescriptions = &vertex_binding;
    vertex_input.vertexAttributeDescriptionCount = uint32_t(attributes.size());
    vertex_input.pVertexAttributeDescriptions = attributes.data();
  }
  VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  viewport.viewportCount = viewport.scissorCount = 1;
  VkPipelineRasterizationConservativeStateCreateInfoEXT conservative{
      VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_CONSERVATIVE_STATE_CREATE_INFO_EXT};
  conservative.conservativeRasterizationMode = VK_CONSERVATIVE_RASTERIZATION_MODE_OVERESTIMATE_EXT;
  VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  raster.pNext = state.conservative ? &conservative : nullptr;
  raster.polygonMode = VK_POLYGON_MODE_FILL;
  raster.cullMode = state.cull;
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.lineWidth = 1;
  VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  depth.depthTestEnable = state.depth_test;
  depth.depthWriteEnable = state.depth_write;
  depth.depthCompareOp = VK_COMPARE_OP_LESS;
  std::vector<VkPipelineColorBlendAttachmentState> blend_attachments(state.color_formats.size());
  for (auto& b : blend_attachments) {
    b.colorWriteMask = 0xf;
    if (state.additive_blend) {
      b.blendEnable = VK_TRUE;
      b.srcColorBlendFactor = b.dstColorBlendFactor = b.srcAlphaBlendFactor = b.dstAlphaBlendFactor =
          VK_BLEND_FACTOR_ONE;
      b.colorBlendOp = b.alphaBlendOp = VK_BLEND_OP_ADD;
    }
  }
  VkPipelineColorBlendStateCreateInfo blend{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  blend.attachmentCount = uint32_t(blend_attachments.size());
  blend.pAttachments = blend_attachments.data();
  VkDynamicState dynamic_states[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dynamic.dynamicStateCount = 2;
  dynamic.pDynamicStates = dynamic_states;
  VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
  rendering.colorAttachmentCount = uint32_t(state.color_formats.size());
  rendering.pColorAttachmentFormats = state.color_formats.data();
  rendering.depthAttachmentFormat = state.depth_format;

  VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO, &rendering};
  info.stageCount = uint32_t(shader_stages.size());
  info.pStages = shader_stages.data();
  info.pVertexInputState = &vertex_input;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = pipeline.layout;
  VK_CHECK(vkCreateGraphicsPipelines(device.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline.pipeline));
  set_name(device, VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline.pipeline),
           fmt::format("{}{}{}", state.vert, state.geom ? std::string(" ") + state.geom : "",
                       " " + std::string(state.frag)));
  for (auto& s : shader_stages) vkDestroyShaderModule(device.device, s.module, nullptr);
  return pipeline;
}

void destroy_pipeline(Device& device, Pipeline& pipeline) {
  if (pipeline.pipeline) vkDestroyPipeline(device.device, pipeline.pipeline, nullptr);
  if (pipeline.layout) vkDestroyPipelineLayout(device.device, pipeline.layout, nullptr);
  if (pipeline.set_layout) vkDestroyDescriptorSetLayout(device.device, pipeline.set_layout, nullptr);
  pipeline = Pipeline{};
}

// A descriptor set for the command buffer being recorded (begin_commands frees them all): from the
// current pool, or the next one when it is full.
static VkDescriptorSet allocate_set(Device& device, VkDescriptorSetLayout layout) {
  for (;; ++device.descriptor_pool) {
    if (device.descriptor_pool == device.descriptor_pools.size()) {
      constexpr uint32_t kSets = 1024;
      VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSets * 8},
                                      {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, kSets * 2}};
      VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      info.maxSets = kSets;
      info.poolSizeCount = 2;
      info.pPoolSizes = sizes;
      VkDescriptorPool pool;
      VK_CHECK(vkCreateDescriptorPool(device.device, &info, nullptr, &pool));
      device.descriptor_pools.push_back(pool);
    }
    VkDescriptorSetAllocateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    info.descriptorPool = device.descriptor_pools[device.descriptor_pool];
    info.descriptorSetCount = 1;
    info.pSetLayouts = &layout;
    VkDescriptorSet set;
    VkResult result = vkAllocateDescriptorSets(device.device, &info, &set);
    if (result == VK_SUCCESS) return set;
    if (result != VK_ERROR_OUT_OF_POOL_MEMORY && result != VK_ERROR_FRAGMENTED_POOL) VK_CHECK(result);
  }
}

void bind(Device& device, VkCommandBuffer cmd, const Pipeline& pipeline, std::initializer_list<Resource> resources,
          const void* push) {
  if (resources.size() != pipeline.bindings.size())
    throw Error(
        fmt::format("internal: pipeline takes {} resources, {} given", pipeline.bindings.size(), resources.size()));
  std::vector<VkDescriptorBufferInfo> buffers(resources.size());
  std::vector<VkDescriptorImageInfo> images(resources.size());
  std::vector<VkWriteDescriptorSet> writes;
  uint32_t i = 0;
  for (const Resource& r : resources) {
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstBinding = i;
    w.descriptorCount = 1;
    w.descriptorType = pipeline.bindings[i];
    if (r.buffer) {
      buffers[i] = {r.buffer->buffer, 0, VK_WHOLE_SIZE};
      w.pBufferInfo = &buffers[i];
    } else {
      images[i] = {VK_NULL_HANDLE, r.image->view, VK_IMAGE_LAYOUT_GENERAL};
      w.pImageInfo = &images[i];
    }
    writes.push_back(w);
    ++i;
  }
  vkCmdBindPipeline(cmd, pipeline.bind_point, pipeline.pipeline);
  if (!writes.empty() && device.push_descriptor_set) {
    device.push_descriptor_set(cmd, pipeline.bind_point, pipeline.layout, 0, uint32_t(writes.size()), writes.data());
  } else if (!writes.empty()) {
    VkDescriptorSet set = allocate_set(device, pipeline.set_layout);
    for (auto& w : writes) w.dstSet = set;
    vkUpdateDescriptorSets(device.device, uint32_t(writes.size()), writes.data(), 0, nullptr);
    vkCmdBindDescriptorSets(cmd, pipeline.bind_point, pipeline.layout, 0, 1, &set, 0, nullptr);
  }
  if (push && pipeline.push_size) {
    vkCmdPushConstants(cmd, pipeline.layout, pipeline.stages, 0, pipeline.push_size, push);
  }
}
}  // namespace slc
