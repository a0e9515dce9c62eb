#include "scene_json.h"

namespace slc::scene_detail {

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
  if (size_t c = why.find("column "); c != std::string::npos) why = why.substr(why.find(": ", c) + 2);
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
  throw Error(file + ": bad JSON at line " + std::to_string(line) + ", column " + std::to_string(column) + where +
              ": " + why);
}

}  // namespace slc::scene_detail
