#include "backend.h"
#include "error.h"
#include "reference/vpl_sum.h"
#include "clustered/clustered.h"
#include "tiled/tiled.h"
#include "splatting/splatting.h"

#include <algorithm>
#include <fmt/core.h>

namespace slc {

std::vector<std::string> backend_names() { return {"reference", "unculled", "tiled", "splatting", "clustered"}; }

void check_backend(const std::string& name, const BackendOptions& options) {
  auto known = backend_names();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    std::string list;
    for (auto& n : known) list += (list.empty() ? "" : ", ") + n;
    throw Error(fmt::format("--backend: {}: unknown backend (known: {})", name, list));
  }
  if (name == "tiled") check_tiled_options(options);
  if (name == "clustered") check_clustered_options(options);
}

std::unique_ptr<Backend> create_backend(Device& device, const std::string& name, const FrameLayout& layout,
                                        const BackendOptions& options) {
  check_backend(name, options);
  if (name == "reference") return create_vpl_sum(device, layout, true);
  if (name == "unculled") return create_vpl_sum(device, layout, false);
  if (name == "tiled") return create_tiled(device, layout, options);
  if (name == "splatting") return create_splatting(device, layout, options);
  return create_clustered(device, layout, options);
}

} // namespace slc
