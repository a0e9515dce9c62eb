// The validating JSON reader of the scene loader: a value with its field path, so that every
// check can name the file, the field and the offending value in one slc::Error.
#pragma once
#include "error.h"
#include "scene.h"

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace slc::scene_detail {

using json = nlohmann::json;

inline std::string show(float x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

inline std::string show(glm::vec3 v) {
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
    require(i >= min && i <= max,
            max == INT_MAX ? "must be an integer >= " + std::to_string(min)
                           : "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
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

// Throws the error of unparsable TEXT from FILE: line, column and the field it was in.
[[noreturn]] void fail_parse(const std::string& file, const std::string& text);

}  // namespace slc::scene_detail
