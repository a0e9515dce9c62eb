#include "reference_cache.h"
#include "error.h"
#include "images.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <unistd.h>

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
    for (auto& entry : std::filesystem::directory_iterator(spirv_dir()))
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

std::string reference_key(const Device& device, const Scene& scene, const ReferenceId& id) {
  const Effects& effects = id.effects;
  FrameSettings s = id.settings;
  s.seed = 1, s.delta = 1, s.fixed_range = false, s.bounds = SLC_BOUNDS_ELLIPSOID;  // no xi, no culling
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

// A disk cache that fails costs the cache, not the sweep.
static void no_disk_cache(ReferenceCache& cache, const std::string& why) {
  fmt::print(stderr, "slcbench: warning: reference cache {}: {}; going on without a disk cache\n", cache.folder, why);
  cache.folder.clear();
}

ReferenceCache open_reference_cache(const std::string& folder) {
  ReferenceCache cache{folder};
  if (folder.empty()) return cache;
  std::string probe = fmt::format("{}/.write_test", folder);
  try {
    write_file_atomic(probe, "");
    std::filesystem::remove(probe);
  } catch (const std::exception& e) {
    no_disk_cache(cache, fmt::format("cannot write in it ({})", e.what()));
  }
  return cache;
}

void keep_references(ReferenceCache& cache, const std::set<std::string>& keys) {
  std::erase_if(cache.in_memory, [&](const auto& entry) { return !keys.count(entry.first); });
}

static std::optional<std::string> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// An entry is a folder STEM holding its key file and its images, named in the key file after the
// key's text by these names.
static const char* const kImages[2] = {"indirect", "final"};
static std::string image_path(const std::string& stem, const char* image) { return stem + "/" + image + ".exr"; }
static std::string key_path(const std::string& stem) { return stem + "/key"; }

// The entry at STEM if its key file holds KEY and its images' content hashes; else the reason
// it cannot be used (null: there is no entry at all). An entry's folder appears whole
// (write_entry), so every fault is damage, never another writer at work.
static std::optional<Rendered> read_entry(const std::string& stem, const std::string& key, int width, int height,
                                          std::string& reason) {
  if (!std::filesystem::exists(stem)) return std::nullopt;
  std::optional<std::string> text = read_bytes(key_path(stem));
  if (!text) {
    reason = fmt::format("{}: missing (an entry without its key file)", key_path(stem));
    return std::nullopt;
  }
  if (text->compare(0, key.size(), key) != 0) {
    reason = fmt::format("{}: does not hold this configuration's key", key_path(stem));
    return std::nullopt;
  }
  std::istringstream hashes(text->substr(key.size()));
  Rendered r;
  for (const char* image : kImages) {
    std::string name, path = image_path(stem, image);
    uint64_t want = 0;
    if (!(hashes >> name >> std::hex >> want) || name != image) {
      reason = fmt::format("{}: no content hash of the {} image", key_path(stem), image);
      return std::nullopt;
    }
    std::optional<std::string> bytes = read_bytes(path);
    if (!bytes) {
      reason = fmt::format("{}: cannot read it", path);
      return std::nullopt;
    }
    uint64_t got = fnv1a(bytes->data(), bytes->size());
    if (got != want) {
      reason = fmt::format("{}: content hash {:016x}, its key file says {:016x}", path, got, want);
      return std::nullopt;
    }
    int w = 0, h = 0;
    try {
      (image == kImages[0] ? r.indirect : r.final_image) = read_exr(path, w, h);
    } catch (const Error& e) {
      reason = e.what();
      return std::nullopt;
    }
    if (w != width || h != height) {
      reason = fmt::format("{}: {}x{}, the configuration is {}x{}", path, w, h, width, height);
      return std::nullopt;
    }
  }
  return r;
}

// SLC_CACHE_WRITE_DELAY_MS (for tests): a pause after each part of an entry is written, so a
// reader racing the writer would see a half-written entry if one could be seen.
static void write_delay() {
  const char* ms = getenv("SLC_CACHE_WRITE_DELAY_MS");
  if (ms) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(std::atof(ms)));
}

// The entry is written whole into a folder of this process's, then renamed into place: a reader
// sees no entry or all of it, never a half-written or mixed one. The key file holds the images'
// hashes, so bytes changed later are caught too. An entry already there (another writer's, or the
// damaged one this replaces) is moved aside first.
static void write_entry(const std::string& stem, const std::string& key, int width, int height, const Rendered& r) {
  namespace fs = std::filesystem;
  std::string folder = fmt::format("{}.{}.tmp", stem, getpid()), aside = fmt::format("{}.{}.old", stem, getpid());
  fs::remove_all(folder);
  std::string text = key;
  for (const char* image : kImages) {
    std::string path = image_path(folder, image);
    write_exr(path, width, height, image == kImages[0] ? r.indirect : r.final_image);
    std::optional<std::string> bytes = read_bytes(path);
    if (!bytes) throw Error(fmt::format("{}: cannot read it back", path));
    text += fmt::format("{} {:016x}\n", image, fnv1a(bytes->data(), bytes->size()));
    write_delay();
  }
  write_file_atomic(key_path(folder), text);
  write_delay();
  std::error_code taken;
  fs::rename(folder, stem, taken);
  if (taken) {  // a folder there, not empty
    std::error_code ignored;
    fs::rename(stem, aside, ignored);
    fs::rename(folder, stem, taken);
    fs::remove_all(aside, ignored);
    if (taken) fs::remove_all(folder, ignored);  // yet another writer's came between: it is as good
  }
}

const Rendered& reference_for(Device& device, ReferenceCache& cache, const Scene& scene, const ReferenceId& id) {
  const FrameSettings& s = id.settings;
  std::string key = reference_key(device, scene, id);
  auto it = cache.in_memory.find(key);
  if (it != cache.in_memory.end()) return it->second;
  std::string stem =
      cache.folder.empty() ? "" : fmt::format("{}/{}_{:016x}", cache.folder, scene.name, fnv1a(key.data(), key.size()));
  std::string reason;
  std::optional<Rendered> cached = stem.empty() ? std::nullopt : read_entry(stem, key, s.width, s.height, reason);
  if (!reason.empty()) fmt::print(stderr, "  reference cache: {}: rendering it again\n", reason);
  if (cached) return cache.in_memory.emplace(key, std::move(*cached)).first->second;
  auto start = std::chrono::steady_clock::now();
  Rendered r = render(device, scene, frame_config(s, id.effects), "reference", {.stats = false});
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cache.spent.rendered += 1, cache.spent.seconds += seconds;
  cache.spent.work += id.work();
  fmt::print(stderr, "  reference {} {}x{} rsm {} interleave {}: {:.1f} s\n", scene.name, s.width, s.height, s.rsm,
             s.interleave, seconds);
  if (!stem.empty()) try {
      write_entry(stem, key, s.width, s.height, r);
    } catch (const std::exception& e) {
      no_disk_cache(cache, e.what());
    }
  return cache.in_memory.emplace(key, std::move(r)).first->second;
}

}  // namespace slc
