#pragma once
#include "backend.h"

#include <glm/glm.hpp>
#include <vector>

namespace slc {
// Splatting [Dachsbacher06]: each VPL's bounding volume drawn as an instanced proxy mesh into
// its subset's sub-image; the fragment shader runs the exact test and blends c~ additively.
std::unique_ptr<Backend> create_splatting(Device& device, const FrameLayout& layout, const BackendOptions& options);

// The proxy mesh the vertex shader instances: indexed triangles over vertices (xyz, w 1),
// counter-clockwise seen from outside, every face plane at distance >= 1 from the origin, so it
// contains the unit sphere.
struct SplatProxy {
  std::vector<glm::vec4> vertices;
  std::vector<uint32_t> indices;  // 3 per face
};
SplatProxy splat_proxy_mesh();
}  // namespace slc
