#include "merge.h"
#include "error.h"
#include "images.h"
#include "sweep.h"

#include <algorithm>
#include <ctime>
#include <fmt/core.h>
#include <fstream>
#include <map>

namespace slc {

using nlohmann::json;

static json read_shard(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw Error(fmt::format("{}: cannot open", path));
  json r;
  try {
    r = json::parse(file);
  } catch (const json::parse_error& e) {
    throw Error(fmt::format("{}: malformed JSON: {}", path, e.what()));
  }
  for (const char* field :
       {"/tool", "/device", "/runs", "/plan/definition", "/plan/hash", "/shard/index", "/shard/count"})
    if (!r.is_object() || !r.contains(json::json_pointer(field))) {
      std::string name = field + 1;
      std::replace(name.begin(), name.end(), '/', '.');
      throw Error(fmt::format("{}: {}: missing: not the results of a slcbench sweep", path, name));
    }
  if (plan_hash(r["plan"]["definition"]) != r["plan"]["hash"])
    throw Error(
        fmt::format("{}: plan.hash: {}: does not match plan.definition (edited?)", path, r["plan"]["hash"].dump()));
  return r;
}

size_t merge(const MergeOptions& m) {
  if (m.inputs.empty()) throw Error("merge: no input files");
  std::vector<json> shards;
  for (const std::string& path : m.inputs) shards.push_back(read_shard(path));
  const json& first = shards[0];
  const std::string& first_path = m.inputs[0];
  std::map<int, std::string> seen_shards;
  for (size_t f = 0; f < shards.size(); ++f) {
    const json& r = shards[f];
    const std::string& path = m.inputs[f];
    if (r["plan"]["hash"] != first["plan"]["hash"])
      throw Error(fmt::format("{}: plan.hash: {}: another plan than {}'s ({})", path, r["plan"]["hash"].dump(),
                              first_path, first["plan"]["hash"].dump()));
    if (r["tool"] != first["tool"])
      throw Error(fmt::format("{}: tool: {}: another build than {}'s ({})", path, r["tool"].dump(), first_path,
                              first["tool"].dump()));
    if (r["shard"]["count"] != first["shard"]["count"])
      throw Error(fmt::format("{}: shard.count: {}: {} has {}", path, r["shard"]["count"].dump(), first_path,
                              first["shard"]["count"].dump()));
    auto [it, added] = seen_shards.emplace(r["shard"]["index"].get<int>(), path);
    if (!added) throw Error(fmt::format("{}: shard: {}: the same shard as {}", path, r["shard"].dump(), it->second));
  }

  std::string plan_path = first["plan"].value("path", first_path);
  std::vector<RunOptions> plan = expand_plan(first["plan"]["definition"], plan_path);
  std::map<std::string, size_t> position;  // config_id -> index in the plan
  for (size_t i = 0; i < plan.size(); ++i) position[config_id(plan[i])] = i;
  std::vector<json> runs(plan.size());
  std::vector<std::string> source(plan.size());
  json inputs = json::array();
  for (size_t f = 0; f < shards.size(); ++f) {
    const std::string& path = m.inputs[f];
    const json& r = shards[f];
    for (size_t k = 0; k < r["runs"].size(); ++k) {
      json run = r["runs"][k];
      std::string id = run.value("config_id", "");
      auto it = position.find(id);
      if (it == position.end())
        throw Error(fmt::format("{}: runs[{}].config_id: \"{}\": not a configuration of the plan", path, k, id));
      if (!runs[it->second].is_null())
        throw Error(
            fmt::format("{}: runs[{}].config_id: \"{}\": a duplicate (also in {})", path, k, id, source[it->second]));
      run["device"] = r["device"];
      runs[it->second] = run;
      source[it->second] = path;
    }
    inputs.push_back({{"path", path},
                      {"shard", r["shard"]},
                      {"created", r.value("created", "")},
                      {"device", r["device"].value("name", "")},
                      {"runs", r["runs"].size()}});
  }

  int count = first["shard"]["count"].get<int>();
  std::vector<int> shard_of(plan.size(), 0);
  if (count > 1) {
    for (auto& o : plan) o.assets = m.assets;
    shard_of = assign_shards(plan, count);
  }
  json missing = json::array(), merged = json::array();
  for (size_t i = 0; i < plan.size(); ++i) {
    if (runs[i].is_null()) {
      missing.push_back(config_id(plan[i]));
      fmt::print(stderr, "slcbench merge: missing (shard {}/{}): {}\n", shard_of[i] + 1, count, config_id(plan[i]));
    } else {
      merged.push_back(runs[i]);
    }
  }

  char stamp[32];
  std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  json out = {{"schema_version", first["schema_version"]},
              {"tool", first["tool"]},
              {"created", stamp},
              {"device", first["device"]},
              {"plan", first["plan"]},
              {"merged", inputs},
              {"missing", missing},
              {"runs", merged}};
  write_file_atomic(m.out, out.dump(2) + "\n");
  return missing.size();
}

}  // namespace slc
