#include "proxy_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace slc {

std::vector<glm::dvec3> proxy_mesh(int subdivisions, double margin) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<glm::dvec3> v{{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                            {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  const int faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                            {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                            {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  using Tri = std::array<glm::dvec3, 3>;
  std::vector<Tri> tris;
  for (auto& f : faces) tris.push_back({glm::normalize(v[f[0]]), glm::normalize(v[f[1]]), glm::normalize(v[f[2]])});
  for (int level = 0; level < subdivisions; ++level) {
    std::vector<Tri> finer;
    for (auto& [a, b, c] : tris) {
      glm::dvec3 ab = glm::normalize(a + b), bc = glm::normalize(b + c), ca = glm::normalize(c + a);
      finer.insert(finer.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
    }
    tris = std::move(finer);
  }
  // The vertices lie on the unit sphere, so the faces are inside it: scale until the nearest
  // face plane clears it by the margin. Outward winding, whatever the table's order.
  double nearest = 1;
  for (auto& tri : tris) {
    glm::dvec3 n = glm::cross(tri[1] - tri[0], tri[2] - tri[0]);
    if (glm::dot(n, tri[0] + tri[1] + tri[2]) < 0) std::swap(tri[1], tri[2]), n = -n;
    nearest = std::min(nearest, glm::dot(glm::normalize(n), tri[0]));
  }
  double scale = (1 + margin) / nearest;
  std::vector<glm::dvec3> mesh;
  for (auto& tri : tris)
    for (auto& p : tri) mesh.push_back(p * scale);
  return mesh;
}

} // namespace slc
