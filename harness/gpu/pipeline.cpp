// Shader modules, pipelines and the binding of their resources.
#include "vk.h"
#include "error.h"

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <cstdlib>

namespace slc {

std::string spirv_dir() {
  const char* dir = getenv("SLC_SPIRV_DIR");
  return dir && *dir ? dir : SLC_SPIRV_DIR;
}

namespace {
const char* descriptor_name(VkDescriptorType type) {
  return type == VK_DESCRIPTOR_TYPE_STORAGE_IMAGE ? "storage image" : "storage buffer";
}

// The shader stages of one pipeline: their modules (destroyed with this) and what each declares.
struct Stages {
  Device& device;
  const VkSpecializationInfo* spec;
  std::vector<VkPipelineShaderStageCreateInfo> infos;
  std::vector<ShaderLayout> layouts;
  std::string names;  // "raster.vert raster.frag": the pipeline's name
  Stages(Device& d, const VkSpecializationInfo* s) : device(d), spec(s) {}
  Stages(const Stages&) = delete;
  ~Stages() {
    for (auto& s : infos) vkDestroyShaderModule(device.device, s.module, nullptr);
  }
  void add(const char* name, VkPipelineShaderStageCreateFlags flags = 0) {
    std::vector<uint32_t> code = read_spirv(name);
    layouts.push_back(reflect_spirv(code, name));
    if (!names.empty()) names += ' ';
    names += name;
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = code.size() * 4;
    info.pCode = code.data();
    VkPipelineShaderStageCreateInfo stage{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    stage.flags = flags;
    stage.stage = layouts.back().stage;
    stage.pName = "main";
    stage.pSpecializationInfo = spec;
    VK_CHECK(vkCreateShaderModule(device.device, &info, nullptr, &stage.module));
    infos.push_back(stage);
  }
};

// Set 0 holds every binding that a stage declares (bindings 0 to n-1, one type each), for all
// stages, as does the one push constant range.
void create_layout(Device& device, PipelineObjects& pipeline, const Stages& stages, uint32_t push_size) {
  pipeline.name = stages.names;
  pipeline.push_size = push_size;
  bool pushed = false;
  for (const ShaderLayout& l : stages.layouts) {
    pipeline.stages |= l.stage;
    for (uint32_t i = 0; i < l.bindings.size(); ++i) {
      if (l.bindings[i] == VK_DESCRIPTOR_TYPE_MAX_ENUM) continue;
      if (pipeline.bindings.size() <= i) pipeline.bindings.resize(i + 1, VK_DESCRIPTOR_TYPE_MAX_ENUM);
      if (pipeline.bindings[i] != VK_DESCRIPTOR_TYPE_MAX_ENUM && pipeline.bindings[i] != l.bindings[i])
        throw Error(fmt::format("pipeline {}: binding {} is a {} in one stage and a {} in another", pipeline.name, i,
                                descriptor_name(pipeline.bindings[i]), descriptor_name(l.bindings[i])));
      pipeline.bindings[i] = l.bindings[i];
    }
    if (l.push_size && l.push_size != push_size)
      throw Error(fmt::format("pipeline {}: its push constant block has {} bytes, the C++ struct {}", pipeline.name,
                              l.push_size, push_size));
    pushed |= l.push_size > 0;
  }
  if (push_size && !pushed)
    throw Error(
        fmt::format("pipeline {}: {} bytes of push constants for shaders that declare none", pipeline.name, push_size));
  std::vector<VkDescriptorSetLayoutBinding> bindings;
  for (uint32_t i = 0; i < pipeline.bindings.size(); ++i) {
    if (pipeline.bindings[i] == VK_DESCRIPTOR_TYPE_MAX_ENUM)
      throw Error(
          fmt::format("pipeline {}: binding {} is declared by none of its shaders (bind() gives bindings "
                      "0, 1, ... in order)",
                      pipeline.name, i));
    bindings.push_back({i, pipeline.bindings[i], 1, pipeline.stages, nullptr});
  }
  VkDescriptorSetLayoutCreateInfo set{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  if (device.push_descriptor_set) set.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  set.bindingCount = uint32_t(bindings.size());
  set.pBindings = bindings.data();
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &set, nullptr, &pipeline.set_layout));
  VkPushConstantRange range{pipeline.stages, 0, pipeline.push_size};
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

// The pipeline of STATE, made into PIPELINE (as create_compute_pipeline makes its own).
void make_graphics(Device& device, PipelineObjects& pipeline, const GraphicsState& state, uint32_t push_size,
                   const SpecConstants& spec) {
  Specialization specialization(spec);
  Stages stages(device, &specialization.info);
  for (const char* shader : {state.vert, state.geom, state.frag})
    if (shader) stages.add(shader);
  pipeline.bind_point = VK_PIPELINE_BIND_POINT_GRAPHICS;
  create_layout(device, pipeline, stages, push_size);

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
  info.stageCount = uint32_t(stages.infos.size());
  info.pStages = stages.infos.data();
  info.pVertexInputState = &vertex_input;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = pipeline.layout;
  VK_CHECK(vkCreateGraphicsPipelines(device.device, device.pipeline_cache, 1, &info, nullptr, &pipeline.pipeline));
  set_name(device, VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline.pipeline), pipeline.name);
}

void destroy_objects(Device& device, PipelineObjects& pipeline) {
  if (pipeline.pipeline) vkDestroyPipeline(device.device, pipeline.pipeline, nullptr);
  if (pipeline.layout) vkDestroyPipelineLayout(device.device, pipeline.layout, nullptr);
  if (pipeline.set_layout) vkDestroyDescriptorSetLayout(device.device, pipeline.set_layout, nullptr);
}

// The pipeline KEY names (everything it is made from), made by MAKE the first time: an owner of
// the device's one copy.
template <class Make>
Pipeline shared_pipeline(Device& device, const std::string& key, Make make) {
  auto [it, added] = device.pipelines.try_emplace(fmt::format("{} {}", spirv_dir(), key));
  if (added) try {
      make(it->second);
    } catch (...) {  // what it made goes, and the key is not left half made
      destroy_objects(device, it->second);
      device.pipelines.erase(it);
      throw;
    }
  Pipeline pipeline;
  static_cast<PipelineObjects&>(pipeline) = it->second;
  pipeline.device = &device, ++device.objects, ++device.pipeline_owners;
  return pipeline;
}

std::string spec_text(const SpecConstants& spec) { return fmt::format("{}", fmt::join(spec, ",")); }
}  // namespace

Pipeline create_compute_pipeline(Device& device, const char* shader, uint32_t push_size, const SpecConstants& spec,
                                 bool full_subgroups) {
  std::string key = fmt::format("{} push {} spec {} full {}", shader, push_size, spec_text(spec), full_subgroups);
  return shared_pipeline(device, key, [&](PipelineObjects& pipeline) {
    Specialization specialization(spec);
    Stages stages(device, &specialization.info);
    stages.add(shader, full_subgroups ? VK_PIPELINE_SHADER_STAGE_CREATE_REQUIRE_FULL_SUBGROUPS_BIT : 0);
    create_layout(device, pipeline, stages, push_size);
    VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    info.stage = stages.infos[0];
    info.layout = pipeline.layout;
    VK_CHECK(vkCreateComputePipelines(device.device, device.pipeline_cache, 1, &info, nullptr, &pipeline.pipeline));
    set_name(device, VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline.pipeline), pipeline.name);
  });
}

Pipeline create_graphics_pipeline(Device& device, const GraphicsState& state, uint32_t push_size,
                                  const SpecConstants& spec) {
  std::string formats;
  for (VkFormat f : state.color_formats) formats += fmt::format("{},", int(f));
  std::string key = fmt::format(
      "{} {} {} push {} spec {} colour {} depth {} test {} write {} cull {} blend {} conservative {} vertex {} {}",
      state.vert ? state.vert : "-", state.geom ? state.geom : "-", state.frag ? state.frag : "-", push_size,
      spec_text(spec), formats, int(state.depth_format), state.depth_test, state.depth_write, state.cull,
      state.additive_blend, state.conservative, state.vertex_stride, state.vertex_attributes);
  return shared_pipeline(device, key,
                         [&](PipelineObjects& pipeline) { make_graphics(device, pipeline, state, push_size, spec); });
}

void free_pipeline(PipelineObjects& pipeline) {  // an owner: the device's memo keeps the objects
  if (!pipeline.device) return;
  --pipeline.device->objects, --pipeline.device->pipeline_owners;
  pipeline = PipelineObjects{};
}

void free_pipelines(Device& device) {
  for (auto& [key, pipeline] : device.pipelines) destroy_objects(device, pipeline);
  device.pipelines.clear();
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
    throw Error(fmt::format("pipeline {}: its shaders declare {} bindings, {} resources given", pipeline.name,
                            pipeline.bindings.size(), resources.size()));
  std::vector<VkDescriptorBufferInfo> buffers(resources.size());
  std::vector<VkDescriptorImageInfo> images(resources.size());
  std::vector<VkWriteDescriptorSet> writes;
  uint32_t i = 0;
  for (const Resource& r : resources) {
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstBinding = i;
    w.descriptorCount = 1;
    w.descriptorType = pipeline.bindings[i];
    if ((w.descriptorType == VK_DESCRIPTOR_TYPE_STORAGE_IMAGE) != (r.image != nullptr))
      throw Error(fmt::format("pipeline {}: binding {} is a {}, {} given", pipeline.name, i,
                              descriptor_name(w.descriptorType), r.image ? "an image" : "a buffer"));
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
