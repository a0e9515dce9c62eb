// Every backend registers itself here in one line: its name, its factory and its own parameters
// (rows of the parameter table, declared beside its code). A new backend is its folder plus one line.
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
  const std::vector<Parameter>* parameters = nullptr;  // null: none of its own
  const char* kind = "culling";                        // see backends_json()
};
const Registered kBackends[] = {
    {"reference", [](Device& d, const FrameLayout& l, const BackendOptions&) { return create_vpl_sum(d, l, true); },
     nullptr, "exact"},
    {"unculled", [](Device& d, const FrameLayout& l, const BackendOptions&) { return create_vpl_sum(d, l, false); },
     nullptr, "unculled"},
    {"tiled", [](Device& d, const FrameLayout& l, const BackendOptions& o) { return create_tiled(d, l, o); },
     &kTiledParameters},
    {"splatting", create_splatting},
    {"clustered", [](Device& d, const FrameLayout& l, const BackendOptions& o) { return create_clustered(d, l, o); },
     &kClusteredParameters},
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

nlohmann::json resolve_tile(const nlohmann::json& side, const FrameLayout& layout) {
  return side == 0 ? nlohmann::json(default_tile(layout.interleave)) : side;
}

std::vector<std::string> backend_names() {
  std::vector<std::string> names;
  for (const Registered& r : kBackends) names.push_back(r.name);
  return names;
}

void check_backend(const std::string& name) { registered(name); }

nlohmann::json backends_json() {
  nlohmann::json out = nlohmann::json::array();
  for (const Registered& r : kBackends) {
    // defaults: each own parameter recorded as given, and its default (a resolved one, such as a
    // tile side, is recorded as resolved): the report names a method by those that differ.
    nlohmann::json keys = nlohmann::json::array(), defaults = nlohmann::json::object();
    if (r.parameters)
      for (const Parameter& p : *r.parameters) {
        keys.push_back(p.key);
        if (!p.resolve) defaults[p.key] = p.fallback;
      }
    out.push_back({{"name", r.name}, {"kind", r.kind}, {"parameters", keys}, {"defaults", defaults}});
  }
  return out;
}

const std::vector<Parameter>& backend_parameters() {
  static const std::vector<Parameter> rows = [] {
    std::vector<Parameter> all;
    for (const Registered& r : kBackends)
      if (r.parameters) all.insert(all.end(), r.parameters->begin(), r.parameters->end());
    return all;
  }();
  return rows;
}

BackendOptions backend_options(const BackendOptions& given, const FrameLayout& layout) {
  BackendOptions out = BackendOptions::object();
  for (const Parameter& p : backend_parameters()) {
    bool has = given.is_object() && given.contains(p.key);
    nlohmann::json value = has ? checked(p, given[p.key], p.flag) : p.fallback;
    out[p.key] = p.resolve ? p.resolve(value, layout) : value;
  }
  if (given.is_object())
    for (auto& [key, value] : given.items())
      if (!out.contains(key)) throw Error(fmt::format("backend option {}: unknown (see slcbench parameters)", key));
  return out;
}

std::unique_ptr<Backend> create_backend(Device& device, const std::string& name, const FrameLayout& layout,
                                        const BackendOptions& options) {
  return registered(name).create(device, layout, options);
}

}  // namespace slc
