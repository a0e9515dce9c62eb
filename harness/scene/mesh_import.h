// Mesh files of a scene (OBJ, PLY... through assimp): found next to the scene or in the asset
// folder, their materials mapped to the scene's, and placed by an affine transform.
#pragma once
#include "scene_json.h"

#include <filesystem>
#include <glm/glm.hpp>

namespace slc::scene_detail {

// The scene material named by N (a string), as the float index a vertex carries.
float material_index(const Node& n, const std::vector<Material>& materials);
std::vector<Vertex> mesh_file(const Node& m, const std::vector<Material>& materials,
                              const std::filesystem::path& scene_dir, const std::string& assets);
// Normals go through the inverse transpose; a mirroring transform keeps the winding.
void transform(std::vector<Vertex>& tris, const glm::mat4& m);

}  // namespace slc::scene_detail
