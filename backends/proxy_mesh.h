// The proxy polytope that splatting and clustered shading rasterize for each VPL's volume.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

namespace slc {

// An icosahedron split SUBDIVISIONS times (20 4^s faces, 10 4^s + 2 vertices), scaled so that
// every face plane lies at distance >= 1 + MARGIN from the centre: it circumscribes the unit
// sphere, so its image under a VPL's affine map circumscribes the VPL's sphere or ellipsoid.
// Indexed triangles, wound counter-clockwise seen from outside.
struct ProxyMesh {
  std::vector<glm::dvec3> vertices;
  std::vector<uint32_t> indices;  // 3 per face
};
ProxyMesh proxy_mesh(int subdivisions, double margin);

// The same faces as a triangle list (3 vertices a face).
std::vector<glm::dvec3> proxy_triangles(int subdivisions, double margin);

}  // namespace slc
