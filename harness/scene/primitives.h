// Tessellation of the scene file's built-in primitives (scenes/README.md): flat triangle lists,
// counter-clockwise seen from outside.
#pragma once
#include "scene_json.h"

namespace slc::scene_detail {

// Tessellation cap: 1024 x 1024 quads is 2M triangles, already far finer than any frame
// resolves; more only exhausts memory.
constexpr int kMaxSegments = 1024;

// One vertex of a triangle list.
inline void add(std::vector<Vertex>& out, glm::vec3 p, glm::vec3 n, float material) {
  out.push_back({p, material, n, 0});
}

std::vector<Vertex> quad(const Node& m, float material);
std::vector<Vertex> box(float material);
std::vector<Vertex> sphere(const Node& m, float material);
std::vector<Vertex> torus(const Node& m, float material);

}  // namespace slc::scene_detail
