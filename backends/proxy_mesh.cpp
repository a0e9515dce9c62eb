#include "proxy_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

namespace slc {

ProxyMesh proxy_mesh(int subdivisions, double margin) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  ProxyMesh m;
  for (glm::dvec3 p : {glm::dvec3{-1, t, 0},
                       {1, t, 0},
                       {-1, -t, 0},
                       {1, -t, 0},
                       {0, -1, t},
                       {0, 1, t},
                       {0, -1, -t},
                       {0, 1, -t},
                       {t, 0, -1},
                       {t, 0, 1},
                       {-t, 0, -1},
                       {-t, 0, 1}})
    m.vertices.push_back(glm::normalize(p));
  m.indices = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,  11, 10, 2,  10, 7, 6, 7, 1, 8,
               3, 9,  4, 3, 4, 2, 3, 2, 6, 3, 6, 8,  3, 8,  9,  4, 9, 5, 2, 4,  11, 6,  2,  10, 8,  6, 7, 9, 8, 1};
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoints;  // per edge, shared by its two faces
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto [it, added] = midpoints.try_emplace({std::min(a, b), std::max(a, b)}, uint32_t(m.vertices.size()));
      if (added) m.vertices.push_back(glm::normalize(m.vertices[a] + m.vertices[b]));
      return it->second;
    };
    std::vector<uint32_t> finer;
    for (size_t i = 0; i < m.indices.size(); i += 3) {
      uint32_t a = m.indices[i], b = m.indices[i + 1], c = m.indices[i + 2];
      uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      finer.insert(finer.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    m.indices = std::move(finer);
  }
  // The vertices lie on the unit sphere, so the faces are inside it: scale until the nearest
  // face plane clears it by the margin. Outward winding, whatever the table's order.
  double nearest = 1;
  for (size_t i = 0; i < m.indices.size(); i += 3) {
    glm::dvec3 a = m.vertices[m.indices[i]], b = m.vertices[m.indices[i + 1]], c = m.vertices[m.indices[i + 2]];
    glm::dvec3 n = glm::cross(b - a, c - a);
    if (glm::dot(n, a + b + c) < 0) std::swap(m.indices[i + 1], m.indices[i + 2]), n = -n;
    nearest = std::min(nearest, glm::dot(glm::normalize(n), a));
  }
  for (glm::dvec3& p : m.vertices) p *= (1 + margin) / nearest;
  return m;
}

std::vector<glm::dvec3> proxy_triangles(int subdivisions, double margin) {
  ProxyMesh m = proxy_mesh(subdivisions, margin);
  std::vector<glm::dvec3> tris;
  for (uint32_t i : m.indices) tris.push_back(m.vertices[i]);
  return tris;
}

}  // namespace slc
