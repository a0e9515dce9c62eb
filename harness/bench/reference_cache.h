// The exact reference (no culling, no interleaving unless asked) of a configuration, cached in
// memory and on disk by a key that holds everything the exact sum depends on.
#pragma once
#include "run.h"

#include <set>
#include <string>

namespace slc {

// The key, as text: the bytes the GPU sees (frame constants, vertices, materials), the effects,
// the device and driver, and the code (this executable and every SPIR-V file) as hashes. Two
// configurations with the same key render the same reference on the same device.
std::string reference_key(const Device& device, const Scene& scene, const FrameSettings& settings,
                          const Effects& effects);

// Folder of the on-disk cache (empty: memory only). An entry is used only when its key file
// holds the configuration's key exactly and the content hash of each of its images; one that does
// not (truncated, replaced, no key file) is reported on stderr, rendered again and replaced. Files
// are written to temporaries and renamed, images before the key file, so several processes may
// share the folder. A folder that cannot be written: a warning, and memory only.
void set_reference_cache(const std::string& folder);
// Keeps in memory only the references of KEYS (reference_key); the disk cache keeps the others.
void keep_references(const std::set<std::string>& keys);
// What rendering references has cost so far in this process (cached ones cost nothing): WORK is
// their pixels x VPL slots, for an estimate of the ones still to come.
struct ReferenceTime {
  int rendered = 0;
  double seconds = 0, work = 0;
};
ReferenceTime reference_time();

// The exact reference of a configuration; SETTINGS' seed, delta and bound type do not matter.
const Rendered& reference_for(Device& device, const Scene& scene, FrameSettings settings, const Effects& effects);

}  // namespace slc
