// The proxy polytope that splatting and clustered shading rasterize for each VPL's volume.
#pragma once
#include <glm/glm.hpp>
#include <vector>

namespace slc {

// An icosahedron split SUBDIVISIONS times, scaled so that every face plane lies at distance
// >= 1 + MARGIN from the centre: it circumscribes the unit sphere, so its image under a VPL's
// affine map circumscribes the VPL's sphere or spheroid. A triangle list (3 vertices a face),
// wound counter-clockwise seen from outside.
std::vector<glm::dvec3> proxy_mesh(int subdivisions, double margin);

} // namespace slc
