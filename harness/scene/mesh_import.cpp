#include "mesh_import.h"
#include "primitives.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cstdlib>
#include <map>

namespace slc::scene_detail {

namespace fs = std::filesystem;

// Next to the scene file first, then in the asset folder (ASSETS, or $SLC_ASSETS if empty):
// DIR/name, or DIR/<file name> when DIR is the asset's own folder (--assets .../sponza).
// SOURCE (the mesh's "source" text) says where to get a missing file.
static fs::path find_mesh_file(const Node& f, const fs::path& scene_dir, std::string assets,
                               const std::string& source) {
  fs::path name = f.string();
  std::string hint = source.empty() ? "" : " It is " + source + ".";
  if (name.is_absolute()) {
    if (!fs::is_regular_file(name)) f.fail(f.v.dump() + " not found." + hint);
    return name;
  }
  if (assets.empty() && std::getenv("SLC_ASSETS")) assets = std::getenv("SLC_ASSETS");
  std::string looked = (scene_dir / name).string();
  if (fs::is_regular_file(scene_dir / name)) return scene_dir / name;
  if (!assets.empty()) {
    for (const fs::path& p : {fs::path(assets) / name, fs::path(assets) / name.filename()})
      if (fs::is_regular_file(p)) return p;
    looked += " and " + (fs::path(assets) / name).string();
  } else {
    looked += " (no asset folder is set)";
  }
  f.fail(f.v.dump() + " not found; looked for " + looked +
         ". Assets such as sponza and bunny come from the asset folder given by --assets DIR "
         "or the SLC_ASSETS environment variable (DIR holds " +
         name.string() + "; assets are never part of the project)." + hint);
}

static std::string names_of(const std::vector<Material>& materials) {
  std::string names;
  for (const Material& x : materials) names += (names.empty() ? "" : ", ") + x.name;
  return names;
}

float material_index(const Node& n, const std::vector<Material>& materials) {
  std::string name = n.string();
  auto it = std::find_if(materials.begin(), materials.end(), [&](const Material& x) { return x.name == name; });
  if (it == materials.end()) n.fail(n.v.dump() + " is not in materials (" + names_of(materials) + ")");
  return float(it - materials.begin());
}

// A mesh file's triangles. The scene material of each: the mesh's "material", or, with
// "materials", the entry for the file's own material name, else the "*" entry.
std::vector<Vertex> mesh_file(const Node& m, const std::vector<Material>& materials, const fs::path& scene_dir,
                              const std::string& assets) {
  Node f = m.at("file");
  auto given_map = m.get("materials");
  auto given_one = m.get("material");
  if (given_map && given_one)
    given_one->fail(
        "give either material (one for the whole file) or materials (a map from "
        "the file's material names), not both");
  std::map<std::string, float> map;
  std::optional<float> single, rest;
  if (given_map) {
    Node mm = *given_map;
    if (!mm.v.is_object() || mm.v.empty())
      mm.fail(mm.v.dump() +
              " must be an object from the file's material names (or \"*\" for "
              "the rest) to scene materials");
    for (auto& [key, value] : mm.v.items()) {
      float index = material_index(mm.child(value, key), materials);
      if (key == "*")
        rest = index;
      else
        map[key] = index;
    }
  } else {
    single = material_index(m.at("material"), materials);
  }
  std::string source = m.get("source") ? m.at("source").string() : "";
  fs::path path = find_mesh_file(f, scene_dir, assets, source);
  Assimp::Importer importer;
  const aiScene* ai = importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                                                           aiProcess_JoinIdenticalVertices |
                                                           aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!ai || (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    f.fail(f.v.dump() + ": assimp cannot read " + path.string() + ": " + importer.GetErrorString());

  // The file's material names; a map entry for a name the file lacks is a typo.
  std::vector<std::string> file_names(ai->mNumMaterials);
  std::string listed;
  for (unsigned i = 0; i < ai->mNumMaterials; ++i) {
    file_names[i] = ai->mMaterials[i]->GetName().C_Str();
    listed += (listed.empty() ? "" : ", ") + file_names[i];
  }
  for (auto& [key, index] : map)
    if (std::find(file_names.begin(), file_names.end(), key) == file_names.end())
      given_map->child(given_map->v[key], key)
          .fail("\"" + key + "\" is not a material of " + path.filename().string() + " (it has: " + listed + ")");
  auto scene_material = [&](const aiMesh* mesh) {
    if (single) return *single;
    const std::string& name =
        mesh->mMaterialIndex < file_names.size() ? file_names[mesh->mMaterialIndex] : std::string();
    if (auto it = map.find(name); it != map.end()) return it->second;
    if (!rest)
      given_map->fail("has no entry for \"" + name + "\", a material of " + path.filename().string() +
                      ", and no \"*\" entry for the rest");
    return *rest;
  };

  std::vector<Vertex> out;
  for (unsigned i = 0; i < ai->mNumMeshes; ++i) {
    const aiMesh* mesh = ai->mMeshes[i];
    float material = scene_material(mesh);
    for (unsigned k = 0; k < mesh->mNumFaces; ++k) {
      const aiFace& face = mesh->mFaces[k];
      if (face.mNumIndices != 3) continue;  // points and lines left over from triangulation
      glm::vec3 p[3], n[3];
      for (int c = 0; c < 3; ++c) {
        const aiVector3D& v = mesh->mVertices[face.mIndices[c]];
        p[c] = {v.x, v.y, v.z};
        if (mesh->mNormals) {
          const aiVector3D& a = mesh->mNormals[face.mIndices[c]];
          n[c] = {a.x, a.y, a.z};
        }
      }
      glm::vec3 geometric = glm::cross(p[1] - p[0], p[2] - p[0]);
      if (!(glm::length(geometric) > 0)) continue;  // zero area: no light, and no normal
      for (int c = 0; c < 3; ++c) {
        // Smoothing can leave zero or NaN normals at degenerate neighbourhoods.
        if (!(glm::length(n[c]) > 0)) n[c] = geometric;
        add(out, p[c], glm::normalize(n[c]), material);
      }
    }
  }
  if (out.empty()) f.fail(f.v.dump() + ": " + path.string() + " has no triangles");
  return out;
}

// Normals go through the inverse transpose; a mirroring transform reverses the winding, so two
// vertices swap to keep it counter-clockwise from the front.
void transform(std::vector<Vertex>& tris, const glm::mat4& m) {
  glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(m)));
  for (Vertex& v : tris) {
    v.pos = glm::vec3(m * glm::vec4(v.pos, 1));
    v.normal = glm::normalize(normal_matrix * v.normal);
  }
  if (glm::determinant(glm::mat3(m)) < 0)
    for (size_t i = 0; i < tris.size(); i += 3) std::swap(tris[i + 1], tris[i + 2]);
}

}  // namespace slc::scene_detail
