// The tiles of a rendered frame, as tile_cull.comp walks them, for the CPU recounts of its lists
// (test_tiled, test_tile_culling).
#pragma once
#include "backend.h"
#include "tiles.h"
#include "vk.h"

#include <vector>

namespace slc::test {

// A tile of a rendered frame in shading layout, as tile_cull.comp walks them: sub-image SUB, its
// pixels ORIGIN..LAST (sub-image coordinates, inclusive), and the shading-layout indices and depth
// range of those with geometry.
struct FrameTile {
  glm::uvec2 sub, origin, last;
  std::vector<size_t> pixels;
  float z_min = INFINITY, z_max = 0;
};

// The TILE x TILE tiles of each of the N x N sub-images of L, those with geometry.
inline std::vector<FrameTile> frame_tiles(const FrameLayout& l, const std::vector<gpu::GSample>& samples, uint32_t tile,
                                          uint32_t n) {
  std::vector<FrameTile> out;
  uint32_t tiles_x = groups(l.sub_width, tile), tiles_y = groups(l.sub_height, tile);
  for (uint32_t gy = 0; gy < tiles_y * n; ++gy)
    for (uint32_t gx = 0; gx < tiles_x * n; ++gx) {
      FrameTile t;
      t.sub = glm::uvec2(gx / tiles_x, gy / tiles_y), t.origin = glm::uvec2(gx % tiles_x, gy % tiles_y) * tile;
      t.last = glm::min(t.origin + tile, glm::uvec2(l.sub_width, l.sub_height)) - 1u;
      for (uint32_t y = t.origin.y; y <= t.last.y; ++y)
        for (uint32_t x = t.origin.x; x <= t.last.x; ++x) {
          size_t i = size_t(t.sub.y * l.sub_height + y) * l.shading_width + t.sub.x * l.sub_width + x;
          float d = samples[i].pos_depth.w;
          if (!(d > 0)) continue;
          t.pixels.push_back(i);
          t.z_min = std::min(t.z_min, d), t.z_max = std::max(t.z_max, d);
        }
      if (!t.pixels.empty()) out.push_back(std::move(t));
    }
  return out;
}

}  // namespace slc::test
