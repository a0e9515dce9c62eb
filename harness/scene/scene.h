// Scenes: JSON files (scenes/README.md) turned into one flat triangle list with materials.
#pragma once
#include "config.h"
#include "settings.h"
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <vector>

namespace slc {

struct Camera {
  glm::vec3 origin{0, 0, 5}, target{0, 0, 0}, up{0, 1, 0};
  float fov_deg = 40;  // along the smaller image axis
  float near = 0.01f, far = 100;
};

struct SpotLight {
  glm::vec3 position{0}, direction{0, -1, 0};  // direction is unit
  glm::vec3 intensity{1};                      // W/sr on the axis, per channel
  float cutoff_deg = 60, beam_deg = 50;        // full intensity to beam, linear in angle to 0 at cutoff
};

struct Material {
  std::string name;
  glm::vec3 diffuse{0};   // Lambertian albedo
  glm::vec3 f0{0};        // specular colour; zero means no glossy lobe
  float alpha = 1;        // alpha of D, in (0, 1]
  int ndf = SLC_NDF_GGX;  // normal distribution of the glossy lobe: GGX, Beckmann or Blinn-Phong
};

struct Vertex {
  glm::vec3 pos;
  float material;  // index into Scene::materials
  glm::vec3 normal;
  float pad;
};

// Animation (scenes/README.md, "animation"): keyframe tracks over a looping time line.
enum class Interpolation { linear, smooth };  // smooth: smoothstep-eased segments, zero speed at every key

struct Track {
  enum class Target { light_position, light_direction, camera_origin, camera_target, mesh_rotation, mesh_translation };
  Target target = Target::light_position;
  std::string name;  // as the file writes it: "light.position", "meshes[ring].rotation"...
  size_t mesh = 0;   // index into Scene::meshes (mesh targets only)
  Interpolation interpolation = Interpolation::linear;
  std::vector<float> times;           // strictly increasing, in [0, duration]
  std::vector<glm::vec3> values;      // rotation: x = angle in degrees; direction: unit
  glm::vec3 axis{0, 1, 0}, pivot{0};  // rotation only: unit axis through pivot
};

struct Animation {
  float duration = 0;    // seconds; time loops: tracks see t mod duration
  float frame_step = 0;  // seconds between frames unless --time-step says otherwise
  std::vector<Track> tracks;
};

struct MeshRange {   // a mesh of the file as a range of Scene::vertices
  std::string name;  // its "name", or empty
  size_t first = 0, count = 0;
};

struct Scene {
  std::string name;  // file stem
  std::string path;  // the JSON file it came from
  std::string description;
  Camera camera;
  SpotLight light;
  std::vector<Material> materials;
  std::vector<Vertex> vertices;  // triangle list, 3 per triangle
  // The file's "render" defaults (size, RSM, interleave, error_bound as delta, dmin) over
  // FrameSettings' own; a run's parameters override them (bench/options.h: resolve).
  FrameSettings defaults;
  std::vector<std::string> effects;        // as the file declares them (direct, diffuse, glossy); empty: derived
  glm::vec3 bounds_min{0}, bounds_max{0};  // of every vertex
  std::vector<MeshRange> meshes;           // in file order
  // Present when the file has "animation"; camera, light and vertices above are then the rest
  // pose (the file's values), and scene_at() gives the scene at an instant.
  std::optional<Animation> animation;
};

// NAME is a built-in scene (scenes/NAME.json) or a path to a JSON file. ASSETS is the folder
// that relative asset paths (OBJ, PLY) resolve against when they are not next to the scene.
// Throws slc::Error naming the file, field and value on any bad input.
Scene load_scene(const std::string& name_or_path, const std::string& assets_dir = "");

// Uniformly scales geometry, camera, light position and dmin by S: with delta / S^2, a scene
// scaled by 1e-3 or 1e3 must give the same image scaled by 1/S^2 (Core.ScaledSceneScalesImage).
void scale_scene(Scene& scene, float s);

// A track's value at time T (seconds, already inside [0, duration]): clamped to the first and
// last keys outside them; linear or smoothstep-eased between keys; directions by slerp (unit).
glm::vec3 track_value(const Track& track, float t);
// Where T (any finite time) falls in the animation's loop: T mod duration, in [0, duration).
float animation_time(const Animation& animation, double t);
// Rigid transform of mesh MESH at animation time T (identity when no track moves it):
// p -> pivot + R (p - pivot) + translation.
glm::mat4 mesh_transform(const Scene& scene, size_t mesh, float t);
// Does the animation move geometry (so vertices change between frames), or only light/camera.
bool animates_meshes(const Scene& scene);
// The scene at time T as a static snapshot (no animation): camera, light, posed vertices and
// their bounds. A static scene is returned unchanged. Throws slc::Error when the pose is
// degenerate (camera origin on its target, up along the view direction).
Scene scene_at(const Scene& scene, double t);

// Does a triangle of the scene use a material with a glossy (GGX) lobe, or a diffuse one.
bool has_glossy(const Scene& scene);
bool has_diffuse(const Scene& scene);

}  // namespace slc
