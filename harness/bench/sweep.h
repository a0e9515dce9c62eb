// slcbench sweep: the product of a plan's axes, one record per (configuration, backend),
// rewritten atomically after each run so an interrupted sweep loses at most the run in flight.
// A sweep can run one shard of its plan (--shard K/N) and `slcbench merge` joins the shards.
#pragma once
#include "run.h"

namespace slc {

struct Shard {
  int index = 1, count = 1;  // the INDEX-th of COUNT parts, 1-based; 1/1: the whole plan
};

struct SweepOptions {
  std::string plan, out, images, assets;
  bool resume = false;
  Shard shard;
  bool allow_long = false;  // RunOptions::allow_long of every run
};

nlohmann::json read_plan(const std::string& path);
// Expands a plan (a JSON file, scripts/plans/README.md) into runs, in the order a sweep renders
// them. Throws slc::Error naming the file (PATH), the field and the value on a bad plan.
std::vector<RunOptions> expand_plan(const std::string& path);
std::vector<RunOptions> expand_plan(const nlohmann::json& plan, const std::string& path);
// FNV-1a (hex) of the plan's compact JSON: results record it, --resume and merge compare it.
std::string plan_hash(const nlohmann::json& plan);

// "K/N" with integers 1 <= K <= N; else slc::Error naming --shard and the text.
Shard parse_shard(const std::string& text);
nlohmann::json shard_json(const Shard& shard);
// The shard (0-based, < COUNT) of every run: deterministic, balanced by estimated cost (pixels x
// VPL slots x frames / interleave^2, and each exact reference once per shard that renders it); the
// runs that share an exact reference stay in one shard unless they cost more than half a shard's
// share (sweep.cpp), and with repeats > 1 the runs of one comparison (comparison_key) stay in one shard.
// FILES: where to read the scenes (null: read here, once each).
std::vector<int> assign_shards(const std::vector<RunOptions>& runs, int count, SceneFiles* files = nullptr);
// The key the runs of one comparison share: its methods differ only in their backend and its options.
// With repeats > 1 they are timed together, round by round (run_all), on one shard.
std::string comparison_key(const RunOptions& o);

// Runs the plan (the runs of options.shard); returns the number of runs that failed. A run that
// loses the device (VK_ERROR_DEVICE_LOST) fails with that reason, and DEVICE is created again
// for the rest. --resume does the failed runs of the file again.
// FILES: the scenes already read (by check_options); each scene file is read once per sweep.
int sweep(Device& device, const SweepOptions& options, SceneFiles* files = nullptr);

}  // namespace slc
