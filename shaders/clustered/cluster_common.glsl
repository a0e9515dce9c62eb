// Froxel grid of the clustered backend [Ortegren16]: per interleave sub-image, screen tiles of
// T x T sub-image pixels times exponential depth slices between the camera's near and far planes.
// A subset's VPLs are culled and shaded in batches of B; each cluster holds one bit mask over the
// batch (B / 32 words), so its list is ordered by construction and cannot overflow.
#ifndef SLC_CLUSTER_GLSL
#define SLC_CLUSTER_GLSL
#include "common.glsl"

// Relative widening of every depth bound before it becomes a slice: covers the float error of the
// plane evaluation and of the shading point's view depth, so slice(bound) brackets slice(point).
const float CLUSTER_DEPTH_MARGIN = 1e-4;

// Mirrors ClusterPush in backends/clustered/clustered.cpp.
struct ClusterPush {
  uvec4 grid;      // x tiles_x, y tiles_y (per sub-image), z slices, w tile side in sub-image pixels
  uvec4 batch;     // x rank in its subset of the batch's first VPL, y batch size B, z words B / 32, w subsets N^2
  uvec4 draw;      // x subset (raster draw; cluster_cull: the band's first), y proxy triangles, z 1 on the first batch, w 1 on the last
  vec4 viewport;   // raster draw: the subset's viewport (x, y, width, height) in tile pixels
  uvec4 rows;      // shading: x first, y end shading row of this band (a long pass is split, clustered.cpp)
};

// Slice k holds view depths near (far/near)^(k/S) .. near (far/near)^((k+1)/S); depths outside
// [near, far] clamp to the first and last slice. Monotone in z, so slice(lo) <= slice(z) <= slice(hi).
// A NaN depth lands in slice 0: callers of an upper bound check for NaN themselves.
uint depth_slice(float z, vec4 proj, uint slices) {
  if (!(z > proj.z)) return 0u;
  if (!(z < proj.w)) return slices - 1u;
  float k = floor(log(z / proj.z) / log(proj.w / proj.z) * float(slices));
  return min(uint(max(k, 0.0)), slices - 1u);
}

// Clusters are subset-major, then tile row, tile column, slice.
uint cluster_index(uint subset, uvec2 tile, uint k, uvec4 grid) {
  return ((subset * grid.y + tile.y) * grid.x + tile.x) * grid.z + k;
}

#endif
