#include "reference_cache.h"
#include "error.h"
#include "images.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <map>
#include <sstream>

namespace slc {

// FNV-1a, 64 bits: stable across runs and machines, enough to tell changed bytes apart.
static uint64_t fnv1a(const void* data, size_t size, uint64_t h = 1469598103934665603ull) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

static uint64_t file_hash(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot read it to key the reference cache", path.string()));
  std::stringstream bytes;
  bytes << in.rdbuf();
  std::string s = bytes.str();
  return fnv1a(s.data(), s.size());
}

// The code that renders a reference: this executable and the SPIR-V it loads, hashed once.
static const std::string& code_key() {
  static const std::string key = [] {
    std::vector<std::filesystem::path> spirv;
    for (auto& entry : std::filesystem::directory_iterator(SLC_SPIRV_DIR))
      if (entry.path().extension() == ".spv") spirv.push_back(entry.path());
    std::sort(spirv.begin(), spirv.end());
    uint64_t h = 1469598103934665603ull;
    for (auto& p : spirv) {
      uint64_t f = file_hash(p);
      std::string name = p.filename().string();
      h = fnv1a(&f, sizeof f, fnv1a(name.data(), name.size(), h));
    }
    return fmt::format("executable {:016x} spirv {:016x} ({} files)", file_hash("/proc/self/exe"), h, spirv.size());
  }();
  return key;
}

std::string reference_key(const Device& device, const Scene& scene, const FrameSettings& settings,
                          const Effects& effects) {
  FrameSettings s = settings;
  s.seed = 1, s.delta = 1, s.fixed_range = false, s.sphere_bounds = false;  // no xi, no culling
  FrameLayout layout = frame_layout(s, effects);
  gpu::FrameData frame = frame_data(scene, s, layout, s.seed);
  uint64_t vertices = 1469598103934665603ull;
  for (const Vertex& v : scene.vertices) {  // every field but the padding
    float fields[7] = {v.pos.x, v.pos.y, v.pos.z, v.material, v.normal.x, v.normal.y, v.normal.z};
    vertices = fnv1a(fields, sizeof fields, vertices);
  }
  uint64_t materials = 1469598103934665603ull;
  for (const Material& m : scene.materials) {  // as the GPU sees them (frontend.cpp)
    float fields[8] = {m.diffuse.x, m.diffuse.y, m.diffuse.z, m.alpha, m.f0.x, m.f0.y, m.f0.z, float(m.ndf)};
    materials = fnv1a(fields, sizeof fields, materials);
  }
  const DeviceInfo& d = device.info;
  return fmt::format(
      "slcbench exact reference\nscene {}\nsize {}x{} rsm {} interleave {} dmin {:a}\neffects direct {} diffuse {} "
      "glossy "
      "{}\nframe {:016x}\nvertices {} {:016x}\nmaterials {} {:016x}\ndevice {} | {} | Vulkan {:#x}\ncode {}\n",
      scene.name, s.width, s.height, s.rsm, s.interleave, s.dmin, effects.direct, effects.diffuse, effects.glossy,
      fnv1a(&frame, sizeof frame), scene.vertices.size(), vertices, scene.materials.size(), materials, d.name, d.driver,
      d.api_version, code_key());
}

static std::string reference_cache_folder;
static ReferenceTime spent;
ReferenceTime reference_time() { return spent; }
void set_reference_cache(const std::string& folder) { reference_cache_folder = folder; }

static std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

const Rendered& reference_for(Device& device, const Scene& scene, FrameSettings s, const Effects& effects) {
  static std::map<std::string, Rendered> cache;
  std::string key = reference_key(device, scene, s, effects);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  std::string stem = reference_cache_folder.empty() ? ""
                                                    : fmt::format("{}/{}_{:016x}", reference_cache_folder, scene.name,
                                                                  fnv1a(key.data(), key.size()));
  Rendered r;
  // The key file is written last and renamed into place: present and equal means complete and current.
  if (!stem.empty() && std::filesystem::exists(stem + ".key") && read_text(stem + ".key") == key) {
    int w = 0, h = 0;
    r.indirect = read_exr(stem + "_indirect.exr", w, h);
    r.final_image = read_exr(stem + "_final.exr", w, h);
  } else {
    auto start = std::chrono::steady_clock::now();
    r = render(device, scene, s, effects, "reference", {}, 1, 0, {}, false);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    spent.rendered += 1, spent.seconds += seconds;
    spent.work += double(s.width) * s.height * double(vpl_slots(s, effects)) / (s.interleave * s.interleave);
    fmt::print(stderr, "  reference {} {}x{} rsm {} interleave {}: {:.1f} s\n", scene.name, s.width, s.height, s.rsm,
               s.interleave, seconds);
    if (!stem.empty()) {
      write_exr(stem + "_indirect.exr", s.width, s.height, r.indirect);
      write_exr(stem + "_final.exr", s.width, s.height, r.final_image);
      write_file_atomic(stem + ".key", key);
    }
  }
  return cache.emplace(key, std::move(r)).first->second;
}

}  // namespace slc
