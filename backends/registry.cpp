#include "backend.h"
#include "error.h"
#include "reference/vpl_sum.h"

#include <fmt/core.h>

namespace slc {

std::vector<std::string> backend_names() { return {"reference", "unculled"}; }

std::unique_ptr<Backend> create_backend(Device& device, const std::string& name, const FrameLayout& layout,
                                        const BackendOptions&) {
  if (name == "reference") return create_vpl_sum(device, layout, true);
  if (name == "unculled") return create_vpl_sum(device, layout, false);
  std::string known;
  for (auto& n : backend_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error(fmt::format("--backend: {}: unknown backend (known: {})", name, known));
}

} // namespace slc
