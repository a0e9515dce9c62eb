// Scene loader: a JSON file (scenes/README.md) becomes one flat triangle list. Every bad input
// becomes one slc::Error that names the file, the field path and the offending value. The
// reader is scene_json.h; primitives, mesh files and the animation have a file each.
#include "scene.h"

#include "animation.h"
#include "error.h"
#include "mesh_import.h"
#include "primitives.h"
#include "scene_json.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace slc {

using namespace scene_detail;
namespace fs = std::filesystem;

static Camera camera(const Node& n) {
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

static SpotLight light(const Node& n) {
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

static Material material(const Node& n, const std::string& name) {
  n.object({"diffuse", "specular_f0", "alpha", "ndf"});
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
  if (auto ndf = n.get("ndf")) {
    std::string name = ndf->string();
    ndf->require(name == "ggx" || name == "beckmann" || name == "blinn-phong",
                 "must be \"ggx\", \"beckmann\" or \"blinn-phong\"");
    m.ndf = name == "beckmann" ? SLC_NDF_BECKMANN : name == "blinn-phong" ? SLC_NDF_BLINN_PHONG : SLC_NDF_GGX;
  }
  return m;
}

static FrameSettings render(const Node& n) {
  n.object({"width", "height", "rsm", "interleave", "error_bound", "dmin"});
  FrameSettings r;
  if (auto v = n.get("width")) r.width = v->integer(1);
  if (auto v = n.get("height")) r.height = v->integer(1);
  if (auto v = n.get("rsm")) r.rsm = v->integer(1);
  if (auto v = n.get("interleave")) r.interleave = v->integer(1);
  if (auto v = n.get("error_bound")) r.delta = v->positive();
  if (auto v = n.get("dmin")) r.dmin = v->positive();
  return r;
}

// "effects": a non-empty list of distinct names from direct, diffuse, glossy.
static std::vector<std::string> effects(const Node& n) {
  size_t count = n.array(0);
  std::vector<std::string> out;
  for (size_t i = 0; i < count; ++i) {
    std::string e = n[i].string();
    n[i].require(e == "direct" || e == "diffuse" || e == "glossy", "is not an effect (direct, diffuse, glossy)");
    n[i].require(std::find(out.begin(), out.end(), e) == out.end(), "is listed twice");
    out.push_back(e);
  }
  return out;
}

static std::vector<Vertex> mesh(const Node& m, const Scene& scene, const std::string& assets) {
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

static fs::path resolve(const std::string& name) {
  if (name.find('/') != std::string::npos || name.ends_with(".json")) {
    if (!fs::is_regular_file(name)) throw Error(name + ": scene file not found");
    return name;
  }
  const char* relocated = getenv("SLC_SCENES_DIR");  // a copy of scenes/ (scripts/device-bundle)
  fs::path dir = relocated && *relocated ? fs::path(relocated) : fs::path(SLC_SOURCE_DIR) / "scenes";
  fs::path file = dir / (name + ".json");
  if (fs::is_regular_file(file)) return file;
  std::vector<std::string> stems;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") stems.push_back(e.path().stem().string());
  std::sort(stems.begin(), stems.end());
  std::string names;
  for (const std::string& s : stems) names += " " + s;
  throw Error(name + ": no such built-in scene (" + file.string() + " not found); built-in:" + names +
              "; a path must contain '/' or end in .json");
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

}  // namespace slc
