#include "backend.h"
#include "error.h"
#include "reference/vpl_sum.h"
#include "clustered/clustered.h"
#include "tiled/tiled.h"
#include "splatting/splatting.h"

#include <fmt/core.h>

namespace slc {

std::vector<std::string> backend_names() { return {"reference", "unculled", "tiled", "splatting", "clustered"}; }

std::unique_ptr<Backend> create_backend(Device& device, const std::string& name, const FrameLayout& layout,
                                        const BackendOptions& options) {
  if (name == "reference") return create_vpl_sum(device, layout, true);
  if (name == "unculled") return create_vpl_sum(device, layout, false);
  if (name == "tiled") return create_tiled(device, layout, options);
  if (name == "splatting") return create_splatting(device, layout, options);
  if (name == "clustered") return create_clustered(device, layout, options);
  std::string known;
  for (auto& n : backend_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error(fmt::format("--backend: {}: unknown backend (known: {})", name, known));
}

} // namespace slc
