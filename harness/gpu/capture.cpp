#include "capture.h"
#include "error.h"

#include <dlfcn.h>
#include <filesystem>
#include <fmt/core.h>
#include <system_error>
#include <vector>

namespace slc {

namespace {
namespace fs = std::filesystem;

// The part of RenderDoc's in-application API (renderdoc_app.h, API version 1.1.2) used here: the
// table RENDERDOC_GetAPI fills is a struct of function pointers in this order, each version only
// appending. Entries not called are left as untyped slots.
using GetApiVersion = void (*)(int* major, int* minor, int* patch);
using SetPathTemplate = void (*)(const char* path_template);
using GetNumCaptures = uint32_t (*)();
using GetCapture = uint32_t (*)(uint32_t index, char* path, uint32_t* path_length, uint64_t* timestamp);
using StartFrame = void (*)(void* device, void* window);
using EndFrame = uint32_t (*)(void* device, void* window);
struct RenderDocApi {
  GetApiVersion get_api_version;                   // 0
  void* unused_1_to_10[10];                        // capture options, keys, overlay, shutdown, crash handler
  SetPathTemplate set_capture_file_path_template;  // 11
  void* get_capture_file_path_template;            // 12
  GetNumCaptures get_num_captures;                 // 13
  GetCapture get_capture;                          // 14
  void* unused_15_to_18[4];                        // trigger, target control, replay UI, window
  StartFrame start_frame_capture;                  // 19
  void* is_frame_capturing;                        // 20
  EndFrame end_frame_capture;                      // 21
};
constexpr int kApiVersion_1_1_2 = 10102;  // eRENDERDOC_API_Version_1_1_2

RenderDocApi* api = nullptr;
std::string target;   // the .rdc the user named
bool armed = false;   // capture_arm: the next frame is captured
bool taken = false;   // the one capture is made
uint32_t before = 0;  // captures RenderDoc had written before this one

// RenderDoc's device handle for Vulkan: the dispatch table pointer inside the instance handle
// (RENDERDOC_DEVICEPOINTER_FROM_VKINSTANCE).
void* device_pointer(VkInstance instance) { return *reinterpret_cast<void**>(instance); }
}  // namespace

void capture_load(const std::string& path) {
  if (api) throw Error("--capture: given twice");
  fs::path out(path);
  if (out.extension() != ".rdc") throw Error(fmt::format("--capture: {}: the file name must end in .rdc", path));
  fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(fmt::format("--capture: {}: no folder {}", path, dir.string()));
  // RenderDoc's layer is an implicit one that this variable turns on; it must be set before the
  // library is loaded and the instance made. Its log goes beside the capture, not to /tmp.
  setenv("ENABLE_VULKAN_RENDERDOC_CAPTURE", "1", 1);
  setenv("RENDERDOC_DEBUG_LOG_FILE", (dir / (out.stem().string() + ".log")).c_str(), 1);
  void* library = dlopen("librenderdoc.so", RTLD_NOW | RTLD_NOLOAD);
  if (!library) library = dlopen("librenderdoc.so", RTLD_NOW);
  if (!library)
    throw Error(fmt::format(
        "--capture: librenderdoc.so cannot be loaded ({}); install RenderDoc (Debian: librenderdoc)", dlerror()));
  using GetApi = int (*)(int version, void** table);
  auto get_api = reinterpret_cast<GetApi>(dlsym(library, "RENDERDOC_GetAPI"));
  void* table = nullptr;
  if (!get_api || get_api(kApiVersion_1_1_2, &table) != 1 || !table)
    throw Error("--capture: librenderdoc.so gives no in-application API 1.1.2");
  api = static_cast<RenderDocApi*>(table);
  int major = 0, minor = 0, patch = 0;
  api->get_api_version(&major, &minor, &patch);
  if (major != 1 || minor < 1)
    throw Error(fmt::format("--capture: RenderDoc API {}.{}: 1.1 or later is needed", major, minor));
  target = path;
  // RenderDoc names its files TEMPLATE_frameN.rdc; they are made in the user's folder and renamed.
  api->set_capture_file_path_template((dir / (out.stem().string() + ".partial")).c_str());
}

void capture_arm() { armed = api && !taken; }

bool capture_begin(VkInstance instance) {
  if (!armed) return false;
  armed = false;
  taken = true;
  before = api->get_num_captures();
  api->start_frame_capture(device_pointer(instance), nullptr);
  return true;
}

void capture_end(VkInstance instance) {
  if (!api->end_frame_capture(device_pointer(instance), nullptr) || api->get_num_captures() <= before)
    throw Error(fmt::format("--capture: {}: RenderDoc captured no frame (see its log beside it)", target));
  uint32_t length = 0;
  api->get_capture(before, nullptr, &length, nullptr);
  std::vector<char> written(length + 1, '\0');
  api->get_capture(before, written.data(), &length, nullptr);
  std::error_code ec;
  fs::rename(written.data(), target, ec);
  if (ec)
    throw Error(
        fmt::format("--capture: {}: cannot move RenderDoc's {} there: {}", target, written.data(), ec.message()));
}

}  // namespace slc
