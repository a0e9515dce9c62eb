// Scene loader: a JSON file (scenes/README.md) becomes one flat triangle list. Every bad input
// becomes one slc::Error that names the file, the field path and the offending value.
#include "scene.h"

#include "error.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <glm/gtc/constants.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cfloat>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace slc {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

// Tessellation cap of the built-in primitives: 1024 x 1024 quads is 2M triangles, already far
// finer than any frame resolves; more only exhausts memory.
constexpr int kMaxSegments = 1024;

std::string show(float x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

std::string show(glm::vec3 v) {
  std::string s = "[";  // appends only: GCC 12 warns falsely (-Wrestrict) on "[" + s
  s += show(v.x);
  s += ", ";
  s += show(v.y);
  s += ", ";
  s += show(v.z);
  s += ']';
  return s;
}

// A JSON value with its field path (e.g. meshes[2].radius), so every check can say where it is.
struct Node {
  const json& v;
  std::string path;
  const std::string& file;

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(file + ": " + (path.empty() ? "" : path + ": ") + what);
  }
  void require(bool ok, const std::string& rule) const {
    if (!ok) fail(v.dump() + " " + rule);
  }
  Node child(const json& value, const std::string& key) const {
    return {value, path.empty() ? key : path + "." + key, file};
  }
  Node operator[](size_t i) const { return {v[i], path + "[" + std::to_string(i) + "]", file}; }

  // Checks that this is an object whose keys are all in ALLOWED: a typo must not pass silently.
  void object(const std::vector<std::string_view>& allowed) const {
    if (!v.is_object()) fail(v.dump() + " must be an object");
    for (auto& [key, value] : v.items()) {
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      child(value, key).fail("unknown field (allowed here: " + list + ")");
    }
  }
  std::optional<Node> get(const char* key) const {
    auto it = v.find(key);
    if (it == v.end()) return std::nullopt;
    return child(*it, key);
  }
  Node at(const char* key) const {
    if (auto n = get(key)) return *n;
    child(v, key).fail("missing required field");
  }

  size_t array(size_t n) const {  // N = 0: any non-empty length
    if (!v.is_array()) fail(v.dump() + " must be an array");
    if (n && v.size() != n) fail(v.dump() + " must have " + std::to_string(n) + " elements");
    if (v.empty()) fail("[] must not be empty");
    return v.size();
  }
  float number() const {
    if (!v.is_number()) fail(v.dump() + " must be a finite number");
    double x = v.get<double>();
    if (!(std::abs(x) <= FLT_MAX)) fail(v.dump() + " is not a finite 32-bit float");
    return float(x);
  }
  float positive() const {
    float x = number();
    require(x > 0, "must be > 0");
    return x;
  }
  int integer(int min, int max = INT_MAX) const {
    if (!v.is_number_integer()) fail(v.dump() + " must be an integer");
    long long i = v.get<long long>();
    require(i >= min && i <= max, max == INT_MAX ? "must be an integer >= " + std::to_string(min)
                                                 : "must be an integer in [" + std::to_string(min) + ", " +
                                                       std::to_string(max) + "]");
    return int(i);
  }
  std::string string() const {
    if (!v.is_string()) fail(v.dump() + " must be a string");
    return v.get<std::string>();
  }
  glm::vec3 vec3() const {
    array(3);
    return {(*this)[0].number(), (*this)[1].number(), (*this)[2].number()};
  }
  glm::vec3 unit() const {
    glm::vec3 d = vec3();
    require(glm::length(d) > 0, "must not be zero");
    return glm::normalize(d);
  }
  glm::vec3 colour() const {  // reflectances: [0, 1] per channel, or energy is created
    array(3);
    glm::vec3 c;
    for (int i = 0; i < 3; ++i) {
      c[i] = (*this)[i].number();
      (*this)[i].require(c[i] >= 0 && c[i] <= 1, "must be in [0, 1]");
    }
    return c;
  }
  // 4x4 row-major, applied to column vectors; glm is column-major, hence m[col][row].
  glm::mat4 affine() const {
    array(4);
    glm::mat4 m;
    for (int r = 0; r < 4; ++r) {
      (*this)[r].array(4);
      for (int c = 0; c < 4; ++c) m[c][r] = (*this)[r][c].number();
    }
    (*this)[3].require(m[0][3] == 0 && m[1][3] == 0 && m[2][3] == 0 && m[3][3] == 1,
                       "must be [0, 0, 0, 1]: only affine transforms are allowed");
    require(glm::determinant(glm::mat3(m)) != 0, "is singular");
    return m;
  }
};

// Follows the field path while nlohmann parses, so that a parse error (including the overflow
// of 1e999, which JSON allows but a float cannot hold) can say which field it was in.
struct PathTracker : json::json_sax_t {
  struct Level {
    bool array;
    size_t index;
    std::string key;
  };
  std::vector<Level> levels;
  size_t position = 0;
  std::string message;

  std::string path() const {
    std::string p;
    for (const Level& l : levels) {  // appends only: GCC 12 warns falsely (-Wrestrict) on "[" + s
      if (l.array) {
        p += '[';
        p += std::to_string(l.index);
        p += ']';
      } else {
        if (!p.empty()) p += '.';
        p += l.key;
      }
    }
    return p;
  }
  bool value() {
    if (!levels.empty() && levels.back().array) ++levels.back().index;
    return true;
  }
  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(size_t) override {
    levels.push_back({false, 0, ""});
    return true;
  }
  bool key(string_t& k) override {
    levels.back().key = k;
    return true;
  }
  bool end_object() override {
    levels.pop_back();
    return value();
  }
  bool start_array(size_t) override {
    levels.push_back({true, 0, ""});
    return true;
  }
  bool end_array() override {
    levels.pop_back();
    return value();
  }
  bool parse_error(size_t pos, const std::string&, const nlohmann::detail::exception& e) override {
    position = pos;
    message = e.what();
    return false;
  }
};

[[noreturn]] void fail_parse(const std::string& file, const std::string& text) {
  PathTracker t;
  json::sax_parse(text, &t);
  // nlohmann's message is "[json.exception.parse_error.101] parse error at line L, column C:
  // why"; the id helps nobody and the position is written below, once.
  std::string why = t.message.substr(t.message.find("] ") + 2);
  if (size_t c = why.find("column "); c != std::string::npos)
    why = why.substr(why.find(": ", c) + 2);
  size_t line = 1, column = 0;
  for (size_t i = 0; i < std::min(t.position, text.size()); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 0;
    } else {
      ++column;
    }
  }
  std::string where = t.path().empty() ? "" : " in " + t.path();
  throw Error(file + ": bad JSON at line " + std::to_string(line) + ", column " +
              std::to_string(column) + where + ": " + why);
}

void add(std::vector<Vertex>& out, glm::vec3 p, glm::vec3 n, float material) {
  out.push_back({p, material, n, 0});
}

// Two triangles (0,1,2), (0,2,3): counter-clockwise seen from N's side when the corners are.
void add_quad(std::vector<Vertex>& out, const glm::vec3 c[4], glm::vec3 n, float material) {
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
  for (int i = 1; i < 4; ++i)
    corners.require(std::abs(glm::dot(c[i] - c[0], n)) <= 1e-4f * size, "is not planar");
  corners.require(glm::dot(glm::cross(c[1] - c[0], c[2] - c[0]), n) > 0 &&
                      glm::dot(glm::cross(c[2] - c[0], c[3] - c[0]), n) > 0,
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
    return glm::vec3(std::sin(theta) * std::cos(phi), std::cos(theta),
                     std::sin(theta) * std::sin(phi));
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
  glm::vec3 z = glm::normalize(glm::cross(std::abs(y.x) < 0.9f ? glm::vec3(1, 0, 0)
                                                                : glm::vec3(0, 0, 1), y));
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

// Next to the scene file first, then in the asset folder (ASSETS, or $SLC_ASSETS if empty):
// DIR/name, or DIR/<file name> when DIR is the asset's own folder (--assets .../sponza).
// SOURCE (the mesh's "source" text) says where to get a missing file.
fs::path find_mesh_file(const Node& f, const fs::path& scene_dir, std::string assets,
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
         "or the SLC_ASSETS environment variable (DIR holds " + name.string() +
         "; assets are never part of the project)." + hint);
}

std::string names_of(const std::vector<Material>& materials) {
  std::string names;
  for (const Material& x : materials) names += (names.empty() ? "" : ", ") + x.name;
  return names;
}

// The scene material named by N (a string), as the float index a vertex carries.
float material_index(const Node& n, const std::vector<Material>& materials) {
  std::string name = n.string();
  auto it = std::find_if(materials.begin(), materials.end(),
                         [&](const Material& x) { return x.name == name; });
  if (it == materials.end())
    n.fail(n.v.dump() + " is not in materials (" + names_of(materials) + ")");
  return float(it - materials.begin());
}

// A mesh file's triangles. The scene material of each: the mesh's "material", or, with
// "materials", the entry for the file's own material name, else the "*" entry.
std::vector<Vertex> mesh_file(const Node& m, const std::vector<Material>& materials,
                              const fs::path& scene_dir, const std::string& assets) {
  Node f = m.at("file");
  auto given_map = m.get("materials");
  auto given_one = m.get("material");
  if (given_map && given_one)
    given_one->fail("give either material (one for the whole file) or materials (a map from "
                    "the file's material names), not both");
  std::map<std::string, float> map;
  std::optional<float> single, rest;
  if (given_map) {
    Node mm = *given_map;
    if (!mm.v.is_object() || mm.v.empty())
      mm.fail(mm.v.dump() + " must be an object from the file's material names (or \"*\" for "
              "the rest) to scene materials");
    for (auto& [key, value] : mm.v.items()) {
      float index = material_index(mm.child(value, key), materials);
      if (key == "*") rest = index;
      else map[key] = index;
    }
  } else {
    single = material_index(m.at("material"), materials);
  }
  std::string source = m.get("source") ? m.at("source").string() : "";
  fs::path path = find_mesh_file(f, scene_dir, assets, source);
  Assimp::Importer importer;
  const aiScene* ai = importer.ReadFile(
      path.string(), aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                         aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices |
                         aiProcess_SortByPType);
  if (!ai || (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    f.fail(f.v.dump() + ": assimp cannot read " + path.string() + ": " +
           importer.GetErrorString());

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
          .fail("\"" + key + "\" is not a material of " + path.filename().string() + " (it has: " +
                listed + ")");
  auto scene_material = [&](const aiMesh* mesh) {
    if (single) return *single;
    const std::string& name = mesh->mMaterialIndex < file_names.size()
                                  ? file_names[mesh->mMaterialIndex] : std::string();
    if (auto it = map.find(name); it != map.end()) return it->second;
    if (!rest)
      given_map->fail("has no entry for \"" + name + "\", a material of " +
                      path.filename().string() + ", and no \"*\" entry for the rest");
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

Camera camera(const Node& n) {
  n.object({"origin", "target", "up", "fov_deg", "near", "far"});
  Camera c;
  c.origin = n.at("origin").vec3();
  Node target = n.at("target");
  c.target = target.vec3();
  target.require(c.target != c.origin, "must differ from origin");
  auto up = n.get("up");
  if (up) c.up = up->unit();
  glm::vec3 view = glm::normalize(c.target - c.origin);
  if (glm::length(glm::cross(c.up, view)) < 1e-3f)
    (up ? *up : n).fail("up " + show(c.up) + " is parallel to the view direction " + show(view));
  Node fov = n.at("fov_deg");
  c.fov_deg = fov.number();
  fov.require(c.fov_deg > 0 && c.fov_deg < 180, "must be in (0, 180)");
  auto near = n.get("near");
  if (near) c.near = near->positive();
  if (auto far = n.get("far")) {
    c.far = far->number();
    far->require(c.far > c.near, "must be > near (" + show(c.near) + ")");
  } else if (near) {
    near->require(c.near < c.far, "must be < far (" + show(c.far) + ", the default)");
  }
  return c;
}

SpotLight light(const Node& n) {
  n.object({"position", "direction", "intensity_rgb", "cutoff_deg", "beam_deg"});
  SpotLight l;
  l.position = n.at("position").vec3();
  l.direction = n.at("direction").unit();
  Node intensity = n.at("intensity_rgb");
  l.intensity = intensity.vec3();
  for (int i = 0; i < 3; ++i) intensity[i].require(l.intensity[i] >= 0, "must be >= 0");
  intensity.require(glm::length(l.intensity) > 0, "must not be all zero");
  Node cutoff = n.at("cutoff_deg");
  l.cutoff_deg = cutoff.number();
  // Beyond 89 degrees the cone is no longer a cone a shadow-map frustum can hold.
  cutoff.require(l.cutoff_deg > 0 && l.cutoff_deg <= 89, "must be in (0, 89]");
  Node beam = n.at("beam_deg");
  l.beam_deg = beam.number();
  // beam == cutoff would make the linear falloff divide by zero.
  beam.require(l.beam_deg >= 0 && l.beam_deg < l.cutoff_deg,
               "must be in [0, cutoff_deg) = [0, " + cutoff.v.dump() + ")");
  return l;
}

Material material(const Node& n, const std::string& name) {
  n.object({"diffuse", "specular_f0", "alpha"});
  Material m;
  m.name = name;
  m.diffuse = n.at("diffuse").colour();
  if (auto f0 = n.get("specular_f0")) m.f0 = f0->colour();
  if (auto alpha = n.get("alpha")) {
    m.alpha = alpha->number();
    alpha->require(m.alpha > 0 && m.alpha <= 1,
                   "must be in (0, 1]: the GGX bound needs D to decrease with angle, which "
                   "holds for alpha <= 1 only");
  }
  return m;
}

RenderSettings render(const Node& n) {
  n.object({"width", "height", "rsm", "interleave", "error_bound", "dmin"});
  RenderSettings r;
  if (auto v = n.get("width")) r.width = v->integer(1);
  if (auto v = n.get("height")) r.height = v->integer(1);
  if (auto v = n.get("rsm")) r.rsm = v->integer(1);
  if (auto v = n.get("interleave")) r.interleave = v->integer(1);
  if (auto v = n.get("error_bound")) r.error_bound = v->positive();
  if (auto v = n.get("dmin")) r.dmin = v->positive();
  return r;
}

// "effects": a non-empty list of distinct names from direct, diffuse, glossy.
std::vector<std::string> effects(const Node& n) {
  size_t count = n.array(0);
  std::vector<std::string> out;
  for (size_t i = 0; i < count; ++i) {
    std::string e = n[i].string();
    n[i].require(e == "direct" || e == "diffuse" || e == "glossy",
                 "is not an effect (direct, diffuse, glossy)");
    n[i].require(std::find(out.begin(), out.end(), e) == out.end(), "is listed twice");
    out.push_back(e);
  }
  return out;
}

std::vector<Vertex> mesh(const Node& m, const Scene& scene, const std::string& assets) {
  if (!m.v.is_object()) m.fail(m.v.dump() + " must be an object");
  std::string type = m.at("type").string();
  static const std::map<std::string, std::vector<std::string_view>> kTypeKeys = {
      {"quad", {"corners", "normal"}},
      {"box", {}},
      {"sphere", {"center", "radius", "segments"}},
      {"torus", {"center", "axis", "major_radius", "minor_radius", "segments", "tube_segments"}},
      {"mesh", {"file", "materials", "source"}}};
  auto type_keys = kTypeKeys.find(type);
  if (type_keys == kTypeKeys.end())
    m.at("type").fail(m.at("type").v.dump() + " is not a type (box, mesh, quad, sphere, torus)");
  std::vector<std::string_view> keys = {"type", "name", "material", "transform"};
  keys.insert(keys.end(), type_keys->second.begin(), type_keys->second.end());
  m.object(keys);
  if (auto name = m.get("name")) name->string();

  fs::path scene_dir = fs::absolute(scene.path).parent_path();
  if (type == "mesh") {  // one material, or a map from the file's own materials
    std::vector<Vertex> tris = mesh_file(m, scene.materials, scene_dir, assets);
    if (auto t = m.get("transform")) transform(tris, t->affine());
    return tris;
  }
  float index = material_index(m.at("material"), scene.materials);
  std::vector<Vertex> tris = type == "quad"     ? quad(m, index)
                             : type == "box"    ? box(index)
                             : type == "sphere" ? sphere(m, index)
                                                : torus(m, index);
  if (auto t = m.get("transform")) transform(tris, t->affine());
  return tris;
}

fs::path resolve(const std::string& name) {
  if (name.find('/') != std::string::npos || name.ends_with(".json")) {
    if (!fs::is_regular_file(name)) throw Error(name + ": scene file not found");
    return name;
  }
  fs::path dir = fs::path(SLC_SOURCE_DIR) / "scenes";
  fs::path file = dir / (name + ".json");
  if (fs::is_regular_file(file)) return file;
  std::vector<std::string> stems;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") stems.push_back(e.path().stem().string());
  std::sort(stems.begin(), stems.end());
  std::string names;
  for (const std::string& s : stems) names += " " + s;
  throw Error(name + ": no such built-in scene (" + file.string() + " not found); built-in:" +
              names + "; a path must contain '/' or end in .json");
}


// "animation": {"duration", "frame_step", "tracks": [...]}, read after the meshes (tracks name them).
const char* kTargets = "light.position, light.direction, camera.origin, camera.target, meshes[NAME].rotation, "
                       "meshes[NAME].translation";

Track track(const Node& n, const Scene& scene, float duration) {
  if (!n.v.is_object()) n.fail(n.v.dump() + " must be an object");
  Node target = n.at("target");
  Track t;
  t.name = target.string();
  using T = Track::Target;
  static const std::map<std::string, T> kFixed = {{"light.position", T::light_position},
                                                  {"light.direction", T::light_direction},
                                                  {"camera.origin", T::camera_origin},
                                                  {"camera.target", T::camera_target}};
  if (auto it = kFixed.find(t.name); it != kFixed.end()) {
    t.target = it->second;
  } else {
    size_t close = t.name.find(']');
    std::string property = close == std::string::npos ? "" : t.name.substr(close + 1);
    if (!t.name.starts_with("meshes[") || close == std::string::npos ||
        (property != ".rotation" && property != ".translation"))
      target.fail(target.v.dump() + " is not an animation target (" + kTargets + ")");
    t.target = property == ".rotation" ? T::mesh_rotation : T::mesh_translation;
    std::string mesh = t.name.substr(7, close - 7);
    std::string named;
    std::optional<size_t> found;
    for (size_t i = 0; i < scene.meshes.size(); ++i) {
      const std::string& m = scene.meshes[i].name;
      if (m.empty()) continue;
      named += (named.empty() ? "" : ", ") + m;
      if (m != mesh) continue;
      if (found)
        target.fail(target.v.dump() + ": meshes[" + std::to_string(*found) + "] and meshes[" + std::to_string(i) +
                    "] are both named \"" + mesh + "\"; an animated mesh needs a unique name");
      found = i;
    }
    if (!found)
      target.fail(target.v.dump() + ": no mesh is named \"" + mesh + "\" (named meshes: " +
                  (named.empty() ? "none; give the mesh a \"name\"" : named) + ")");
    t.mesh = *found;
  }
  bool rotation = t.target == T::mesh_rotation, direction = t.target == T::light_direction;
  if (rotation) n.object({"target", "interpolation", "keys", "axis", "pivot"});
  else n.object({"target", "interpolation", "keys"});
  if (auto i = n.get("interpolation")) {
    std::string name = i->string();
    i->require(name == "linear" || name == "smooth", "is not an interpolation (linear, smooth)");
    t.interpolation = name == "smooth" ? Interpolation::smooth : Interpolation::linear;
  }
  if (rotation) {
    t.axis = n.at("axis").unit();
    if (auto p = n.get("pivot")) {
      t.pivot = p->vec3();
    } else {  // the centre of the mesh's bounding box
      const MeshRange& m = scene.meshes[t.mesh];
      glm::vec3 lo = scene.vertices[m.first].pos, hi = lo;
      for (size_t i = m.first; i < m.first + m.count; ++i)
        lo = glm::min(lo, scene.vertices[i].pos), hi = glm::max(hi, scene.vertices[i].pos);
      t.pivot = 0.5f * (lo + hi);
    }
  }
  Node keys = n.at("keys");
  size_t count = keys.array(0);
  for (size_t i = 0; i < count; ++i) {
    Node key = keys[i];
    if (!key.v.is_array() || key.v.size() != 2)
      key.fail(key.v.dump() + " must be [time, value]");
    Node time = key[0], value = key[1];
    float k = time.number();
    time.require(k >= 0 && k <= duration, "must be in [0, duration] = [0, " + show(duration) + "]");
    if (i > 0)
      time.require(k > t.times.back(), "must be greater than the previous key's time (" + show(t.times.back()) +
                                           "): keys are sorted by time, without repeats");
    glm::vec3 v(0);
    if (rotation) {
      if (!value.v.is_number()) value.fail(value.v.dump() + " must be a number (degrees about axis)");
      v.x = value.number();
    } else if (direction) {
      v = value.unit();
      // Slerp between opposite directions has no defined path.
      if (i > 0)
        value.require(glm::dot(v, t.values.back()) > std::cos(glm::radians(179.0f)),
                      "is opposite the previous key's direction " + show(t.values.back()) +
                          ": the path between them is undefined; add a key between them");
    } else {
      v = value.vec3();
    }
    t.times.push_back(k);
    t.values.push_back(v);
  }
  return t;
}

Animation animation(const Node& n, const Scene& scene) {
  n.object({"duration", "frame_step", "tracks"});
  Animation a;
  a.duration = n.at("duration").positive();
  a.frame_step = n.at("frame_step").positive();
  Node tracks = n.at("tracks");
  size_t count = tracks.array(0);
  for (size_t i = 0; i < count; ++i) {
    Track t = track(tracks[i], scene, a.duration);
    for (size_t j = 0; j < a.tracks.size(); ++j)
      if (a.tracks[j].name == t.name)
        tracks[i].at("target").fail("\"" + t.name + "\" is animated twice (tracks[" + std::to_string(j) + "] and tracks[" +
                                    std::to_string(i) + "])");
    a.tracks.push_back(std::move(t));
  }
  return a;
}

float ease(Interpolation i, float u) { return i == Interpolation::smooth ? u * u * (3 - 2 * u) : u; }

glm::vec3 slerp_unit(glm::vec3 a, glm::vec3 b, float u) {
  float angle = std::acos(std::clamp(glm::dot(a, b), -1.0f, 1.0f));
  if (angle < 1e-4f) return glm::normalize(glm::mix(a, b, u));
  float s = std::sin(angle);
  return glm::normalize(a * (std::sin((1 - u) * angle) / s) + b * (std::sin(u * angle) / s));
}

void check_camera(const Scene& scene, const Camera& c, double t) {
  std::string at = scene.path + ": animation at t = " + show(float(t)) + ": ";
  if (!(glm::length(c.target - c.origin) > 0))
    throw Error(at + "camera.origin " + show(c.origin) + " equals camera.target");
  glm::vec3 view = glm::normalize(c.target - c.origin);
  if (glm::length(glm::cross(c.up, view)) < 1e-3f)
    throw Error(at + "camera.up " + show(c.up) + " is parallel to the view direction " + show(view));
}

} // namespace

glm::vec3 track_value(const Track& t, float time) {
  if (!(time > t.times.front())) return t.values.front();
  if (time >= t.times.back()) return t.values.back();
  size_t i = size_t(std::upper_bound(t.times.begin(), t.times.end(), time) - t.times.begin()) - 1;
  float u = ease(t.interpolation, (time - t.times[i]) / (t.times[i + 1] - t.times[i]));
  if (u <= 0) return t.values[i];
  if (t.target == Track::Target::light_direction) return slerp_unit(t.values[i], t.values[i + 1], u);
  return glm::mix(t.values[i], t.values[i + 1], u);
}

float animation_time(const Animation& a, double t) {
  double d = a.duration, w = std::fmod(t, d);
  if (w < 0) w += d;
  float f = float(w);
  return f >= a.duration ? 0.0f : f;  // rounding up to the duration wraps to 0
}

glm::mat4 mesh_transform(const Scene& scene, size_t mesh, float t) {
  glm::mat4 m(1);
  if (!scene.animation) return m;
  for (const Track& tr : scene.animation->tracks)  // at most one of each per mesh
    if (tr.mesh == mesh && tr.target == Track::Target::mesh_rotation)
      m = glm::translate(glm::mat4(1), tr.pivot) * glm::rotate(glm::mat4(1), glm::radians(track_value(tr, t).x), tr.axis) *
          glm::translate(glm::mat4(1), -tr.pivot);
  for (const Track& tr : scene.animation->tracks)
    if (tr.mesh == mesh && tr.target == Track::Target::mesh_translation)
      m = glm::translate(glm::mat4(1), track_value(tr, t)) * m;
  return m;
}

bool animates_meshes(const Scene& scene) {
  if (!scene.animation) return false;
  for (const Track& t : scene.animation->tracks)
    if (t.target == Track::Target::mesh_rotation || t.target == Track::Target::mesh_translation) return true;
  return false;
}

Scene scene_at(const Scene& scene, double t) {
  if (!scene.animation) return scene;
  Scene s = scene;
  s.animation.reset();
  float at = animation_time(*scene.animation, t);
  using T = Track::Target;
  for (const Track& tr : scene.animation->tracks) {
    glm::vec3 v = track_value(tr, at);
    switch (tr.target) {
    case T::light_position: s.light.position = v; break;
    case T::light_direction: s.light.direction = glm::normalize(v); break;
    case T::camera_origin: s.camera.origin = v; break;
    case T::camera_target: s.camera.target = v; break;
    default: break;
    }
  }
  check_camera(scene, s.camera, t);
  if (animates_meshes(scene)) {
    for (size_t m = 0; m < s.meshes.size(); ++m) {
      glm::mat4 x = mesh_transform(scene, m, at);
      if (x == glm::mat4(1)) continue;
      glm::mat3 r(x);  // a rotation: normals turn with it
      const MeshRange& range = s.meshes[m];
      for (size_t i = range.first; i < range.first + range.count; ++i) {
        Vertex& v = s.vertices[i];
        v.pos = glm::vec3(x * glm::vec4(v.pos, 1));
        v.normal = glm::normalize(r * v.normal);
      }
    }
    s.bounds_min = s.bounds_max = s.vertices[0].pos;
    for (const Vertex& v : s.vertices) {
      s.bounds_min = glm::min(s.bounds_min, v.pos);
      s.bounds_max = glm::max(s.bounds_max, v.pos);
    }
  }
  return s;
}

Scene load_scene(const std::string& name_or_path, const std::string& assets_dir) {
  Scene scene;
  fs::path file = resolve(name_or_path);
  scene.path = file.string();
  scene.name = file.stem().string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(scene.path + ": cannot open");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) fail_parse(scene.path, text);

  Node root{j, "", scene.path};
  root.object({"description", "camera", "light", "materials", "meshes", "render", "effects", "animation"});
  if (auto d = root.get("description")) scene.description = d->string();
  if (auto e = root.get("effects")) scene.effects = effects(*e);
  scene.camera = camera(root.at("camera"));
  scene.light = light(root.at("light"));
  Node materials = root.at("materials");
  if (!materials.v.is_object() || materials.v.empty())
    materials.fail(materials.v.dump() + " must be an object of named materials");
  for (auto& [name, value] : materials.v.items())
    scene.materials.push_back(material(materials.child(value, name), name));
  if (auto r = root.get("render")) scene.defaults = render(*r);

  Node meshes = root.at("meshes");
  size_t count = meshes.array(0);
  for (size_t i = 0; i < count; ++i) {
    std::vector<Vertex> tris = mesh(meshes[i], scene, assets_dir);
    std::string mesh_name = meshes[i].v.contains("name") ? meshes[i].v["name"].get<std::string>() : "";
    scene.meshes.push_back({mesh_name, scene.vertices.size(), tris.size()});
    scene.vertices.insert(scene.vertices.end(), tris.begin(), tris.end());
  }

  scene.bounds_min = scene.bounds_max = scene.vertices[0].pos;
  for (const Vertex& v : scene.vertices) {
    scene.bounds_min = glm::min(scene.bounds_min, v.pos);
    scene.bounds_max = glm::max(scene.bounds_max, v.pos);
  }
  if (auto a = root.get("animation")) {
    scene.animation = animation(*a, scene);
    // Catch a degenerate camera at the keys already at load (scene_at checks every instant).
    for (const Track& t : scene.animation->tracks)
      for (float k : t.times) scene_at(scene, k);
  }
  return scene;
}

void scale_scene(Scene& scene, float s) {
  for (Vertex& v : scene.vertices) v.pos *= s;
  scene.camera.origin *= s;
  scene.camera.target *= s;
  scene.camera.near *= s;
  scene.camera.far *= s;
  scene.light.position *= s;
  scene.bounds_min *= s;
  scene.bounds_max *= s;
  scene.defaults.dmin *= s;
  if (scene.animation)
    for (Track& t : scene.animation->tracks) {
      t.pivot *= s;
      if (t.target != Track::Target::light_direction && t.target != Track::Target::mesh_rotation)
        for (glm::vec3& v : t.values) v *= s;
    }
}

bool has_diffuse(const Scene& scene) {
  for (size_t i = 0; i < scene.vertices.size(); i += 3) {
    glm::vec3 kd = scene.materials[size_t(scene.vertices[i].material)].diffuse;
    if (std::max({kd.x, kd.y, kd.z}) > 0) return true;
  }
  return false;
}

bool has_glossy(const Scene& scene) {
  for (size_t i = 0; i < scene.vertices.size(); i += 3) {
    glm::vec3 f0 = scene.materials[size_t(scene.vertices[i].material)].f0;
    if (std::max({f0.x, f0.y, f0.z}) > 0) return true;
  }
  return false;
}

} // namespace slc
