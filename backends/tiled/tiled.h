#pragma once
#include "backend.h"

namespace slc {
// Compute tiled culling with bounding ellipsoids on Modified Half-Z (shaders/tile_cull.comp).
// BATCH: VPLs culled into the shared-memory light lists at a time, a multiple of 32 (0: 2048,
// or what the device's shared memory holds); tests pass a small one to force many batches.
// Throws slc::Error on a bad --tile: before any work, and again when the backend is made.
void check_tiled_options(const BackendOptions& options);
std::unique_ptr<Backend> create_tiled(Device& device, const FrameLayout& layout, const BackendOptions& options,
                                      uint32_t batch = 0);

}
