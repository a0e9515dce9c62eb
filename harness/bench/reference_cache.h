// The exact reference (no culling, no interleaving unless asked) of a configuration, cached in
// memory and on disk by a key that holds everything the exact sum depends on (ReferenceId, options.h).
#pragma once
#include "options.h"
#include "render.h"

#include <map>
#include <set>
#include <string>

namespace slc {

// The key, as text: the bytes the GPU sees (frame constants, vertices, materials) of ID's
// settings and INSTANT (the scene posed at ID's time), the effects, the device and driver, and
// the code (this executable and every SPIR-V file) as hashes. Two configurations with the same
// key render the same reference on the same device; seed, delta and bound type do not enter it.
std::string reference_key(const Device& device, const Scene& instant, const ReferenceId& id);

// What rendering references has cost so far (cached ones cost nothing): WORK is their pixels x
// VPL slots, for an estimate of the ones still to come.
struct ReferenceTime {
  int rendered = 0;
  double seconds = 0, work = 0;
};

// The references of one command (a run, a sweep), owned by it: in memory by key, and on disk in
// FOLDER (empty: memory only). An entry on disk is used only when its key file holds the
// configuration's key exactly and the content hash of each of its images; one that does not
// (truncated, replaced, no key file) is reported on stderr, rendered again and replaced. Files are
// written to temporaries and renamed, images before the key file, so several processes may share
// the folder. A folder that cannot be written: a warning, and memory only.
struct ReferenceCache {
  std::string folder;
  std::map<std::string, Rendered> in_memory;  // by reference_key
  ReferenceTime spent;
};
ReferenceCache open_reference_cache(const std::string& folder);
// Keeps in memory only the references of KEYS (reference_key); the disk cache keeps the others.
void keep_references(ReferenceCache& cache, const std::set<std::string>& keys);
// The exact reference ID of INSTANT (the run's scene posed at ID's time), rendered or read once.
const Rendered& reference_for(Device& device, ReferenceCache& cache, const Scene& instant, const ReferenceId& id);

}  // namespace slc
