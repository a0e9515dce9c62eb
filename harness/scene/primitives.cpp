#include "primitives.h"

#include <glm/gtc/constants.hpp>

#include <cmath>

namespace slc::scene_detail {

// Two triangles (0,1,2), (0,2,3): counter-clockwise seen from N's side when the corners are.
static void add_quad(std::vector<Vertex>& out, const glm::vec3 c[4], glm::vec3 n, float material) {
  for (int i : {0, 1, 2, 0, 2, 3}) add(out, c[i], n, material);
}

std::vector<Vertex> quad(const Node& m, float material) {
  Node corners = m.at("corners");
  corners.array(4);
  glm::vec3 c[4];
  for (int i = 0; i < 4; ++i) c[i] = corners[i].vec3();
  // The cross product of the diagonals is twice the area along the winding normal.
  glm::vec3 area = glm::cross(c[2] - c[0], c[3] - c[1]);
  float size = std::max(glm::length(c[2] - c[0]), glm::length(c[3] - c[1]));
  corners.require(glm::length(area) > 1e-6f * size * size, "is degenerate (no area)");
  glm::vec3 n = glm::normalize(area);
  for (int i = 1; i < 4; ++i) corners.require(std::abs(glm::dot(c[i] - c[0], n)) <= 1e-4f * size, "is not planar");
  corners.require(
      glm::dot(glm::cross(c[1] - c[0], c[2] - c[0]), n) > 0 && glm::dot(glm::cross(c[2] - c[0], c[3] - c[0]), n) > 0,
      "is not convex");
  if (auto given = m.get("normal"))
    given->require(glm::dot(given->unit(), n) > 0.9999f,
                   "disagrees with the winding of corners, which gives " + show(n) +
                       ": list the corners counter-clockwise as seen from the front");
  std::vector<Vertex> out;
  add_quad(out, c, n, material);
  return out;
}

// The cube [-1,1]^3, outward normals.
std::vector<Vertex> box(float material) {
  std::vector<Vertex> out;
  for (int axis = 0; axis < 3; ++axis)
    for (float s : {1.0f, -1.0f}) {
      glm::vec3 n(0), u(0), v(0);
      n[axis] = s;
      u[(axis + 1) % 3] = 1;
      v[(axis + 2) % 3] = 1;
      if (s < 0) std::swap(u, v);  // keeps cross(u, v) = n, so the loop below stays CCW
      glm::vec3 c[4] = {n - u - v, n + u - v, n + u + v, n - u + v};
      add_quad(out, c, n, material);
    }
  return out;
}

// Latitude-longitude grid. Cell corners a, b (next longitude), c, d (next latitude, going
// down): cross(b - a, c - b) points outward, so (a,b,c) and (a,c,d) are CCW from outside.
std::vector<Vertex> sphere(const Node& m, float material) {
  glm::vec3 center = m.at("center").vec3();
  float radius = m.at("radius").positive();
  int segments = m.get("segments") ? m.at("segments").integer(3, kMaxSegments) : 32;
  int rings = std::max(2, segments / 2);
  auto normal = [&](int i, int j) {
    float theta = glm::pi<float>() * i / rings, phi = glm::two_pi<float>() * j / segments;
    return glm::vec3(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
  };
  std::vector<Vertex> out;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      glm::vec3 n[4] = {normal(i, j), normal(i, j + 1), normal(i + 1, j + 1), normal(i + 1, j)};
      // At the poles one of the two triangles has collapsed to a line.
      if (i != 0)
        for (int k : {0, 1, 2}) add(out, center + radius * n[k], n[k], material);
      if (i != rings - 1)
        for (int k : {0, 2, 3}) add(out, center + radius * n[k], n[k], material);
    }
  return out;
}

// Around the axis (u) and around the tube (v). With a = (u, v), b = (u, v + 1), c = (u + 1,
// v + 1), d = (u + 1, v): cross(b - a, c - b) points outward of the tube.
std::vector<Vertex> torus(const Node& m, float material) {
  glm::vec3 center = m.at("center").vec3();
  glm::vec3 y = m.at("axis").unit();
  float major = m.at("major_radius").positive();
  Node minor_node = m.at("minor_radius");
  float minor = minor_node.positive();
  minor_node.require(minor < major, "must be < major_radius (a torus cannot cross itself)");
  int segments = m.get("segments") ? m.at("segments").integer(3, kMaxSegments) : 64;
  int tube = m.get("tube_segments") ? m.at("tube_segments").integer(3, kMaxSegments) : 16;
  // Right-handed frame (x, y, z) with y the axis, so the winding above is kept.
  glm::vec3 z = glm::normalize(glm::cross(std::abs(y.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 0, 1), y));
  glm::vec3 x = glm::cross(y, z);
  auto at = [&](int i, int j, glm::vec3& n) {
    float u = glm::two_pi<float>() * i / segments, v = glm::two_pi<float>() * j / tube;
    glm::vec3 radial = std::cos(u) * x + std::sin(u) * z;
    n = std::cos(v) * radial + std::sin(v) * y;
    return center + major * radial + minor * n;
  };
  std::vector<Vertex> out;
  for (int i = 0; i < segments; ++i)
    for (int j = 0; j < tube; ++j) {
      glm::vec3 p[4], n[4];
      p[0] = at(i, j, n[0]);
      p[1] = at(i, j + 1, n[1]);
      p[2] = at(i + 1, j + 1, n[2]);
      p[3] = at(i + 1, j, n[3]);
      for (int k : {0, 1, 2, 0, 2, 3}) add(out, p[k], n[k], material);
    }
  return out;
}

}  // namespace slc::scene_detail
