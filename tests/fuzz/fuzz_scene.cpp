// libFuzzer target for the scene loader (JSON + OBJ). An input is a scene JSON, optionally
// followed by a line "----obj----" and the text of fuzz.obj, which the scene may load as a
// mesh. Every input must end in success or one slc::Error: any other exception, crash,
// hang or sanitizer report is a finding.
#include "error.h"
#include "scene.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("slc_fuzz_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::string input(reinterpret_cast<const char*>(data), size);
  const std::string marker = "\n----obj----\n";
  size_t split = input.find(marker);
  std::ofstream(dir / "scene.json", std::ios::binary | std::ios::trunc) << input.substr(0, split);
  std::ofstream(dir / "fuzz.obj", std::ios::binary | std::ios::trunc)
      << (split == std::string::npos ? "" : input.substr(split + marker.size()));
  try {
    slc::load_scene((dir / "scene.json").string(), dir.string());
  } catch (const slc::Error&) {
  }
  return 0;
}
