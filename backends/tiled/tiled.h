#pragma once
#include "backend.h"

namespace slc {
// Compute tiled culling with bounding ellipsoids on Modified Half-Z (shaders/tiled/tile_cull.comp).
// BATCH: VPLs culled into the shared-memory light lists at a time, a multiple of 32 (0: 2048,
// or what the device's shared memory holds); tests pass a small one to force many batches.
// OPTIONS: resolved (backend_options).
extern const std::vector<Parameter> kTiledParameters;  // tile
std::unique_ptr<Backend> create_tiled(Device& device, const FrameLayout& layout, const BackendOptions& options,
                                      uint32_t batch = 0);

}  // namespace slc
