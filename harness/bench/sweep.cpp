#include "sweep.h"
#include "error.h"
#include "record.h"
#include "images.h"
#include "parameters.h"
#include "reference_cache.h"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <map>
#include <optional>
#include <set>

namespace slc {

using nlohmann::json;

template <class T>
static std::vector<T> axis(const json& plan, const std::string& path, const char* key, std::vector<T> fallback) {
  if (!plan.contains(key)) return fallback;
  const json& v = plan[key];
  if (!v.is_array() || v.empty())
    throw Error(fmt::format("{}: {}: {}: must be a non-empty array", path, key, v.dump()));
  std::vector<T> out;
  for (size_t i = 0; i < v.size(); ++i) {
    try {
      out.push_back(v[i].get<T>());
    } catch (const json::exception&) {
      throw Error(fmt::format("{}: {}[{}]: {}: wrong type", path, key, i, v[i].dump()));
    }
  }
  return out;
}

// One product of axes; PATH names it in messages ("plan.json" or "plan.json: parts[2]"). The
// fields are the parameter table's plan fields, plus the scenes and backends that every run names.
static std::vector<RunOptions> expand_product(const json& plan, const std::string& path) {
  if (!plan.is_object()) throw Error(fmt::format("{}: a plan is a JSON object", path));
  std::map<std::string, const Parameter*> fields;
  for (const Parameter& p : parameters()) fields[p.plan] = &p;
  for (auto& [key, value] : plan.items())
    if (!fields.count(key) && key != "description" && key != "scenes" && key != "backends")
      throw Error(fmt::format("{}: {}: unknown field", path, key));
  if (!plan.contains("scenes")) throw Error(fmt::format("{}: scenes: missing field", path));

  auto scenes = axis<std::string>(plan, path, "scenes", {});
  auto backends = axis<std::string>(plan, path, "backends", {"all"});
  if (backends == std::vector<std::string>{"all"}) backends = backend_names();
  for (auto& b : backends) {
    auto known = backend_names();
    if (std::find(known.begin(), known.end(), b) == known.end())
      throw Error(fmt::format("{}: backends: {}: unknown backend", path, b));
  }
  // One value of a plan-wide parameter; each value of an axis, one run each (null: not given).
  RunOptions base;
  std::vector<std::pair<const Parameter*, std::vector<json>>> axes;
  for (const Parameter& p : parameters()) {
    std::string where = path + ": " + p.plan;
    if (!p.axis) {
      if (plan.contains(p.plan)) apply(base, p, checked(p, plan[p.plan], where));
      continue;
    }
    std::vector<json> values = axis<json>(plan, path, p.plan, {nullptr});
    if (plan.contains(p.plan))
      for (json& v : values) v = checked(p, v, where);
    axes.emplace_back(&p, values);
  }
  // The product, the scene outermost and the backend innermost, axes in the table's order.
  std::vector<RunOptions> runs;
  std::vector<size_t> at(axes.size(), 0);
  for (auto& scene : scenes)
    while (true) {
      RunOptions o = base;
      o.scene = scene;
      for (size_t a = 0; a < axes.size(); ++a)
        if (!axes[a].second[at[a]].is_null()) apply(o, *axes[a].first, axes[a].second[at[a]]);
      o.in_plan = true;
      for (auto& backend : backends) runs.push_back(o), runs.back().backends = {backend};
      size_t a = axes.size();
      while (a > 0 && ++at[a - 1] == axes[a - 1].second.size()) at[--a] = 0;
      if (a == 0) break;
    }
  return runs;
}

json read_plan(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw Error(fmt::format("{}: cannot open the plan", path));
  try {
    return json::parse(file);
  } catch (const json::parse_error& e) {
    throw Error(fmt::format("{}: malformed JSON: {}", path, e.what()));
  }
}

std::vector<RunOptions> expand_plan(const std::string& path) { return expand_plan(read_plan(path), path); }

// A plan is one product of axes, or "parts": several, each a plan whose absent fields are the
// top level's (so shared settings are written once).
std::vector<RunOptions> expand_plan(const json& definition, const std::string& path) {
  if (!definition.is_object() || !definition.contains("parts")) return expand_product(definition, path);
  json plan = definition;
  const json parts = plan["parts"];
  if (!parts.is_array() || parts.empty()) throw Error(fmt::format("{}: parts: must be a non-empty array", path));
  plan.erase("parts");
  std::vector<RunOptions> runs;
  std::set<std::string> ids;
  for (size_t i = 0; i < parts.size(); ++i) {
    std::string where = fmt::format("{}: parts[{}]", path, i);
    if (!parts[i].is_object() || parts[i].contains("parts"))
      throw Error(fmt::format("{}: must be a plan object without parts of its own", where));
    json merged = plan;
    merged.update(parts[i]);
    for (RunOptions& o : expand_product(merged, where)) {
      if (!ids.insert(config_id(o)).second)  // --resume could not tell the two apart
        throw Error(fmt::format("{}: {}: a configuration of an earlier part again", where, config_id(o)));
      runs.push_back(std::move(o));
    }
  }
  return runs;
}

std::string plan_hash(const json& plan) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : plan.dump()) h = (h ^ c) * 1099511628211ull;
  return fmt::format("{:016x}", h);
}

Shard parse_shard(const std::string& text) {
  Shard s;
  size_t slash = text.find('/');
  auto number = [&](size_t begin, size_t end, int& out) {
    auto [ptr, ec] = std::from_chars(text.data() + begin, text.data() + end, out);
    return ec == std::errc() && ptr == text.data() + end && begin < end;
  };
  if (slash == std::string::npos || !number(0, slash, s.index) || !number(slash + 1, text.size(), s.count) ||
      s.count < 1 || s.index < 1 || s.index > s.count)
    throw Error(fmt::format("--shard: {}: expected K/N with 1 <= K <= N, e.g. 2/8", text));
  return s;
}

std::string comparison_key(const RunOptions& o) {
  json p = recorded_parameters(o);
  for (const Parameter& q : backend_parameters()) p.erase(q.key);
  return o.scene + " " + p.dump();
}

// Runs whose exact references are the same (ReferenceId, options.h: one per scene, resolution,
// RSM, dmin, effects, alpha and instant) form one group, which renders its reference once. A group's
// cost estimates the pixel-VPL pairs it evaluates: per run pixels x VPL slots x frames /
// interleave^2 (a pixel sees one subset), and its exact reference once. A group whose runs alone
// cost more than a chunk (half a shard's share of the total: then chunks pack well) would hold a
// shard up, so its runs are split into the fewest chunks that fit with the reference (at most one
// per run and per shard), each chunk charged the reference again: every shard that gets one
// renders it, unless another shard has cached it first (the cache is shared and written
// atomically). A group whose reference alone exceeds a chunk stays whole: copies would cost more
// than they spread. Chunks go, costliest first, to the least loaded shard (longest-processing-time
// first). Integer costs, ties broken by key and chunk: the same plan and N give the same shards on
// every machine.
std::vector<int> assign_shards(const std::vector<RunOptions>& runs, int count, SceneFiles* files) {
  struct Group {
    std::string key;
    uint64_t reference = 0, own = 0;  // own: its runs' cost
    // (cost, runs): a run, or the runs of one comparison timed together (repeats > 1), which no
    // split divides.
    std::vector<std::pair<uint64_t, std::vector<size_t>>> runs;
    std::map<std::string, size_t> together;  // comparison_key -> its entry of runs
  };
  std::vector<Group> groups;
  std::map<std::string, size_t> index;
  SceneFiles here;
  SceneFiles& scenes = files ? *files : here;
  std::set<std::string> unloadable;  // their runs will fail
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunOptions& o = runs[i];
    bool loaded = false;
    if (!unloadable.count(o.scene)) try {
        scenes.get(o.scene, o.assets);
        loaded = true;
      } catch (const Error&) {
        unloadable.insert(o.scene);
      }
    std::string key = "unloadable|" + o.scene + "|" + (o.alpha ? fmt::format("{}", *o.alpha) : "scene");
    uint64_t cost = 1, reference = 0;
    if (loaded) {
      RunConfig c = resolve(scenes.prepared(o), o);
      const FrameSettings& s = c.frame.settings;
      const Effects& e = c.frame.effects;
      key = c.references[0].text();
      uint64_t pairs = uint64_t(s.width) * uint64_t(s.height) * uint64_t(s.rsm) * uint64_t(s.rsm) *
                       std::max<uint64_t>(1, uint64_t(e.diffuse) + uint64_t(e.glossy));
      cost = std::max<uint64_t>(1, pairs * frames_rendered(c) / uint64_t(s.interleave * s.interleave));
      reference = o.errors ? pairs : 0;
    }
    auto [it, added] = index.emplace(key, groups.size());
    if (added) groups.push_back({key, 0, 0, {}});
    Group& g = groups[it->second];
    g.reference = std::max(g.reference, reference), g.own += cost;
    size_t unit = g.runs.size();
    if (o.repeats > 1) unit = g.together.emplace(comparison_key(o), unit).first->second;
    if (unit == g.runs.size()) g.runs.push_back({0, {}});
    g.runs[unit].first += cost, g.runs[unit].second.push_back(i);
  }
  uint64_t total = 0;
  for (const Group& g : groups) total += g.reference + g.own;
  uint64_t chunk_size = total / uint64_t(count) / 2 + 1;

  struct Chunk {
    uint64_t cost = 0;
    size_t group = 0, part = 0;
    std::vector<size_t> runs;
  };
  std::vector<Chunk> chunks;
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    Group& g = groups[gi];
    uint64_t room = chunk_size - std::min(g.reference, chunk_size);  // for runs beside the reference
    size_t parts = g.own <= chunk_size || room == 0
                       ? 1
                       : size_t(std::min<uint64_t>({(g.own + room - 1) / room, g.runs.size(), uint64_t(count)}));
    // The group's runs, costliest first, each to its lightest chunk.
    std::stable_sort(g.runs.begin(), g.runs.end(), [](auto& a, auto& b) { return a.first > b.first; });
    std::vector<Chunk> pieces(parts);
    for (size_t k = 0; k < parts; ++k) pieces[k] = {g.reference, gi, k, {}};
    for (auto& [cost, unit] : g.runs) {
      auto lighter = [](const Chunk& a, const Chunk& b) { return a.cost < b.cost; };
      Chunk& lightest = *std::min_element(pieces.begin(), pieces.end(), lighter);
      lightest.cost += cost;
      lightest.runs.insert(lightest.runs.end(), unit.begin(), unit.end());
    }
    chunks.insert(chunks.end(), pieces.begin(), pieces.end());
  }
  std::sort(chunks.begin(), chunks.end(), [&](const Chunk& a, const Chunk& b) {
    if (a.cost != b.cost) return a.cost > b.cost;
    if (groups[a.group].key != groups[b.group].key) return groups[a.group].key < groups[b.group].key;
    return a.part < b.part;
  });
  std::vector<uint64_t> load(size_t(count), 0);
  std::vector<int> shard(runs.size(), 0);
  for (const Chunk& c : chunks) {
    int least = int(std::min_element(load.begin(), load.end()) - load.begin());
    load[size_t(least)] += c.cost;
    for (size_t i : c.runs) shard[i] = least;
  }
  return shard;
}

json shard_json(const Shard& s) { return {{"index", s.index}, {"count", s.count}}; }

int sweep(Device& device, const SweepOptions& s, SceneFiles* files) {
  SceneFiles here;
  SceneFiles& scenes = files ? *files : here;
  json definition = read_plan(s.plan);
  std::vector<RunOptions> runs = expand_plan(definition, s.plan);
  for (auto& o : runs) o.assets = s.assets, o.allow_long = s.allow_long;
  std::vector<int> shard_of =
      s.shard.count > 1 ? assign_shards(runs, s.shard.count, &scenes) : std::vector<int>(runs.size(), 0);
  json results = results_header(device);
  results["plan"] = {{"path", s.plan}, {"definition", definition}, {"hash", plan_hash(definition)}};
  results["shard"] = shard_json(s.shard);
  std::set<std::string> done;
  if (s.resume && std::filesystem::exists(s.out)) {
    std::ifstream file(s.out);
    json previous;
    try {
      previous = json::parse(file);
      for (auto& r : previous.at("runs"))
        if (r.value("status", "") != "failed") done.insert(r.at("config_id").get<std::string>());
    } catch (const json::exception& e) {
      throw Error(fmt::format("{}: --resume: not a results file of a sweep: {}", s.out, e.what()));
    }
    // Another plan's or another shard's runs must not be mixed into this one.
    json was = {previous.value(json::json_pointer("/plan/hash"), json()), previous.value("shard", json())};
    if (was != json{results["plan"]["hash"], results["shard"]})
      throw Error(fmt::format(
          "{}: --resume: plan.hash {}, shard {}: written by another plan or shard than {} "
          "(plan.hash {}, shard {})",
          s.out, was[0].dump(), was[1].dump(), s.plan, results["plan"]["hash"].dump(), results["shard"].dump()));
    results["runs"] = json::array();  // a failed run is done again
    for (auto& r : previous["runs"])
      if (done.count(r["config_id"].get<std::string>())) results["runs"].push_back(r);
  }
  // Next to the results file: "r.json" has no parent path, and its cache is ./cache, not /cache.
  ReferenceCache references = open_reference_cache((std::filesystem::path(s.out).parent_path() / "cache").string());
  int failed = 0;
  auto start = std::chrono::steady_clock::now();
  size_t ran = 0;
  // The runs to do, each resolved once (a run that cannot be fails, and says why, when its turn
  // comes); their images each in a folder of their own.
  std::vector<size_t> mine;
  for (size_t i = 0; i < runs.size(); ++i)
    if (shard_of[i] == s.shard.index - 1 && !done.count(config_id(runs[i]))) {
      mine.push_back(i);
      runs[i].images = s.images.empty() ? "" : fmt::format("{}/{:04}", s.images, i);
    }
  // With repeats > 1 the methods of one comparison (runs that differ only in their backend and its
  // options) render together in one run_all, so that each round of repeats times them in turn: a
  // variant from a later part of the plan is brought up to the first of them. Records of the others
  // wait in `rendered` for their turn.
  std::vector<std::string> comparison(runs.size());
  for (size_t i : mine) comparison[i] = comparison_key(runs[i]);
  for (size_t n = 0; n < mine.size(); ++n) {
    if (runs[mine[n]].repeats < 2) continue;
    const std::string& key = comparison[mine[n]];
    auto later =
        std::stable_partition(mine.begin() + long(n) + 1, mine.end(), [&](size_t i) { return comparison[i] == key; });
    n = size_t(later - mine.begin()) - 1;
  }
  size_t todo = mine.size();
  std::vector<std::optional<RunConfig>> configs;
  std::vector<std::string> unresolved(todo);
  for (size_t n = 0; n < todo; ++n) try {
      configs.push_back(resolve(runs[mine[n]], &scenes));
    } catch (const Error& e) {
      configs.emplace_back();
      unresolved[n] = e.what();
    }
  // The references still to render (by ReferenceId::text) and their cost, for the ETA; and the
  // keys of every run to do, so that memory keeps only those still to be used.
  std::map<std::string, double> pending;
  std::vector<std::vector<std::string>> keys(todo);
  for (size_t n = 0; n < todo; ++n) {
    if (!configs[n] || !configs[n]->used.errors) continue;
    for (const ReferenceId& id : configs[n]->references) pending[id.text()] = id.work();
    try {
      keys[n] = reference_keys(device, *configs[n]);
    } catch (const Error&) {  // the run fails, and says why, when its turn comes
    }
  }
  // A fault for tests: the device is lost in the runs whose config_id contains this text.
  const char* lose = getenv("SLC_INJECT_DEVICE_LOST");
  auto together_with = [&](size_t a, size_t b) { return runs[a].repeats > 1 && comparison[a] == comparison[b]; };
  std::map<size_t, json> rendered;
  for (size_t n = 0; n < todo; ++n) {
    size_t i = mine[n];
    const RunOptions& o = runs[i];
    std::string id = config_id(o);
    // ETA: the runs' own time per run, plus the references still to render at the rate of those
    // rendered so far (none rendered yet: cached, or not known yet).
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const ReferenceTime& refs = references.spent;
    double own = ran ? (elapsed - refs.seconds) / double(ran) * double(todo - ran) : 0, left = 0;
    for (auto& [key, work] : pending) left += work;
    double eta = own + (refs.work > 0 ? left * refs.seconds / refs.work : 0);
    fmt::print(stderr, "[{}/{}] {}  elapsed {:.0f}s  ETA {:.0f}s{}\n", ran + 1, todo, id, elapsed, eta,
               refs.work > 0 || pending.empty() ? "" : " + references");
    if (configs[n] && o.errors)
      for (const ReferenceId& ref : configs[n]->references) pending.erase(ref.text());
    std::vector<size_t> together{i};
    while (n + together.size() < todo && together_with(i, mine[n + together.size()]))
      together.push_back(mine[n + together.size()]);
    json record;
    auto fail = [&](const std::string& why) {
      ++failed;
      fmt::print(stderr, "  failed: {}\n", why);
      record = failed_record(o, why);
    };
    if (lose && *lose && id.find(lose) != std::string::npos) device.lost = true;  // until it is created again
    // The pipeline cache keeps what a configuration compiled: kept over a sweep, it would grow with it.
    if (n > 0 && comparison[i] != comparison[mine[n - 1]]) reset_pipeline_cache(device);
    try {
      if (rendered.count(i)) {
        record = std::move(rendered[i]);
        rendered.erase(i);
      } else {
        if (!configs[n]) throw Error(unresolved[n]);
        std::vector<json> records;
        std::vector<const RunConfig*> all;
        for (size_t k = 0; k < together.size() && configs[n + k]; ++k) all.push_back(&*configs[n + k]);
        if (all.size() == together.size() && all.size() > 1) try {
            records = run_all(device, all, references);
          } catch (const Error&) {  // alone: the others go on alone too
          }
        if (records.empty()) records = run_all(device, *configs[n], references);
        record = records.at(0);
        for (size_t k = 1; k < records.size(); ++k) rendered[together[k]] = std::move(records[k]);
      }
    } catch (const Error& e) {
      fail(e.what());
    } catch (const DeviceLost& e) {  // e.g. a watchdog ended a submit: this run is lost, not the sweep
      fail(e.what());
      fmt::print(stderr, "  creating the device again\n");
      recreate_device(device);
    }
    results["runs"].push_back(record);
    write_file_atomic(s.out, results.dump(2) + "\n");
    ++ran;
    std::set<std::string> still_used;
    for (size_t k = ran; k < keys.size(); ++k) still_used.insert(keys[k].begin(), keys[k].end());
    keep_references(references, still_used);
  }
  if (todo == 0) write_file_atomic(s.out, results.dump(2) + "\n");
  return failed;
}

}  // namespace slc
