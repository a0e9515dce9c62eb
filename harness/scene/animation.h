// The scene file's "animation" section (scenes/README.md); scene.h has the types and scene_at().
#pragma once
#include "scene_json.h"

namespace slc::scene_detail {

// Read after the meshes: tracks name them.
Animation animation(const Node& n, const Scene& scene);

}  // namespace slc::scene_detail
