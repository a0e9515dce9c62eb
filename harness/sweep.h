// slcbench sweep: the product of a plan's axes, one record per (configuration, backend),
// rewritten atomically after each run so an interrupted sweep loses at most the run in flight.
#pragma once
#include "run.h"

namespace slc {

struct SweepOptions {
  std::string plan, out, images, assets;
  bool resume = false;
};

// Expands PLAN (a JSON file, scripts/plans/README.md) into runs. Throws slc::Error naming
// the file, field and value on a bad plan.
std::vector<RunOptions> expand_plan(const std::string& path);
// Runs the plan; returns the number of runs that failed.
int sweep(Device& device, const SweepOptions& options);

} // namespace slc
