// The asset folder of the tests (Sponza, the bunny): $SLC_ASSETS, else ../shared/assets beside
// the project. A test that needs an asset skips only when that folder is absent; any other
// error (a broken scene file, material map or mesh import) fails it.
#pragma once
#include <cstdlib>
#include <filesystem>
#include <string>

namespace slc::test {

inline std::string asset_dir() {
  const char* env = std::getenv("SLC_ASSETS");
  return env ? env : SLC_SOURCE_DIR "/../shared/assets";
}
inline bool assets_present() { return std::filesystem::is_directory(asset_dir()); }

}  // namespace slc::test

// Skips the calling test when the asset folder is absent, naming where it looked.
#define SLC_SKIP_WITHOUT_ASSETS()   \
  if (!slc::test::assets_present()) \
  GTEST_SKIP() << "no asset folder at " << slc::test::asset_dir() << " (set SLC_ASSETS, see scenes/README.md)"
