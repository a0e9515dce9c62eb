// Every backend registers itself here in one line: its name, its factory, and the check of its
// own options (run before any GPU work). A new backend is its folder plus one line.
#include "backend.h"
#include "error.h"
#include "reference/vpl_sum.h"
#include "clustered/clustered.h"
#include "tiled/tiled.h"
#include "splatting/splatting.h"

#include <fmt/core.h>

namespace slc {

namespace {
using Factory = std::unique_ptr<Backend> (*)(Device&, const FrameLayout&, const BackendOptions&);
struct Registered {
  const char* name;
  Factory create;
  void (*check)(const BackendOptions&);  // null: no options of its own
};
const Registered kBackends[] = {
    {"reference", [](Device& d, const FrameLayout& l, const BackendOptions&) { return create_vpl_sum(d, l, true); }},
    {"unculled", [](Device& d, const FrameLayout& l, const BackendOptions&) { return create_vpl_sum(d, l, false); }},
    {"tiled", [](Device& d, const FrameLayout& l, const BackendOptions& o) { return create_tiled(d, l, o); },
     check_tiled_options},
    {"splatting", create_splatting},
    {"clustered", [](Device& d, const FrameLayout& l, const BackendOptions& o) { return create_clustered(d, l, o); },
     check_clustered_options},
};

const Registered& registered(const std::string& name) {
  for (const Registered& r : kBackends)
    if (name == r.name) return r;
  std::string list;
  for (const Registered& r : kBackends) list += (list.empty() ? "" : ", ") + std::string(r.name);
  throw Error(fmt::format("--backend: {}: unknown backend (known: {})", name, list));
}
}  // namespace

uint32_t default_tile(uint32_t interleave) { return interleave >= 8 ? 8 : 16; }

std::vector<std::string> backend_names() {
  std::vector<std::string> names;
  for (const Registered& r : kBackends) names.push_back(r.name);
  return names;
}

void check_backend(const std::string& name, const BackendOptions& options) {
  const Registered& r = registered(name);
  if (r.check) r.check(options);
}

std::unique_ptr<Backend> create_backend(Device& device, const std::string& name, const FrameLayout& layout,
                                        const BackendOptions& options) {
  check_backend(name, options);
  return registered(name).create(device, layout, options);
}

} // namespace slc
