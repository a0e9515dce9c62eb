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

// The tile side (sub-image pixels) when --tile is 0, for interleave N, chosen by measurement
// (lavapipe, CPU seconds of whole runs): at N = 8 tiles of 8 beat 16 by 15-20% at 640x360 (RSM
// 128, both scenes), and at 1920x1080 (RSM 256, glossy-ring) tiles of 4 / 8 / 16 took 11.7 / 8.5 /
// 9.5 s; at N = 1 tiles of 16 are as fast as 8 and faster than 32.
uint32_t default_tile(uint32_t interleave);
}
