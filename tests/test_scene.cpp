// Scene loader: built-in scenes, the triangle conventions, and one clear error per bad input.
#include "error.h"
#include "scene.h"

#include <glm/gtc/constants.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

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

void expect_error(const std::string& path, const std::vector<std::string>& parts,
                  const std::string& assets = "") {
  std::string message = error_of(path, assets);
  for (const std::string& part : parts)
    EXPECT_NE(message.find(part), std::string::npos) << "\"" << part << "\" not in: " << message;
}

// valid.json with the value at POINTER replaced, written next to the fixtures' temp copy.
std::string variant(const std::string& pointer, const json& value) {
  std::ifstream in(kData + "valid.json");
  json j = json::parse(in);
  j[json::json_pointer(pointer)] = value;
  std::string path = testing::TempDir() + "variant.json";
  std::ofstream(path) << j.dump(1);
  return path;
}

glm::vec3 geometric_normal(const slc::Vertex* t) {
  return glm::cross(t[1].pos - t[0].pos, t[2].pos - t[0].pos);
}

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
    if (u >= 0 && v >= 0 && u + v <= 1 && dist > 0 && front && (best < 0 || dist < best))
      best = dist;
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
  for (const char* name : {"cornell-box", "cornell-empty", "glossy-ring"}) {
    slc::Scene s = slc::load_scene(name);
    glm::vec3 d = s.light.direction;
    glm::vec3 t = glm::normalize(glm::cross(d, std::abs(d.x) < 0.9f ? glm::vec3(1, 0, 0)
                                                                     : glm::vec3(0, 0, 1)));
    glm::vec3 b = glm::cross(d, t);
    float c = glm::radians(s.light.cutoff_deg);
    EXPECT_GT(hit(s, s.light.position, d), 0) << name;
    for (int i = 0; i < 16; ++i) {
      float phi = glm::two_pi<float>() * i / 16;
      glm::vec3 w = std::cos(c) * d + std::sin(c) * (std::cos(phi) * t + std::sin(phi) * b);
      if (s.name != "glossy-ring" && w.z > 0) continue;
      EXPECT_GT(hit(s, s.light.position, w), 0) << name << " cone edge " << i;
    }
  }
}

TEST(Scene, SphereAndMirroredBoxFaceOutward) {
  json mirror = {{-1, 0, 0, 3}, {0, 2, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  slc::Scene s = slc::load_scene(
      variant("/meshes/0", {{"type", "box"}, {"material", "grey"}, {"transform", mirror}}));
  ASSERT_EQ(s.vertices.size(), 3u * (12 + 8 * 2 * 3));  // box + sphere with 8 x 4 cells
  expect_ccw(s);
  for (size_t i = 0; i < 36; ++i)
    EXPECT_GT(glm::dot(s.vertices[i].normal, s.vertices[i].pos - glm::vec3(3, 0, 0)), 0);
  for (size_t i = 36; i < s.vertices.size(); ++i)
    EXPECT_NEAR(glm::dot(s.vertices[i].normal, s.vertices[i].pos - glm::vec3(0, 0.5f, 0)), 0.25f,
                1e-5);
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
  std::string path =
      variant("/meshes/0", {{"type", "mesh"}, {"material", "grey"}, {"file", "tiny.obj"}});
  expect_error(path, {"variant.json", "meshes[0].file", "\"tiny.obj\"", "--assets DIR",
                      "SLC_ASSETS"});
  EXPECT_EQ(slc::load_scene(path, kData).vertices.size(), 6u + 8 * 2 * 3 * 3);
}

// The real asset folder beside the project, where a checkout has one (../shared/assets).
TEST(Scene, BunnyPlyFromAssets) {
  std::string assets = SLC_SOURCE_DIR "/../shared/assets";
  if (!std::filesystem::exists(assets + "/bunny/bun_zipper_res4.ply")) GTEST_SKIP() << assets;
  slc::Scene s = slc::load_scene(variant("/meshes/0", {{"type", "mesh"},
                                                       {"material", "grey"},
                                                       {"file", "bunny/bun_zipper_res4.ply"}}),
                                 assets);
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
  EXPECT_FALSE(slc::has_glossy(slc::load_scene(
      variant("/meshes/1", {{"type", "box"}, {"material", "grey"}}))));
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
      {"unknown-material.json",
       {"unknown-material.json", "meshes[0].material", "\"blue\"", "grey"}},
      {"unknown-type.json", {"unknown-type.json", "meshes[1].type: \"cone\" is not a type"}},
      {"missing-mesh.json",
       {"missing-mesh.json", "meshes[2].file", "bunny/no-such-bunny.ply",
        "tests/data/scenes/bunny/no-such-bunny.ply", "--assets DIR", "SLC_ASSETS"}},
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
  json torus = {{"type", "torus"},       {"material", "grey"},   {"center", {0, 0, 0}},
                {"axis", {0, 1, 0}},      {"major_radius", 0.5}, {"minor_radius", 1}};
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
      {"/meshes/1/segments", 2, "meshes[1].segments: 2 must be an integer >= 3"},
      {"/meshes/1/corners", 1, "meshes[1].corners: unknown field"},
      {"/meshes/0/normal", {0, -1, 0}, "meshes[0].normal: [0,-1,0] disagrees with the winding"},
      {"/meshes/0/corners/2", {1, 0.5, -1}, "meshes[0].corners: "},
      {"/meshes/0/corners/2", {-1, 0, 1}, "is degenerate"},
      {"/meshes/0/transform", {{1, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}},
       "meshes[0].transform: [[1,0,0,0],[0,0,0,0],[0,0,1,0],[0,0,0,1]] is singular"},
      {"/meshes/0/transform", {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 1, 1}},
       "meshes[0].transform[3]: [0,0,1,1] must be [0, 0, 0, 1]"},
      {"/meshes/1", torus, "meshes[1].minor_radius: 1 must be < major_radius"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.pointer);
    expect_error(variant(c.pointer, c.value), {"variant.json", c.message});
  }
}

} // namespace
