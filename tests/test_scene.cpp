// Scene loader: built-in scenes, the triangle conventions, and one clear error per bad input.
#include "assets.h"
#include "error.h"
#include "scene.h"

#include <glm/gtc/constants.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

namespace {

using nlohmann::json;
const std::string kData = SLC_SOURCE_DIR "/tests/data/scenes/";

std::string error_of(const std::string& path, const std::string& assets = "") {
  try {
    slc::load_scene(path, assets);
  } catch (const slc::Error& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_error(const std::string& path, const std::vector<std::string>& parts, const std::string& assets = "") {
  std::string message = error_of(path, assets);
  for (const std::string& part : parts)
    EXPECT_NE(message.find(part), std::string::npos) << "\"" << part << "\" not in: " << message;
}

// FILE with the value at POINTER replaced, written to a temp file of this test's own (CTest
// runs tests in parallel processes: a shared name would race).
std::string variant_of(const std::string& file, const std::string& pointer, const json& value) {
  std::ifstream in(file);
  json j = json::parse(in);
  j[json::json_pointer(pointer)] = value;
  std::string path =
      testing::TempDir() + testing::UnitTest::GetInstance()->current_test_info()->name() + "-variant.json";
  std::ofstream(path) << j.dump(1);
  return path;
}

// valid.json with the value at POINTER replaced.
std::string variant(const std::string& pointer, const json& value) {
  return variant_of(kData + "valid.json", pointer, value);
}

glm::vec3 geometric_normal(const slc::Vertex* t) { return glm::cross(t[1].pos - t[0].pos, t[2].pos - t[0].pos); }

// Counter-clockwise seen from the front: the winding's normal is on the vertex normals' side.
void expect_ccw(const slc::Scene& s) {
  ASSERT_EQ(s.vertices.size() % 3, 0u);
  for (size_t i = 0; i < s.vertices.size(); i += 3) {
    glm::vec3 g = glm::normalize(geometric_normal(&s.vertices[i]));
    for (int k = 0; k < 3; ++k) {
      const slc::Vertex& v = s.vertices[i + k];
      ASSERT_NEAR(glm::length(v.normal), 1, 1e-5) << s.name << " vertex " << i + k;
      ASSERT_GT(glm::dot(g, v.normal), 0.5f) << s.name << " triangle " << i / 3;
      ASSERT_LT(size_t(v.material), s.materials.size());
    }
  }
}

// Distance along the ray to the nearest front-facing triangle, or -1.
float hit(const slc::Scene& s, glm::vec3 o, glm::vec3 d) {
  float best = -1;
  for (size_t i = 0; i < s.vertices.size(); i += 3) {
    const slc::Vertex* t = &s.vertices[i];
    glm::vec3 e1 = t[1].pos - t[0].pos, e2 = t[2].pos - t[0].pos, p = glm::cross(d, e2);
    float det = glm::dot(e1, p);
    if (det == 0) continue;
    glm::vec3 q = o - t[0].pos, r = glm::cross(q, e1);
    float u = glm::dot(q, p) / det, v = glm::dot(d, r) / det, dist = glm::dot(e2, r) / det;
    bool front = glm::dot(geometric_normal(t), d) < 0;
    if (u >= 0 && v >= 0 && u + v <= 1 && dist > 0 && front && (best < 0 || dist < best)) best = dist;
  }
  return best;
}

TEST(Scene, CornellBox) {
  slc::Scene s = slc::load_scene("cornell-box");
  EXPECT_EQ(s.name, "cornell-box");
  EXPECT_EQ(s.vertices.size(), 3u * 34);  // 5 walls x 2 + 2 blocks x 12
  EXPECT_EQ(s.materials.size(), 3u);
  // The large block dips 0.01 below the floor.
  EXPECT_NEAR(s.bounds_min.x, -1, 1e-6);
  EXPECT_NEAR(s.bounds_min.y, -1.01, 1e-6);
  EXPECT_NEAR(s.bounds_min.z, -1, 1e-6);
  EXPECT_EQ(s.bounds_max, glm::vec3(1));
  EXPECT_EQ(s.light.direction, glm::vec3(0, -1, 0));
  EXPECT_EQ(s.light.position, glm::vec3(0, 0.99f, 0));
  EXPECT_EQ(s.light.intensity, glm::vec3(10));
  EXPECT_EQ(s.camera.origin, glm::vec3(0, 0, 3.9f));
  EXPECT_FLOAT_EQ(s.camera.fov_deg, 39.3077f);
  EXPECT_EQ(s.defaults.width, 256);
  EXPECT_EQ(s.defaults.height, 256);
  EXPECT_FALSE(slc::has_glossy(s));
  expect_ccw(s);
}

TEST(Scene, CornellEmpty) {
  slc::Scene s = slc::load_scene("cornell-empty");
  EXPECT_EQ(s.vertices.size(), 3u * 10);
  EXPECT_EQ(s.bounds_min, glm::vec3(-1));
  EXPECT_EQ(s.bounds_max, glm::vec3(1));
  // Walls face into the room: every normal points towards the centre.
  for (const slc::Vertex& v : s.vertices) EXPECT_LT(glm::dot(v.normal, v.pos), 0);
  expect_ccw(s);
}

TEST(Scene, GlossyRing) {
  slc::Scene s = slc::load_scene(SLC_SOURCE_DIR "/scenes/glossy-ring.json");
  EXPECT_EQ(s.vertices.size(), 3u * (2 + 96 * 24 * 2));
  EXPECT_NEAR(glm::length(s.light.direction), 1, 1e-6);
  EXPECT_TRUE(slc::has_glossy(s));
  EXPECT_EQ(s.defaults.width, 640);
  expect_ccw(s);
}

// The axis and rays on the cutoff cone land on a surface that faces the light. The Cornell box
// is open at z = +1, and its cone (as in the source data) leaves through that side beyond
// 26.7 degrees from the axis: about 18% of the cone's solid angle.
TEST(Scene, SpotConeLandsOnGeometry) {
  for (const char* name : {"cornell-box", "cornell-empty", "glossy-ring", "roughness-plane"}) {
    slc::Scene s = slc::load_scene(name);
    glm::vec3 d = s.light.direction;
    glm::vec3 t = glm::normalize(glm::cross(d, std::abs(d.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 0, 1)));
    glm::vec3 b = glm::cross(d, t);
    float c = glm::radians(s.light.cutoff_deg);
    EXPECT_GT(hit(s, s.light.position, d), 0) << name;
    for (int i = 0; i < 16; ++i) {
      float phi = glm::two_pi<float>() * i / 16;
      glm::vec3 w = std::cos(c) * d + std::sin(c) * (std::cos(phi) * t + std::sin(phi) * b);
      if (s.name == "cornell-box" || s.name == "cornell-empty") {
        if (w.z > 0) continue;
      }
      EXPECT_GT(hit(s, s.light.position, w), 0) << name << " cone edge " << i;
    }
  }
}

TEST(Scene, SphereAndMirroredBoxFaceOutward) {
  json mirror = {{-1, 0, 0, 3}, {0, 2, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  slc::Scene s = slc::load_scene(variant("/meshes/0", {{"type", "box"}, {"material", "grey"}, {"transform", mirror}}));
  ASSERT_EQ(s.vertices.size(), 3u * (12 + 8 * 2 * 3));  // box + sphere with 8 x 4 cells
  expect_ccw(s);
  for (size_t i = 0; i < 36; ++i) EXPECT_GT(glm::dot(s.vertices[i].normal, s.vertices[i].pos - glm::vec3(3, 0, 0)), 0);
  for (size_t i = 36; i < s.vertices.size(); ++i)
    EXPECT_NEAR(glm::dot(s.vertices[i].normal, s.vertices[i].pos - glm::vec3(0, 0.5f, 0)), 0.25f, 1e-5);
}

TEST(Scene, ObjFixtureLoads) {
  slc::Scene s = slc::load_scene(kData + "obj.json");
  ASSERT_EQ(s.vertices.size(), 6u);
  EXPECT_EQ(s.bounds_min, glm::vec3(-2, 1, -2));
  EXPECT_EQ(s.bounds_max, glm::vec3(2, 1, 2));
  for (const slc::Vertex& v : s.vertices) EXPECT_EQ(v.normal, glm::vec3(0, 1, 0));
  expect_ccw(s);
}

// A mesh that is not next to the scene is looked up in the asset folder.
TEST(Scene, MeshFromAssetFolder) {
  std::string path = variant("/meshes/0", {{"type", "mesh"}, {"material", "grey"}, {"file", "tiny.obj"}});
  expect_error(path, {"variant.json", "meshes[0].file", "\"tiny.obj\"", "--assets DIR", "SLC_ASSETS"});
  EXPECT_EQ(slc::load_scene(path, kData).vertices.size(), 6u + 8 * 2 * 3 * 3);
}

// The real asset folder (tests/assets.h), where a checkout has one.
TEST(Scene, BunnyPlyFromAssets) {
  SLC_SKIP_WITHOUT_ASSETS();
  std::string assets = slc::test::asset_dir();
  slc::Scene s = slc::load_scene(
      variant("/meshes/0", {{"type", "mesh"}, {"material", "grey"}, {"file", "bunny/bun_zipper_res4.ply"}}), assets);
  EXPECT_EQ(s.vertices.size(), 3u * (948 + 48));  // the bunny and the sphere
  for (const slc::Vertex& v : s.vertices) ASSERT_NEAR(glm::length(v.normal), 1, 1e-5);
}

TEST(Scene, ScaleScene) {
  slc::Scene a = slc::load_scene("cornell-box"), b = a;
  slc::scale_scene(b, 1e-3f);
  for (size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_EQ(b.vertices[i].pos, a.vertices[i].pos * 1e-3f);
    EXPECT_EQ(b.vertices[i].normal, a.vertices[i].normal);
  }
  EXPECT_EQ(b.camera.origin, a.camera.origin * 1e-3f);
  EXPECT_EQ(b.camera.target, a.camera.target * 1e-3f);
  EXPECT_FLOAT_EQ(b.camera.near, a.camera.near * 1e-3f);
  EXPECT_FLOAT_EQ(b.camera.far, a.camera.far * 1e-3f);
  EXPECT_EQ(b.light.position, a.light.position * 1e-3f);
  EXPECT_EQ(b.light.intensity, a.light.intensity);
  EXPECT_EQ(b.bounds_min, a.bounds_min * 1e-3f);
  EXPECT_EQ(b.bounds_max, a.bounds_max * 1e-3f);
  EXPECT_FLOAT_EQ(b.defaults.dmin, a.defaults.dmin * 1e-3f);
  EXPECT_EQ(b.camera.fov_deg, a.camera.fov_deg);
}

TEST(Scene, HasGlossyOnlyWhenUsed) {
  EXPECT_TRUE(slc::has_glossy(slc::load_scene(kData + "valid.json")));
  // The metal material still exists, but no triangle uses it.
  EXPECT_FALSE(slc::has_glossy(slc::load_scene(variant("/meshes/1", {{"type", "box"}, {"material", "grey"}}))));
}

TEST(SceneErrors, Names) {
  expect_error("no-such-scene", {"no-such-scene", "cornell-box", "glossy-ring"});
  expect_error(kData + "none.json", {"none.json", "not found"});
}

TEST(SceneErrors, Fixtures) {
  struct Case {
    const char* file;
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"malformed.json", {"malformed.json", "line 4", "meshes[0]", "syntax error"}},
      {"overflow.json", {"overflow.json", "line 4", "meshes[0].radius", "1e999"}},
      {"unknown-field.json", {"unknown-field.json", "meshes[1].radus", "unknown field"}},
      {"missing-field.json", {"missing-field.json", "meshes[1].radius", "missing"}},
      {"nan.json", {"nan.json", "meshes[1].radius", "\"nan\"", "finite number"}},
      {"negative-radius.json", {"negative-radius.json", "meshes[1].radius: -1 must be > 0"}},
      {"alpha.json", {"alpha.json", "materials.metal.alpha", "1.5", "D to decrease"}},
      {"unknown-material.json", {"unknown-material.json", "meshes[0].material", "\"blue\"", "grey"}},
      {"unknown-type.json", {"unknown-type.json", "meshes[1].type: \"cone\" is not a type"}},
      {"missing-mesh.json",
       {"missing-mesh.json", "meshes[2].file", "bunny/no-such-bunny.ply", "tests/data/scenes/bunny/no-such-bunny.ply",
        "--assets DIR", "SLC_ASSETS"}},
      {"garbage-mesh.json", {"garbage-mesh.json", "meshes[2].file", "garbage.ply"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    expect_error(kData + c.file, c.parts);
  }
}

TEST(SceneErrors, Values) {
  struct Case {
    const char* pointer;
    json value;
    std::string message;
  };
  json torus = {{"type", "torus"},   {"material", "grey"},  {"center", {0, 0, 0}},
                {"axis", {0, 1, 0}}, {"major_radius", 0.5}, {"minor_radius", 1}};
  const Case cases[] = {
      {"/extra", 1, "extra: unknown field"},
      {"/camera/fov_deg", 180, "camera.fov_deg: 180 must be in (0, 180)"},
      {"/camera/fov_deg", 0, "camera.fov_deg: 0 must be"},
      {"/camera/fov_deg", "nan", "camera.fov_deg: \"nan\" must be a finite number"},
      {"/camera/near", 0, "camera.near: 0 must be > 0"},
      {"/camera/near", 200, "camera.near: 200 must be < far"},
      {"/camera/far", 0.001, "camera.far: 0.001 must be > near"},
      {"/camera/target", {0, 1, 3}, "camera.target: [0,1,3] must differ from origin"},
      {"/camera/up", {0, -1, -3}, "camera.up: up"},
      {"/camera/origin", {0, 1}, "camera.origin: [0,1] must have 3 elements"},
      {"/light/direction", {0, 0, 0}, "light.direction: [0,0,0] must not be zero"},
      {"/light/intensity_rgb", {-1, 1, 1}, "light.intensity_rgb[0]: -1 must be >= 0"},
      {"/light/intensity_rgb", {0, 0, 0}, "light.intensity_rgb: [0,0,0] must not be all zero"},
      {"/light/cutoff_deg", 90, "light.cutoff_deg: 90 must be in (0, 89]"},
      {"/light/cutoff_deg", -5, "light.cutoff_deg: -5"},
      {"/light/beam_deg", 50, "light.beam_deg: 50 must be in [0, cutoff_deg)"},
      {"/materials/grey/diffuse/1", 1.5, "materials.grey.diffuse[1]: 1.5 must be in [0, 1]"},
      {"/materials/grey/shiny", true, "materials.grey.shiny: unknown field"},
      {"/materials/metal/alpha", 0, "materials.metal.alpha: 0 must be in (0, 1]"},
      {"/materials", json::object(), "materials: {} must be"},
      {"/render/width", 0, "render.width: 0 must be an integer >= 1"},
      {"/render/height", 2.5, "render.height: 2.5 must be an integer"},
      {"/render/rsm", -5, "render.rsm: -5"},
      {"/render/interleave", 0, "render.interleave: 0"},
      {"/render/error_bound", 0, "render.error_bound: 0 must be > 0"},
      {"/render/dmin", -1, "render.dmin: -1 must be > 0"},
      {"/meshes", json::array(), "meshes: [] must not be empty"},
      {"/meshes/1/radius", 1e300, "meshes[1].radius: 1e+300 is not a finite 32-bit float"},
      {"/meshes/1/segments", 2, "meshes[1].segments: 2 must be an integer in [3, 1024]"},
      {"/meshes/1/segments", 2000000000, "meshes[1].segments: 2000000000 must be an integer in [3, 1024]"},
      {"/meshes/1/corners", 1, "meshes[1].corners: unknown field"},
      {"/meshes/0/normal", {0, -1, 0}, "meshes[0].normal: [0,-1,0] disagrees with the winding"},
      {"/meshes/0/corners/2", {1, 0.5, -1}, "meshes[0].corners: "},
      {"/meshes/0/corners/2", {-1, 0, 1}, "is degenerate"},
      {"/meshes/0/transform",
       {{1, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}},
       "meshes[0].transform: [[1,0,0,0],[0,0,0,0],[0,0,1,0],[0,0,0,1]] is singular"},
      {"/meshes/0/transform",
       {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 1, 1}},
       "meshes[0].transform[3]: [0,0,1,1] must be [0, 0, 0, 1]"},
      {"/meshes/1", torus, "meshes[1].minor_radius: 1 must be < major_radius"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.pointer);
    expect_error(variant(c.pointer, c.value), {"variant.json", c.message});
  }
}

// The asset scenes, loaded once (Sponza takes a second or two). Callers skip first where the
// asset folder is absent (SLC_SKIP_WITHOUT_ASSETS); a load error then propagates and fails the test.
const slc::Scene& asset_scene(const std::string& name) {
  static std::map<std::string, slc::Scene> cache;
  if (auto it = cache.find(name); it != cache.end()) return it->second;
  return cache.emplace(name, slc::load_scene(name, slc::test::asset_dir())).first->second;
}

size_t triangles_with(const slc::Scene& s, const std::string& material) {
  size_t n = 0;
  for (size_t i = 0; i < s.vertices.size(); i += 3) n += s.materials[size_t(s.vertices[i].material)].name == material;
  return n;
}

// Is P in the camera's view (square image of the scene's fov: conservative for wide images).
bool in_view(const slc::Camera& c, glm::vec3 p) {
  glm::vec3 f = glm::normalize(c.target - c.origin), r = glm::normalize(glm::cross(f, c.up));
  glm::vec3 u = glm::cross(r, f), d = p - c.origin;
  float t = std::tan(glm::radians(c.fov_deg) / 2), z = glm::dot(d, f);
  return z > 0 && std::abs(glm::dot(d, r)) < t * z && std::abs(glm::dot(d, u)) < t * z;
}

// Every ray of the spot's cone lands on the glossy floor, and its mirror reflection lands on
// the diffuse back wall in view: the glossy VPLs light what the camera sees.
TEST(Scene, RoughnessPlaneLobesReachTheWallInView) {
  slc::Scene s = slc::load_scene("roughness-plane");
  EXPECT_TRUE(slc::has_glossy(s));
  EXPECT_EQ(s.effects, (std::vector<std::string>{"direct", "glossy"}));
  glm::vec3 d = s.light.direction;
  glm::vec3 t = glm::normalize(glm::cross(d, glm::vec3(1, 0, 0))), b = glm::cross(d, t);
  for (float angle : {0.0f, s.light.beam_deg, s.light.cutoff_deg})
    for (int i = 0; i < 16; ++i) {
      float phi = glm::two_pi<float>() * i / 16, c = glm::radians(angle);
      glm::vec3 w = std::cos(c) * d + std::sin(c) * (std::cos(phi) * t + std::sin(phi) * b);
      float dist = hit(s, s.light.position, w);
      ASSERT_GT(dist, 0) << angle << " deg, ray " << i;
      glm::vec3 p = s.light.position + dist * w;
      ASSERT_NEAR(p.y, 0, 1e-5) << "the cone lands on the floor";
      glm::vec3 mirror = glm::reflect(w, glm::vec3(0, 1, 0));
      float wall = hit(s, p + 1e-4f * mirror, mirror);
      ASSERT_GT(wall, 0) << angle << " deg, ray " << i << ": the reflection misses the wall";
      glm::vec3 q = p + 1e-4f * mirror + wall * mirror;
      EXPECT_NEAR(q.z, -2, 1e-4);
      EXPECT_TRUE(in_view(s.camera, q)) << q.x << " " << q.y << " " << q.z;
    }
}

TEST(Scene, FileMaterialsMapToSceneMaterials) {
  slc::Scene s = slc::load_scene(kData + "material-map.json");
  ASSERT_EQ(s.vertices.size(), 3u * 6);
  EXPECT_EQ(triangles_with(s, "red"), 2u);             // stone
  EXPECT_EQ(triangles_with(s, "metal"), 2u);           // gold
  EXPECT_EQ(triangles_with(s, "grey"), 2u);            // cloth, by "*"
  for (size_t i = 0; i < s.vertices.size(); i += 3) {  // square k spans x in [k, k + 1]
    float x = (s.vertices[i].pos.x + s.vertices[i + 1].pos.x + s.vertices[i + 2].pos.x) / 3;
    const char* expected = x < 1 ? "red" : x < 2 ? "metal" : "grey";
    EXPECT_EQ(s.materials[size_t(s.vertices[i].material)].name, expected) << "x " << x;
  }
  EXPECT_TRUE(slc::has_glossy(s));
  EXPECT_TRUE(slc::has_diffuse(s));
  expect_ccw(s);
}

TEST(SceneErrors, MaterialMap) {
  std::ifstream in(kData + "material-map.json");
  json base = json::parse(in);
  auto with = [&](const json& materials, bool also_material = false) {
    json j = base;
    j["meshes"][0]["materials"] = materials;
    if (also_material) j["meshes"][0]["material"] = "grey";
    // Next to the fixtures, so that three-materials.obj is found.
    std::string path = kData + "material-map.variant.json";
    std::ofstream(path) << j.dump(1);
    return path;
  };
  std::string path = with({{"gold", "blue"}, {"*", "grey"}});
  expect_error(path, {"meshes[0].materials.gold", "\"blue\" is not in materials", "grey, metal, red"});
  expect_error(with({{"gold", "metal"}, {"*", "purple"}}), {"meshes[0].materials.*", "\"purple\""});
  expect_error(with({{"glod", "metal"}, {"*", "grey"}}),
               {"meshes[0].materials.glod", "not a material of three-materials.obj", "stone", "gold", "cloth"});
  expect_error(with({{"gold", "metal"}, {"stone", "red"}}), {"meshes[0].materials", "no entry for \"cloth\"", "\"*\""});
  expect_error(with({{"*", "grey"}}, true), {"meshes[0].material", "not both"});
  expect_error(with(json::object()), {"meshes[0].materials: {} must be an object"});
  expect_error(with("grey"), {"meshes[0].materials: \"grey\" must be an object"});
  std::filesystem::remove(path);
  // A map on a type other than mesh is an unknown field.
  expect_error(variant("/meshes/0/materials", {{"*", "grey"}}), {"meshes[0].materials: unknown field"});
}

TEST(SceneErrors, Effects) {
  EXPECT_EQ(slc::load_scene(variant("/effects", {"glossy", "direct"})).effects,
            (std::vector<std::string>{"glossy", "direct"}));
  expect_error(variant("/effects", {"direct", "sparkle"}),
               {"variant.json: effects[1]: \"sparkle\" is not an effect (direct, diffuse, glossy)"});
  expect_error(variant("/effects", {"glossy", "glossy"}), {"effects[1]: \"glossy\" is listed twice"});
  expect_error(variant("/effects", json::array()), {"effects: [] must not be empty"});
  expect_error(variant("/effects", "glossy"), {"effects: \"glossy\" must be an array"});
}

// A missing asset names the file, the folders looked in, how to set the folder, and where the
// file comes from.
TEST(SceneErrors, MissingAssetSaysWhereToGetIt) {
  expect_error("sponza",
               {"sponza.json", "meshes[0].file", "sponza/sponza.obj", "/no/such/dir/sponza/sponza.obj", "--assets DIR",
                "SLC_ASSETS", "casual-effects.com", "shared/assets/sponza", "README.txt"},
               "/no/such/dir");
  expect_error("bunny",
               {"bunny.json", "meshes[1].file", "bunny/bun_zipper.ply", "--assets DIR", "SLC_ASSETS", "Stanford",
                "shared/assets/bunny"},
               "/no/such/dir");
}

TEST(Scene, Sponza) {
  SLC_SKIP_WITHOUT_ASSETS();
  const slc::Scene* s = &asset_scene("sponza");
  EXPECT_EQ(s->vertices.size(), 3u * 262267);
  EXPECT_EQ(triangles_with(*s, "polished_floor"), 21u);
  EXPECT_EQ(triangles_with(*s, "polished_column"), 2816u + 23208 + 7088);
  EXPECT_EQ(triangles_with(*s, "brass"), 17688u);
  EXPECT_EQ(triangles_with(*s, "grey"), 262267u - 21 - 2816 - 23208 - 7088 - 17688);
  EXPECT_NEAR(s->bounds_min.x, -1920.95, 0.01);
  EXPECT_NEAR(s->bounds_max.y, 1429.43, 0.01);
  EXPECT_TRUE(slc::has_glossy(*s));
  EXPECT_FLOAT_EQ(s->defaults.dmin, 1);
  for (const slc::Vertex& v : s->vertices) ASSERT_NEAR(glm::length(v.normal), 1, 1e-4);
  // The spot hangs inside the atrium: between the roof top and the floor.
  EXPECT_GT(s->light.position.y, 1000);
  EXPECT_LT(s->light.position.y, s->bounds_max.y);
}

TEST(Scene, Bunny) {
  SLC_SKIP_WITHOUT_ASSETS();
  const slc::Scene* s = &asset_scene("bunny");
  EXPECT_EQ(s->vertices.size(), 3u * (69451 + 2));
  EXPECT_EQ(triangles_with(*s, "copper"), 69451u);
  EXPECT_TRUE(slc::has_glossy(*s));
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (const slc::Vertex& v : s->vertices)
    if (s->materials[size_t(v.material)].name == "copper") lo = glm::min(lo, v.pos), hi = glm::max(hi, v.pos);
  EXPECT_NEAR(lo.y, 0, 1e-4) << "stands on the floor";
  EXPECT_NEAR(lo.x + hi.x, 0, 1e-3) << "centred";
  EXPECT_NEAR(lo.z + hi.z, 0, 1e-3) << "centred";
  // The spot's axis lands on the bunny.
  float dist = hit(*s, s->light.position, s->light.direction);
  ASSERT_GT(dist, 0);
  EXPECT_GT((s->light.position + dist * s->light.direction).y, 0.01f);
  // --assets may also name the asset's own folder.
  EXPECT_EQ(slc::load_scene("bunny", slc::test::asset_dir() + "/bunny").vertices.size(), s->vertices.size());
}

}  // namespace

// Animated scenes: the built-in variants, and one clear error per bad animation block.
const std::string kScenes = SLC_SOURCE_DIR "/scenes/";

TEST(Scene, AnimatedVariants) {
  slc::Scene ring = slc::load_scene("glossy-ring-turning");
  ASSERT_TRUE(ring.animation);
  EXPECT_EQ(ring.animation->tracks.size(), 1u);
  EXPECT_EQ(ring.animation->tracks[0].name, "meshes[ring].rotation");
  ASSERT_EQ(ring.meshes.size(), 2u);
  EXPECT_EQ(ring.meshes[1].name, "ring");
  EXPECT_EQ(ring.meshes[1].first + ring.meshes[1].count, ring.vertices.size());
  EXPECT_TRUE(slc::animates_meshes(ring));
  // Posed at any instant: counter-clockwise, unit normals, the ring never below the floor.
  for (double t : {0.0, 0.7, 1.0, 2.5, 3.99}) {
    SCOPED_TRACE(t);
    slc::Scene s = slc::scene_at(ring, t);
    EXPECT_FALSE(s.animation);
    expect_ccw(s);
    float lowest = 1e9f;
    for (size_t i = ring.meshes[1].first; i < s.vertices.size(); ++i) lowest = std::min(lowest, s.vertices[i].pos.y);
    EXPECT_GE(lowest, 0.0f);
    EXPECT_LT(lowest, 0.01f) << "the tilted ring rests on its low point";
  }
  slc::Scene swing = slc::load_scene("cornell-box-swing");
  ASSERT_TRUE(swing.animation);
  EXPECT_FALSE(slc::animates_meshes(swing));
  EXPECT_EQ(swing.animation->tracks[0].name, "light.direction");
  EXPECT_EQ(swing.vertices.size(), slc::load_scene("cornell-box").vertices.size());
  // 26.6 degrees left, straight down half way, 26.6 degrees right, and back: it loops.
  EXPECT_NEAR(slc::scene_at(swing, 0).light.direction.x, -1 / std::sqrt(5.0f), 1e-6f);
  EXPECT_NEAR(slc::scene_at(swing, 0.5).light.direction.x, 0, 1e-6f);
  EXPECT_NEAR(slc::scene_at(swing, 1).light.direction.x, 1 / std::sqrt(5.0f), 1e-6f);
  EXPECT_NEAR(slc::scene_at(swing, 2.25).light.direction.x, slc::scene_at(swing, 0.25).light.direction.x, 1e-6f);
  EXPECT_FALSE(slc::load_scene("glossy-ring").animation);
}

TEST(SceneErrors, Animation) {
  struct Case {
    std::string file;
    const char* pointer;
    json value;
    std::string message;
  };
  const std::string ring = kScenes + "glossy-ring-turning.json", swing = kScenes + "cornell-box-swing.json";
  json track0 = json::parse(std::ifstream(ring))["animation"]["tracks"][0];
  json camera = {{"duration", 1},
                 {"frame_step", 0.1},
                 {"tracks", {{{"target", "camera.origin"}, {"keys", {{0, {0, 0, 0}}, {1, {0, 1, 3}}}}}}}};
  json translation = {{"duration", 1},
                      {"frame_step", 0.1},
                      {"tracks", {{{"target", "meshes[x].translation"}, {"keys", {{0, {1, 2}}}}}}}};
  const Case cases[] = {
      {ring, "/animation/loop", true, "animation.loop: unknown field"},
      {ring, "/animation/duration", 0, "animation.duration: 0 must be > 0"},
      {ring, "/animation/frame_step", -1, "animation.frame_step: -1 must be > 0"},
      {ring, "/animation/tracks", json::array(), "animation.tracks: [] must not be empty"},
      {ring, "/animation/tracks/1", track0, "animation.tracks[1].target: \"meshes[ring].rotation\" is animated twice"},
      {ring, "/animation/tracks/0/target", "light.colour",
       "animation.tracks[0].target: \"light.colour\" is not an animation target (light.position"},
      {ring, "/animation/tracks/0/target", "meshes[ring].scale", "\"meshes[ring].scale\" is not an animation target"},
      {ring, "/animation/tracks/0/target", "meshes[rim].rotation",
       "animation.tracks[0].target: \"meshes[rim].rotation\": no mesh is named \"rim\" (named meshes: floor, ring)"},
      {ring, "/meshes/0/name", "ring", "meshes[0] and meshes[1] are both named \"ring\""},
      {ring, "/animation/tracks/0/interpolation", "cubic",
       "animation.tracks[0].interpolation: \"cubic\" is not an interpolation (linear, smooth)"},
      {ring, "/animation/tracks/0/speed", 1, "animation.tracks[0].speed: unknown field"},
      {ring, "/animation/tracks/0/axis", {0, 0, 0}, "animation.tracks[0].axis: [0,0,0] must not be zero"},
      {ring, "/animation/tracks/0/pivot", {0, 1}, "animation.tracks[0].pivot: [0,1] must have 3 elements"},
      {ring, "/animation/tracks/0/keys", json::array(), "animation.tracks[0].keys: [] must not be empty"},
      {ring, "/animation/tracks/0/keys/1/0", 0,
       "animation.tracks[0].keys[1][0]: 0 must be greater than the previous key's time (0)"},
      {ring, "/animation/tracks/0/keys/0/0", 5, "animation.tracks[0].keys[0][0]: 5 must be in [0, duration] = [0, 4]"},
      {ring, "/animation/tracks/0/keys/1/0", "nan", "animation.tracks[0].keys[1][0]: \"nan\" must be a finite number"},
      {ring, "/animation/tracks/0/keys/1", {4}, "animation.tracks[0].keys[1]: [4] must be [time, value]"},
      {ring, "/animation/tracks/0/keys/1", {4, 360, 1}, "animation.tracks[0].keys[1]: [4,360,1] must be [time, value]"},
      {ring,
       "/animation/tracks/0/keys/1/1",
       {1, 2, 3},
       "animation.tracks[0].keys[1][1]: [1,2,3] must be a number (degrees about axis)"},
      {ring, "/animation/tracks/0/keys/1/1", 1e300,
       "animation.tracks[0].keys[1][1]: 1e+300 is not a finite 32-bit float"},
      {swing, "/animation/tracks/0/keys/1/1/0", "nan",
       "animation.tracks[0].keys[1][1][0]: \"nan\" must be a finite number"},
      {swing, "/animation/tracks/0/keys/1/1", {0, 0, 0}, "animation.tracks[0].keys[1][1]: [0,0,0] must not be zero"},
      {swing,
       "/animation/tracks/0/keys/1/1",
       {0.5, 1, 0},
       "animation.tracks[0].keys[1][1]: [0.5,1,0] is opposite the previous key's direction"},
      {swing, "/animation/tracks/0/axis", {0, 1, 0}, "animation.tracks[0].axis: unknown field"},
      {swing,
       "/animation/tracks/0/keys/1/1",
       {0.5, -1},
       "animation.tracks[0].keys[1][1]: [0.5,-1] must have 3 elements"},
      {kData + "valid.json", "/animation", translation,
       "animation.tracks[0].target: \"meshes[x].translation\": no mesh is named \"x\" (named meshes: none"},
      {kData + "valid.json", "/animation", camera, "animation at t = 0: camera.origin [0, 0, 0] equals camera.target"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.pointer);
    expect_error(variant_of(c.file, c.pointer, c.value), {"variant.json", c.message});
  }
  // A mesh translation with the wrong arity, once the mesh has a name.
  json named = json::parse(std::ifstream(ring));
  named["animation"]["tracks"][0] = {{"target", "meshes[ring].translation"}, {"keys", {{0, {1, 2}}}}};
  std::string path = testing::TempDir() + "Animation-arity-variant.json";
  std::ofstream(path) << named.dump(1);
  expect_error(path, {"animation.tracks[0].keys[0][1]: [1,2] must have 3 elements"});
}

TEST(Scene, ScaleSceneScalesAnimation) {
  slc::Scene a = slc::load_scene("glossy-ring-turning"), b = a;
  slc::scale_scene(b, 1e-3f);
  slc::Scene pa = slc::scene_at(a, 1.3), pb = slc::scene_at(b, 1.3);
  for (size_t i = 0; i < pa.vertices.size(); i += 97)
    EXPECT_NEAR(glm::length(pb.vertices[i].pos - pa.vertices[i].pos * 1e-3f), 0, 1e-6f);
}

// Animation tracks: interpolation at and between keys, unit directions, rigid rotation.
namespace slc {

static Track track(Track::Target target, Interpolation i, std::vector<float> times, std::vector<glm::vec3> values) {
  Track t;
  t.target = target, t.interpolation = i, t.times = std::move(times), t.values = std::move(values);
  return t;
}

TEST(Tracks, LinearAndSmoothAtKeysBetweenAndOutside) {
  for (Interpolation i : {Interpolation::linear, Interpolation::smooth}) {
    SCOPED_TRACE(i == Interpolation::linear ? "linear" : "smooth");
    Track t = track(Track::Target::light_position, i, {1, 3, 4}, {{0, 0, 0}, {2, 4, 6}, {2, 4, 10}});
    EXPECT_EQ(track_value(t, 1), glm::vec3(0, 0, 0));  // at keys: the key, exactly
    EXPECT_EQ(track_value(t, 3), glm::vec3(2, 4, 6));
    EXPECT_EQ(track_value(t, 4), glm::vec3(2, 4, 10));
    EXPECT_EQ(track_value(t, -7), glm::vec3(0, 0, 0));  // clamped outside the keys
    EXPECT_EQ(track_value(t, 0.5f), glm::vec3(0, 0, 0));
    EXPECT_EQ(track_value(t, 9), glm::vec3(2, 4, 10));
    glm::vec3 mid = track_value(t, 2);  // half way: both give the middle
    EXPECT_NEAR(glm::length(mid - glm::vec3(1, 2, 3)), 0, 1e-6f);
    float u = 0.25f, eased = i == Interpolation::smooth ? u * u * (3 - 2 * u) : u;  // smoothstep
    EXPECT_NEAR(glm::length(track_value(t, 1.5f) - eased * glm::vec3(2, 4, 6)), 0, 1e-6f);
    EXPECT_NEAR(track_value(t, 3.5f).z, 8, 1e-5f);  // half way through the second segment
  }
  // Smooth keys have zero speed at every key, linear ones do not.
  Track s = track(Track::Target::light_position, Interpolation::smooth, {0, 1}, {{0, 0, 0}, {1, 0, 0}});
  Track l = track(Track::Target::light_position, Interpolation::linear, {0, 1}, {{0, 0, 0}, {1, 0, 0}});
  EXPECT_LT(track_value(s, 1e-3f).x, 1e-5f);
  EXPECT_NEAR(track_value(l, 1e-3f).x, 1e-3f, 1e-7f);
  EXPECT_GT(1 - track_value(s, 1 - 1e-3f).x, 0);
  EXPECT_LT(1 - track_value(s, 1 - 1e-3f).x, 1e-5f);
}

TEST(Tracks, DirectionsStayUnitAndTurnAtConstantRate) {
  for (Interpolation i : {Interpolation::linear, Interpolation::smooth}) {
    Track t =
        track(Track::Target::light_direction, i, {0, 1, 2}, {{1, 0, 0}, {0, 1, 0}, glm::normalize(glm::vec3(0, 1, 1))});
    for (int k = 0; k <= 200; ++k) {
      float time = 2.0f * k / 200;
      glm::vec3 d = track_value(t, time);
      ASSERT_NEAR(glm::length(d), 1, 1e-6f) << time;
      // Slerp: the angle from the segment's first key grows as the (eased) parameter.
      float u = time < 1 ? time : time - 1;
      if (time >= 2) continue;
      float eased = i == Interpolation::smooth ? u * u * (3 - 2 * u) : u;
      glm::vec3 a = time < 1 ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
      float span = time < 1 ? 90.0f : 45.0f;
      ASSERT_NEAR(glm::degrees(std::acos(std::clamp(glm::dot(a, d), -1.0f, 1.0f))), eased * span, 2e-2f) << time;
    }
  }
}

TEST(Tracks, RotationIsRigidAboutItsPivotAndTimeLoops) {
  Scene scene = load_scene("glossy-ring-turning");
  const Animation& a = *scene.animation;
  EXPECT_EQ(animation_time(a, 0), 0);
  EXPECT_EQ(animation_time(a, 1), 1);
  EXPECT_EQ(animation_time(a, 4), 0);
  EXPECT_EQ(animation_time(a, 5), 1);
  EXPECT_EQ(animation_time(a, -1), 3);
  glm::vec3 pivot = a.tracks[0].pivot;
  EXPECT_EQ(pivot, glm::vec3(0, 0.34f, 0));
  for (float t : {0.0f, 0.3f, 1.0f, 2.0f, 3.7f}) {
    SCOPED_TRACE(t);
    glm::mat4 m = mesh_transform(scene, 1, t);
    glm::mat3 r(m);
    glm::mat3 rtr = glm::transpose(r) * r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(rtr[i][j], i == j ? 1 : 0, 1e-6f);
    EXPECT_NEAR(glm::determinant(r), 1, 1e-6f);
    EXPECT_NEAR(glm::length(glm::vec3(m * glm::vec4(pivot, 1)) - pivot), 0, 1e-6f);
    // The axis (vertical) is fixed; a horizontal vector turns by the track's angle.
    float angle = glm::degrees(std::atan2(-(r * glm::vec3(1, 0, 0)).z, (r * glm::vec3(1, 0, 0)).x));
    EXPECT_NEAR(std::fmod(angle + 360, 360.0f), std::fmod(90 * t, 360.0f), 1e-3f);
    EXPECT_EQ(mesh_transform(scene, 0, t), glm::mat4(1)) << "the floor does not move";
    Scene s = scene_at(scene, t);
    ASSERT_EQ(s.vertices.size(), scene.vertices.size());
    for (const Vertex& v : s.vertices) ASSERT_NEAR(glm::length(v.normal), 1, 1e-6f);
  }
}

}  // namespace slc
