#include "animation.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <map>

namespace slc {
namespace scene_detail {

// "animation": {"duration", "frame_step", "tracks": [...]}, read after the meshes (tracks name them).
static const char* kTargets =
    "light.position, light.direction, camera.origin, camera.target, meshes[NAME].rotation, "
    "meshes[NAME].translation";

static Track track(const Node& n, const Scene& scene, float duration) {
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
      target.fail(target.v.dump() + ": no mesh is named \"" + mesh +
                  "\" (named meshes: " + (named.empty() ? "none; give the mesh a \"name\"" : named) + ")");
    t.mesh = *found;
  }
  bool rotation = t.target == T::mesh_rotation, direction = t.target == T::light_direction;
  if (rotation)
    n.object({"target", "interpolation", "keys", "axis", "pivot"});
  else
    n.object({"target", "interpolation", "keys"});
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
    if (!key.v.is_array() || key.v.size() != 2) key.fail(key.v.dump() + " must be [time, value]");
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

static float ease(Interpolation i, float u) { return i == Interpolation::smooth ? u * u * (3 - 2 * u) : u; }

static glm::vec3 slerp_unit(glm::vec3 a, glm::vec3 b, float u) {
  float angle = std::acos(std::clamp(glm::dot(a, b), -1.0f, 1.0f));
  if (angle < 1e-4f) return glm::normalize(glm::mix(a, b, u));
  float s = std::sin(angle);
  return glm::normalize(a * (std::sin((1 - u) * angle) / s) + b * (std::sin(u * angle) / s));
}

static void check_camera(const Scene& scene, const Camera& c, double t) {
  std::string at = scene.path + ": animation at t = " + show(float(t)) + ": ";
  if (!(glm::length(c.target - c.origin) > 0))
    throw Error(at + "camera.origin " + show(c.origin) + " equals camera.target");
  glm::vec3 view = glm::normalize(c.target - c.origin);
  if (glm::length(glm::cross(c.up, view)) < 1e-3f)
    throw Error(at + "camera.up " + show(c.up) + " is parallel to the view direction " + show(view));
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
        tracks[i].at("target").fail("\"" + t.name + "\" is animated twice (tracks[" + std::to_string(j) +
                                    "] and tracks[" + std::to_string(i) + "])");
    a.tracks.push_back(std::move(t));
  }
  return a;
}

}  // namespace scene_detail

using namespace scene_detail;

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
      m = glm::translate(glm::mat4(1), tr.pivot) *
          glm::rotate(glm::mat4(1), glm::radians(track_value(tr, t).x), tr.axis) *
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
      case T::light_position:
        s.light.position = v;
        break;
      case T::light_direction:
        s.light.direction = glm::normalize(v);
        break;
      case T::camera_origin:
        s.camera.origin = v;
        break;
      case T::camera_target:
        s.camera.target = v;
        break;
      default:
        break;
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

}  // namespace slc
