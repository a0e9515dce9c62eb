#pragma once
#include "backend.h"

namespace slc {
// No culling. EXACT: the reference VPL sum; otherwise the unculled stochastic estimate,
// the oracle every culling backend is tested against.
std::unique_ptr<Backend> create_vpl_sum(Device& device, const FrameLayout& layout, bool exact);
}  // namespace slc
