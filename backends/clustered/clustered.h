#pragma once
#include "backend.h"

namespace slc {

// Clustered shading with conservative rasterization [Ortegren16]: VPL proxies rasterized at tile
// resolution mark each tile's nearest and farthest slice (cluster_assign raster), or a compute pass
// tests each volume against the froxels its depth extent reaches (compute, no rasterizer); each cluster holds a bit
// mask over a batch of its subset's VPLs (ordered by VPL index by construction); each pixel walks its cluster's mask,
// batch after batch. BATCH (a multiple of 32; 0: the largest whose masks fit the memory budget) is a test hook. Throws
// slc::Error on bad options or a device that cannot run it (conservative = ext without
// VK_EXT_conservative_rasterization, ...). OPTIONS: resolved (backend_options), as for cluster_grid.
extern const std::vector<Parameter> kClusteredParameters;  // cluster_tile, cluster_slices, cluster_assign, conservative
std::unique_ptr<Backend> create_clustered(Device& device, const FrameLayout& layout, const BackendOptions& options,
                                          uint32_t batch = 0);

// Froxel grid: per sub-image of the interleave pattern, tiles_x x tiles_y tiles x slices.
struct ClusterGrid {
  uint32_t tiles_x = 0, tiles_y = 0, slices = 0, subsets = 0;
  uint64_t clusters() const { return uint64_t(tiles_x) * tiles_y * slices * subsets; }
  // Index of cluster (subset, tile, slice k), as in shaders/clustered/cluster_common.glsl.
  uint64_t index(uint32_t subset, uint32_t tx, uint32_t ty, uint32_t k) const {
    return ((uint64_t(subset) * tiles_y + ty) * tiles_x + tx) * slices + k;
  }
};
ClusterGrid cluster_grid(const FrameLayout& layout, const BackendOptions& options);

// Test hook: every cluster's list for the last batch of the last frame of BACKEND (which must
// come from create_clustered), as the ranks of its VPLs in their subset, in list order: rank r of
// subset s is VPL counts[SLC_COUNT_SUBSETS + s] + r. Waits for the device.
std::vector<std::vector<uint32_t>> read_cluster_lists(Device& device, Backend& backend);

}  // namespace slc
