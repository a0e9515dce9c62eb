// slcbench merge: one results file from the shards of one sweep (slcbench sweep --shard K/N).
#pragma once
#include <string>
#include <vector>

namespace slc {

struct MergeOptions {
  std::string out, assets;
  std::vector<std::string> inputs;
};

// Checks that the inputs are shards of one plan by one build, refuses a configuration found
// twice, writes OUT with the runs in plan order, each keeping its shard's device, and lists
// the configurations no input holds (on stderr and in OUT's "missing"). Returns their number;
// throws slc::Error (and writes nothing) on bad input.
size_t merge(const MergeOptions& options);

}  // namespace slc
