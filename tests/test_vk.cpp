// The Vulkan helpers (issue 26): descriptor layouts come from the shaders' SPIR-V, bind() checks
// what it is given against them, and a construction that throws midway frees what it took.
#include "gpu.h"
#include "error.h"
#include "frontend.h"

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

using namespace slc;
using namespace slc::test;
namespace fs = std::filesystem;

namespace {

constexpr VkDescriptorType kBuf = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
constexpr VkDescriptorType kImg = VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;

ShaderLayout reflect(const std::string& name) { return reflect_spirv(read_spirv(name), name); }

// The message of the slc::Error that F throws ("" if none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Reflection, EveryShippedModuleReflects) {
  size_t modules = 0;
  for (const auto& entry : fs::directory_iterator(spirv_dir())) {
    std::string file = entry.path().filename().string();
    if (entry.path().extension() != ".spv") continue;
    std::string name = file.substr(0, file.size() - 4);  // "tile_cull.comp"
    SCOPED_TRACE(name);
    ShaderLayout l = reflect(name);
    std::string stage = fs::path(name).extension().string();
    VkShaderStageFlagBits want = stage == ".comp"   ? VK_SHADER_STAGE_COMPUTE_BIT
                                 : stage == ".vert" ? VK_SHADER_STAGE_VERTEX_BIT
                                 : stage == ".geom" ? VK_SHADER_STAGE_GEOMETRY_BIT
                                                    : VK_SHADER_STAGE_FRAGMENT_BIT;
    EXPECT_EQ(l.stage, want);
    if (stage == ".comp") {  // compute: bindings 0 to n-1, no gaps
      for (VkDescriptorType t : l.bindings) EXPECT_TRUE(t == kBuf || t == kImg);
    }
    ++modules;
  }
  EXPECT_GE(modules, 24u);  // every shader of shaders/ and the two variants
}

TEST(Reflection, KnownLayouts) {
  using Types = std::vector<VkDescriptorType>;
  EXPECT_EQ(reflect("tile_cull.comp").bindings, Types(12, kBuf));  // 9 + the group lists, their lengths, work
  EXPECT_EQ(reflect("tile_cull_ballot.comp").bindings, Types(12, kBuf));
  EXPECT_EQ(reflect("tile_group_cull.comp").bindings, Types(8, kBuf));
  EXPECT_EQ(reflect("vpl_floor.comp").bindings, Types(6, kBuf));
  EXPECT_EQ(reflect("gbuffer_interleave.comp").bindings, (Types{kBuf, kImg, kImg, kBuf}));
  EXPECT_EQ(reflect("direct_light.comp").bindings, (Types{kBuf, kImg, kImg, kImg, kBuf, kBuf}));
  EXPECT_EQ(reflect("vpl_sum.comp").push_size, 8u);         // Band: first_row, end_row
  EXPECT_EQ(reflect("cluster_args.comp").push_size, 16u);   // four uints
  EXPECT_EQ(reflect("cluster_shade.comp").push_size, 80u);  // ClusterPush: five uvec4/vec4 (rows: its band)
  ShaderLayout raster = reflect("raster.vert");
  EXPECT_TRUE(raster.bindings.empty());
  EXPECT_EQ(raster.push_size, 96u);                    // mat4 view_proj, vec4 eye, vec4 forward
  EXPECT_EQ(reflect("tile_cull.comp").push_size, 4u);  // the first tile row of its band
}

TEST(Reflection, GraphicsStagesMerge) {
  Device& d = device();
  GraphicsState state;
  state.vert = "cluster_raster_pull.vert";
  state.frag = "cluster_raster.frag";
  Pipeline p = create_graphics_pipeline(d, state, 80, {1});
  EXPECT_EQ(p.bindings, std::vector<VkDescriptorType>(6, kBuf));  // frame, bounds, counts, mesh, starts, ends
  EXPECT_EQ(p.name, "cluster_raster_pull.vert cluster_raster.frag");
}

TEST(Reflection, PushSizeMustMatchTheShader) {
  std::string e = error_of([] { create_compute_pipeline(device(), "vpl_sum.comp", 4); });
  EXPECT_NE(e.find("vpl_sum.comp"), std::string::npos) << e;
  EXPECT_NE(e.find("8 bytes"), std::string::npos) << e;
}

// A pipeline is made once per device and what it is made from; its owners share it, and the
// device destroys it only when none is left (reset_pipeline_cache) or with itself.
TEST(Pipelines, MadeOnceAndShared) {
  Device& d = device();
  reset_pipeline_cache(d);
  {
    Pipeline a = create_compute_pipeline(d, "vpl_sum.comp", 8, {0, 0});
    Pipeline b = create_compute_pipeline(d, "vpl_sum.comp", 8, {0, 0});
    Pipeline c = create_compute_pipeline(d, "vpl_sum.comp", 8, {0, 1});
    EXPECT_EQ(a.pipeline, b.pipeline);
    EXPECT_NE(a.pipeline, c.pipeline) << "another specialization is another pipeline";
    EXPECT_EQ(d.pipelines.size(), 2u);
    EXPECT_EQ(d.pipeline_owners, 3u);
    // Every field of a graphics state makes another pipeline.
    GraphicsState base;
    base.vert = "raster.vert";
    base.frag = "raster.frag";
    base.color_formats = {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT};
    base.depth_format = VK_FORMAT_D32_SFLOAT;
    base.vertex_stride = 32;
    base.vertex_attributes = 2;
    std::vector<GraphicsState> states(7, base);
    states[1].depth_test = true;
    states[2].depth_write = states[2].depth_test = true;
    states[3].cull = VK_CULL_MODE_BACK_BIT;
    states[4].additive_blend = true;
    states[5].color_formats[1] = VK_FORMAT_R16G16B16A16_SFLOAT;
    states[6].vertex_stride = 48;
    std::vector<Pipeline> owners;
    std::set<VkPipeline> made;
    for (const GraphicsState& state : states) {
      owners.push_back(create_graphics_pipeline(d, state, 96));
      made.insert(owners.back().pipeline);
    }
    EXPECT_EQ(made.size(), states.size());
    EXPECT_EQ(create_graphics_pipeline(d, base, 96).pipeline, owners[0].pipeline);
    // What fails to be made leaves nothing behind.
    size_t before = d.pipelines.size();
    EXPECT_NE(error_of([&] { create_compute_pipeline(d, "vpl_sum.comp", 4); }), "");
    EXPECT_EQ(d.pipelines.size(), before);
    std::string e = error_of([&] { reset_pipeline_cache(d); });
    EXPECT_NE(e.find("still have owners"), std::string::npos) << e;
    EXPECT_EQ(d.pipelines.size(), before) << "pipelines with owners were destroyed";
  }
  EXPECT_EQ(d.pipeline_owners, 0u);
  reset_pipeline_cache(d);
  EXPECT_TRUE(d.pipelines.empty());
}

TEST(Bind, WrongResourcesThrowNamingPipelineAndBinding) {
  Device& d = device();
  uint32_t before = *d.validation_messages;
  Pipeline interleave = create_compute_pipeline(d, "gbuffer_interleave.comp", 0);
  Buffer buffer = create_buffer(d, "test.buffer", 64);
  Image image = create_image(d, "test.image", 4, 4, VK_FORMAT_R32G32B32A32_SFLOAT, VK_IMAGE_USAGE_STORAGE_BIT);
  VkCommandBuffer cmd = begin_commands(d);
  std::string count = error_of([&] { bind(d, cmd, interleave, {buffer, image, image}); });
  EXPECT_NE(count.find("gbuffer_interleave.comp"), std::string::npos) << count;
  EXPECT_NE(count.find("4 bindings, 3 resources"), std::string::npos) << count;
  std::string type = error_of([&] { bind(d, cmd, interleave, {buffer, buffer, image, buffer}); });
  EXPECT_NE(type.find("gbuffer_interleave.comp: binding 1 is a storage image, a buffer given"), std::string::npos)
      << type;
  EXPECT_EQ(error_of([&] { bind(d, cmd, interleave, {buffer, image, image, buffer}); }), "");
  submit_and_wait(d);
  EXPECT_EQ(*d.validation_messages, before);
}

// Runs CREATE with every shipped module but MISSING visible: it must throw naming MISSING and
// leave the device's live objects and heap use as they were.
template <class F>
void fails_cleanly(const std::string& missing, F create) {
  SCOPED_TRACE(missing);
  Device& d = device();
  fs::path dir = fs::temp_directory_path() / ("slc-spirv-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& entry : fs::directory_iterator(spirv_dir()))
    if (entry.path().filename() != missing + ".spv") fs::copy_file(entry.path(), dir / entry.path().filename());
  uint32_t objects = d.objects;
  std::vector<uint64_t> heaps(d.heap_used, d.heap_used + VK_MAX_MEMORY_HEAPS);
  setenv("SLC_SPIRV_DIR", dir.c_str(), 1);
  std::string e = error_of(create);
  unsetenv("SLC_SPIRV_DIR");
  fs::remove_all(dir);
  EXPECT_NE(e.find(missing), std::string::npos) << e;
  EXPECT_EQ(d.objects, objects);
  EXPECT_EQ(std::vector<uint64_t>(d.heap_used, d.heap_used + VK_MAX_MEMORY_HEAPS), heaps);
}

TEST(Owners, FailedConstructionFreesWhatItTook) {
  Device& d = device();
  Scene scene = load_scene("cornell-box");
  FrameSettings s = small_frame(scene, 32, 24, 16, 2);
  Effects all;  // direct light on: its pipeline is the front end's last
  uint32_t before = d.objects;
  Frontend f = create_frontend(d, scene, s, all);
  uint32_t frontend_objects = d.objects;
  EXPECT_EQ(frontend_objects, before + 32);  // the count sees what it holds: 6 images, 16 buffers, 10 pipelines
  // The last pipeline of each, after their buffers, images and other pipelines.
  fails_cleanly("direct_light.comp", [&] { create_frontend(d, scene, s, all); });
  fails_cleanly("cluster_shade.comp", [&] { create_backend(d, "clustered", f.layout, backend_options({}, f.layout)); });
  fails_cleanly("splat.frag", [&] { create_backend(d, "splatting", f.layout, backend_options({}, f.layout)); });
  { auto b = create_backend(d, "clustered", f.layout, backend_options({}, f.layout)); }
  EXPECT_EQ(d.objects, frontend_objects);  // a backend that goes frees all it took
  f = Frontend{};
  EXPECT_EQ(d.objects, before);
}

}  // namespace
