// Metrics on images with known answers; the stats frame against a CPU recount; a sweep that
// is interrupted and resumed, or run as shards and merged, gives the file an uninterrupted one gives.
#include "error.h"
#include "gpu.h"
#include "merge.h"
#include "metrics.h"
#include "reference_cache.h"
#include "slc_math.h"
#include "sweep.h"

#include <algorithm>
#include <filesystem>
#include <fmt/core.h>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <unistd.h>

using namespace slc;
using namespace slc::test;

static std::vector<float> constant_image(size_t pixels, float value) {
  std::vector<float> v(pixels * 4, value);
  for (size_t i = 3; i < v.size(); i += 4) v[i] = 1;
  return v;
}

TEST(Metrics, KnownAnswers) {
  std::vector<float> ref = constant_image(100, 2.0f), test = constant_image(100, 2.5f);
  ImageError e = image_error(test, ref);
  EXPECT_NEAR(e.rmse, 0.5, 1e-9);
  EXPECT_NEAR(e.rel_mse, 0.25 / (4.0 + kRelMseEpsilon), 1e-9);
  EXPECT_NEAR(e.mean_rel_bias, 0.25, 1e-9);
  EXPECT_NEAR(e.max_abs, 0.5, 1e-9);
  EXPECT_EQ(e.pixels, 100u);
  // Zero-mean noise: RMSE is its amplitude, bias 0; pixels without geometry do not count.
  for (size_t p = 0; p < 100; ++p)
    for (int c = 0; c < 3; ++c) test[p * 4 + c] = 2.0f + (p % 2 ? 0.1f : -0.1f);
  test[4 * 50 + 0] = 1000, ref[4 * 50 + 3] = 0;
  e = image_error(test, ref);
  EXPECT_NEAR(e.rmse, 0.1, 1e-6);
  EXPECT_NEAR(e.mean_rel_bias, 0.1 / 198, 1e-6);  // 50 pixels +0.1, 49 pixels -0.1, over 2 * 99
  EXPECT_EQ(e.pixels, 99u);
  EXPECT_NEAR(e.max_abs, 0.1, 1e-6);
}

// Flicker is the RMS change over the RMS of the frame; the running mean converges to the reference.
TEST(Metrics, TemporalStatsKnownAnswers) {
  std::vector<float> ref = constant_image(10, 2.0f), a = constant_image(10, 2.0f), b = constant_image(10, 2.5f);
  for (auto* image : {&ref, &a, &b}) (*image)[4 * 3 + 3] = 0;  // an uncovered pixel does not count
  b[4 * 3] = 100;
  TemporalStats t(&ref);
  t.add(a.data(), a.size());
  t.add(b.data(), b.size());
  ASSERT_EQ(t.flicker.size(), 2u);
  EXPECT_TRUE(std::isnan(t.flicker[0]));
  EXPECT_NEAR(t.flicker[1], 0.5 / 2.5, 1e-9);
  ASSERT_EQ(t.running_mean_rmse.size(), 2u);
  EXPECT_NEAR(t.running_mean_rmse[0], 0.0, 1e-9);
  EXPECT_NEAR(t.running_mean_rmse[1], 0.25, 1e-6);
  TemporalStats without(nullptr);
  without.add(a.data(), a.size());
  EXPECT_TRUE(without.running_mean_rmse.empty());
}

TEST(Metrics, StatsFrameEqualsCpuRecountPerLobe) {
  Scene scene = load_scene("glossy-ring");
  FrameSettings s = small_frame(scene, 48, 32, 16, 4);
  Device& d = device();
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  auto backend = create_backend(d, "unculled", f.layout, backend_options({}, f.layout));
  GpuTimer timer = create_timer(d, 64);
  render_frame(d, f, *backend, timer, true);
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  std::vector<uint32_t> firsts = read_subset_firsts(f);
  std::vector<gpu::GSample> samples = read_samples(f);
  const uint32_t* stats = static_cast<const uint32_t*>(f.stats.data);
  uint32_t n = f.layout.interleave;
  // Per lobe (diffuse, glossy): what the GPU counted and the CPU recount of the same frame.
  uint64_t gpu_tested[2] = {}, gpu_accepted[2] = {}, cpu_tested[2] = {}, cpu_accepted[2] = {}, near_boundary = 0;
  for (uint32_t y = 0; y < f.layout.shading_height; ++y)
    for (uint32_t x = 0; x < f.layout.shading_width; ++x) {
      size_t i = size_t(y) * f.layout.shading_width + x;
      for (int lobe = 0; lobe < 2; ++lobe)
        gpu_tested[lobe] += stats[4 * i + 2 * lobe], gpu_accepted[lobe] += stats[4 * i + 2 * lobe + 1];
      const gpu::GSample& g = samples[i];
      if (!(g.pos_depth.w > 0)) continue;
      const Material& m = scene.materials[size_t(g.normal_mat.w)];
      glm::vec3 p(g.pos_depth), nz(g.normal_mat), eye(f.data.eye);
      uint32_t subset = x / f.layout.sub_width + n * (y / f.layout.sub_height);
      for (uint32_t j = firsts[subset]; j < firsts[subset + 1]; ++j) {
        auto c = vpl_contribution(unpack_vpl<float>(vpls[j]), p, nz, glm::normalize(eye - p), m.diffuse, m.f0,
                                  std::max(m.alpha, float(SLC_ALPHA_MIN)), s.dmin);
        float xi = vpl_xi(s.seed, j);
        int lobe = vpls[j].pos.w == SLC_KIND_GLOSSY;
        ++cpu_tested[lobe];
        cpu_accepted[lobe] += rr_accept(xi, s.delta, c.d2, c.ibar);
        near_boundary += std::abs(xi * s.delta * c.d2 - c.ibar) <= 1e-4f * c.ibar;
      }
    }
  backend.reset();
  for (int lobe = 0; lobe < 2; ++lobe) {
    SCOPED_TRACE(lobe ? "glossy" : "diffuse");
    EXPECT_EQ(gpu_tested[lobe], cpu_tested[lobe]);
    EXPECT_GT(cpu_accepted[lobe], 0u);
    EXPECT_LT(cpu_accepted[lobe], cpu_tested[lobe]) << "the frame must exercise rejection";
    // GPU and CPU float may disagree only where the test is a coin flip at the boundary.
    EXPECT_LE(std::llabs(int64_t(gpu_accepted[lobe]) - int64_t(cpu_accepted[lobe])), int64_t(near_boundary));
  }
}

// An empty folder of this process under the system's temporary folder.
static std::filesystem::path fresh_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / fmt::format("{}_{}", name, getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Timings, dates and image folders aside, the records must agree.
static nlohmann::json strip(nlohmann::json results) {
  results.erase("created");
  for (auto& r : results["runs"]) {
    r.erase("times_ms"), r.erase("frame_times_ms"), r.erase("repeats_started_s"), r.erase("images");
    for (auto& f : r["frames"]) f.erase("times_ms");
  }
  return results;
}

TEST(Sweep, InterruptedAndResumedEqualsUninterrupted) {
  namespace fs = std::filesystem;
  fs::path dir = fresh_dir("slc_sweep");
  std::string plan = (dir / "plan.json").string();
  std::ofstream(plan) << R"({"scenes": ["cornell-box", "glossy-ring"], "backends": ["reference", "unculled"],
    "resolutions": ["32x24"], "rsm": [8], "interleave": [2], "bounds": ["ellipsoid", "sphere"], "frames": 1, "warmup": 0})";
  SweepOptions whole{plan, (dir / "whole.json").string(), "", ""};
  EXPECT_EQ(sweep(device(), whole), 0);
  std::ifstream whole_file(whole.out);
  nlohmann::json a = nlohmann::json::parse(whole_file);
  ASSERT_EQ(a["runs"].size(), 8u);

  // What a sweep killed during its fourth run leaves: the file as rewritten after the third.
  nlohmann::json partial = a;
  partial["runs"] = nlohmann::json::array({a["runs"][0], a["runs"][1], a["runs"][2]});
  SweepOptions resumed{plan, (dir / "resumed.json").string(), "", "", true};
  std::ofstream(resumed.out) << partial.dump(2);
  EXPECT_EQ(sweep(device(), resumed), 0);
  std::ifstream resumed_file(resumed.out);
  nlohmann::json b = nlohmann::json::parse(resumed_file);
  EXPECT_EQ(strip(a)["runs"], strip(b)["runs"]);
  EXPECT_FALSE(fs::exists(resumed.out + ".tmp"));
  fs::remove_all(dir);
}

TEST(Sweep, ShardsMergedEqualTheWholeSweepAndResumeOnlyTheirOwnFile) {
  namespace fs = std::filesystem;
  fs::path dir = fresh_dir("slc_shardsweep");
  std::string plan = (dir / "plan.json").string();
  std::ofstream(plan) << R"({"scenes": ["cornell-box", "glossy-ring"], "backends": ["reference", "tiled"],
    "resolutions": ["32x24"], "rsm": [8], "interleave": [2], "frames": 1, "warmup": 0})";
  SweepOptions whole{plan, (dir / "whole.json").string(), "", ""};
  EXPECT_EQ(sweep(device(), whole), 0);
  std::vector<std::string> parts;
  for (int k = 1; k <= 3; ++k) {  // two references over three shards: one shard is empty
    SweepOptions part{plan, (dir / fmt::format("part{}.json", k)).string(), "", "", false, Shard{k, 3}};
    EXPECT_EQ(sweep(device(), part), 0);
    parts.push_back(part.out);
  }
  std::string merged = (dir / "merged.json").string();
  EXPECT_EQ(merge({merged, "", parts}), 0u);
  std::ifstream whole_file(whole.out), merged_file(merged);
  nlohmann::json a = nlohmann::json::parse(whole_file), b = nlohmann::json::parse(merged_file);
  ASSERT_EQ(a["runs"].size(), 4u);
  for (auto& r : b["runs"]) {
    EXPECT_EQ(r["device"], a["device"]);
    r.erase("device");
  }
  EXPECT_EQ(strip(a)["runs"], strip(b)["runs"]);

  // --resume keeps a file's runs only when the same plan and shard wrote it.
  SweepOptions other{plan, parts[0], "", "", true, Shard{2, 3}};
  try {
    sweep(device(), other);
    ADD_FAILURE() << "resumed shard 2/3 from shard 1/3's file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("written by another plan or shard"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// With repeats > 1 the methods of one comparison render together, round by round: a backend's
// variant from a later part is timed in turn with it (each round of each record begins after the
// previous record's round and before the first record's next one), with its own options; a run
// that differs in more than its backend (frames) is timed on its own, after them.
TEST(Sweep, MethodsOfOneComparisonAreTimedInTurn) {
  namespace fs = std::filesystem;
  fs::path dir = fresh_dir("slc_sweepvariant");
  std::string plan = (dir / "plan.json").string();
  std::ofstream(plan) << R"({"scenes": ["glossy-ring"], "resolutions": ["32x24"], "rsm": [8], "interleave": [2],
    "frames": 1, "warmup": 0, "repeats": 3, "errors": false, "cluster_tile": 4,
    "parts": [{"backends": ["tiled", "clustered"]}, {"backends": ["unculled"], "frames": 2},
              {"backends": ["clustered"], "cluster_assign": "compute"}]})";
  SweepOptions options{plan, (dir / "r.json").string(), "", ""};
  EXPECT_EQ(sweep(device(), options), 0);
  std::ifstream file(options.out);
  nlohmann::json r = nlohmann::json::parse(file);
  ASSERT_EQ(r["runs"].size(), 4u);
  for (int i : {1, 2}) {
    std::string assign = i == 1 ? "raster" : "compute";
    EXPECT_EQ(r["runs"][i]["backend"], "clustered");
    EXPECT_EQ(r["runs"][i]["parameters"]["cluster_assign"], assign) << "run " << i;
    EXPECT_EQ(r["runs"][i]["backend_report"]["assign"], assign) << "run " << i;
  }
  EXPECT_NE(r["runs"][2]["config_id"].get<std::string>().find("cluster_assign=compute"), std::string::npos);
  EXPECT_EQ(r["runs"][3]["backend"], "unculled");
  std::vector<double> starts;  // the three methods' rounds in the order they began, then unculled's
  for (int round = 0; round < 3; ++round)
    for (int i : {0, 1, 2}) starts.push_back(r["runs"][i]["repeats_started_s"].at(round));
  for (int round = 0; round < 3; ++round) starts.push_back(r["runs"][3]["repeats_started_s"].at(round));
  EXPECT_TRUE(std::is_sorted(starts.begin(), starts.end())) << nlohmann::json(starts).dump();
  fs::remove_all(dir);
}

TEST(Sweep, AFailedConfigurationIsRecordedAndTheSweepGoesOn) {
  namespace fs = std::filesystem;
  fs::path dir = fresh_dir("slc_sweepfail");
  std::string plan = (dir / "plan.json").string();
  // Values are checked before the sweep starts (a bad one fails it at once); what fails here is
  // the device: the big frame's first G-buffer image takes 3/4 of its memory, so the second one
  // fails and the first must be given back (or the side is beyond the device's image limit).
  int side = int(std::sqrt(0.75 * double(device().info.device_local_bytes) / 16.0));
  std::ofstream(plan) << R"({"scenes": ["cornell-box"], "backends": ["unculled"],
    "resolutions": ["32x24", ")"
                      << side << "x" << side << R"(", "24x16"], "rsm": [8],
    "frames": 1, "warmup": 0, "errors": false})";
  SweepOptions options{plan, (dir / "r.json").string(), "", ""};
  std::vector<uint64_t> heaps(std::begin(device().heap_used), std::end(device().heap_used));
  EXPECT_EQ(sweep(device(), options), 1);
  EXPECT_EQ(heaps, std::vector<uint64_t>(std::begin(device().heap_used), std::end(device().heap_used)))
      << "a failed configuration leaked device memory";
  std::ifstream file(options.out);
  nlohmann::json r = nlohmann::json::parse(file);
  ASSERT_EQ(r["runs"].size(), 3u);
  EXPECT_EQ(r["runs"][0]["status"], "ok");
  EXPECT_FALSE(r["runs"][0].contains("error"));
  EXPECT_EQ(r["runs"][1]["status"], "failed");
  EXPECT_FALSE(r["runs"][1]["error_message"].get<std::string>().empty());
  EXPECT_EQ(r["runs"][2]["status"], "ok") << "the sweep goes on after a failure";
  fs::remove_all(dir);
}

// The first material with a diffuse (DIFFUSE) or a glossy lobe.
static Material& material_with(Scene& scene, bool diffuse) {
  for (Material& m : scene.materials)
    if (glm::length(diffuse ? m.diffuse : m.f0) > 0) return m;
  throw Error("test scene without that lobe");
}

// The reference cache key changes with every input of the exact sum, and only with those.
TEST(ReferenceCache, KeyCoversEveryInputOfTheExactSum) {
  Device& d = device();
  Scene base = load_scene("glossy-ring");
  FrameSettings s = small_frame(base, 64, 40, 16, 4);
  Effects e = scene_effects(base);
  auto reference_key = [&](const Device& d, const Scene& scene, const FrameSettings& s, const Effects& e) {
    return slc::reference_key(d, scene, ReferenceId{"glossy-ring", {}, 0, s, e});
  };
  std::string key = reference_key(d, base, s, e);
  EXPECT_EQ(reference_key(d, load_scene("glossy-ring"), s, e), key) << "an unchanged input must reuse the reference";
  FrameSettings same = s;
  same.seed = 9, same.delta *= 3, same.fixed_range = true, same.bounds = SLC_BOUNDS_SPHERE;
  EXPECT_EQ(reference_key(d, base, same, e), key) << "the exact sum depends on neither xi, delta nor the bounds";

  std::vector<std::pair<std::string, std::function<void(Scene&, FrameSettings&, Effects&)>>> changes = {
      {"light intensity", [](Scene& c, FrameSettings&, Effects&) { c.light.intensity *= 2.0f; }},
      {"light cutoff", [](Scene& c, FrameSettings&, Effects&) { c.light.cutoff_deg -= 1; }},
      {"light beam", [](Scene& c, FrameSettings&, Effects&) { c.light.beam_deg -= 1; }},
      {"light position", [](Scene& c, FrameSettings&, Effects&) { c.light.position.x += 0.01f; }},
      {"light direction",
       [](Scene& c, FrameSettings&, Effects&) {
         c.light.direction = glm::normalize(c.light.direction + glm::vec3(0.01f, 0, 0));
       }},
      {"camera fov", [](Scene& c, FrameSettings&, Effects&) { c.camera.fov_deg += 1; }},
      {"camera up", [](Scene& c, FrameSettings&, Effects&) { c.camera.up = glm::normalize(glm::vec3(0.1f, 1, 0)); }},
      {"camera near", [](Scene& c, FrameSettings&, Effects&) { c.camera.near *= 2; }},
      {"camera far", [](Scene& c, FrameSettings&, Effects&) { c.camera.far *= 2; }},
      {"camera origin", [](Scene& c, FrameSettings&, Effects&) { c.camera.origin.z += 0.01f; }},
      {"camera target", [](Scene& c, FrameSettings&, Effects&) { c.camera.target.y += 0.01f; }},
      {"material diffuse", [](Scene& c, FrameSettings&, Effects&) { material_with(c, true).diffuse *= 0.5f; }},
      {"material specular", [](Scene& c, FrameSettings&, Effects&) { material_with(c, false).f0 *= 0.5f; }},
      {"material alpha", [](Scene& c, FrameSettings&, Effects&) { material_with(c, false).alpha *= 0.5f; }},
      {"a vertex", [](Scene& c, FrameSettings&, Effects&) { c.vertices[7].pos.y += 1e-4f; }},
      {"a normal", [](Scene& c, FrameSettings&, Effects&) { c.vertices[7].normal.x += 1e-4f; }},
      {"a triangle's material",
       [](Scene& c, FrameSettings&, Effects&) { c.vertices[0].material = 1 - c.vertices[0].material; }},
      {"scene bounds", [](Scene& c, FrameSettings&, Effects&) { c.bounds_max.x += 1; }},
      {"resolution", [](Scene&, FrameSettings& f, Effects&) { f.width += 1; }},
      {"RSM", [](Scene&, FrameSettings& f, Effects&) { f.rsm += 1; }},
      {"interleave", [](Scene&, FrameSettings& f, Effects&) { f.interleave = 1; }},
      {"dmin", [](Scene&, FrameSettings& f, Effects&) { f.dmin *= 2; }},
      {"effects", [](Scene&, FrameSettings&, Effects& x) { x.direct = !x.direct; }},
  };
  std::set<std::string> keys{key};
  for (auto& [what, change] : changes) {
    Scene c = base;
    FrameSettings f = s;
    Effects x = e;
    change(c, f, x);
    std::string changed = reference_key(d, c, f, x);
    EXPECT_NE(changed, key) << what << " does not change the key";
    keys.insert(changed);
  }
  EXPECT_EQ(keys.size(), changes.size() + 1) << "two changes gave the same key";
  EXPECT_NE(key.find("executable"), std::string::npos) << "the key must hold the code that renders the reference";
  EXPECT_NE(key.find(d.info.driver), std::string::npos) << "the key must hold the driver";
}

// The failure that the cache key once had: a sweep, the scene file edited (light doubled), the same
// sweep again. The second must be measured against a new reference; a third, unchanged, reuses it.
TEST(ReferenceCache, AnEditedSceneGetsANewReference) {
  namespace fs = std::filesystem;
  fs::path dir = fresh_dir("slc_cache");
  std::ifstream in(std::string(SLC_SOURCE_DIR) + "/scenes/cornell-empty.json");
  nlohmann::json scene = nlohmann::json::parse(in);
  std::string scene_path = (dir / "room.json").string(), plan = (dir / "plan.json").string();
  std::ofstream(scene_path) << scene.dump(2);
  std::ofstream(plan) << R"({"scenes": [")" << scene_path << R"("], "backends": ["unculled"],
    "resolutions": ["32x32"], "rsm": [16], "frames": 1, "warmup": 0})";
  auto bias = [&](const std::string& out) {
    std::string cmd = fmt::format("\"{}\" sweep {} --out {} > {}.log 2>&1", SLC_BIN, plan, (dir / out).string(),
                                  (dir / out).string());
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream file(dir / out);
    return nlohmann::json::parse(file)["runs"][0]["error"]["indirect"]["mean_rel_bias"].get<double>();
  };
  auto cached = [&] {
    std::vector<std::pair<std::string, fs::file_time_type>> keys;
    for (auto& entry : fs::directory_iterator(dir / "cache"))  // an entry is a folder holding its key file
      if (fs::exists(entry.path() / "key"))
        keys.push_back({entry.path().string(), fs::last_write_time(entry.path() / "key")});
    std::sort(keys.begin(), keys.end());
    return keys;
  };
  double first = bias("first.json");
  ASSERT_EQ(cached().size(), 2u) << "the exact and the interleaved reference";
  scene["light"]["intensity_rgb"] = {20, 20, 20};
  std::ofstream(scene_path, std::ios::trunc) << scene.dump(2);
  double second = bias("second.json");
  // Against the old light's reference the bias would be 2 (1 + first) - 1 = 1 + 2 first.
  EXPECT_NEAR(second, first, 0.1) << "the error was taken against the reference of the old light";
  auto after = cached();
  EXPECT_EQ(after.size(), 4u) << "the edited scene must get its own references";
  EXPECT_EQ(bias("third.json"), second);
  EXPECT_EQ(cached(), after) << "an unchanged configuration must reuse its cached reference";
  fs::remove_all(dir);
}

TEST(Sweep, BadPlanNamesFileFieldAndValue) {
  namespace fs = std::filesystem;
  fs::path plan = fs::temp_directory_path() / fmt::format("slc_badplan_{}.json", getpid());
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    std::ofstream(plan) << text;
    try {
      expand_plan(plan.string());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(plan.string()), std::string::npos) << e.what();
    }
  };
  expect_error(R"({"scenes": ["cornell-box"], "colour": 1})", "colour");
  expect_error(R"({"backends": ["tiled"]})", "scenes");
  expect_error(R"({"scenes": ["cornell-box"], "backends": ["magic"]})", "magic");
  expect_error(R"({"scenes": ["cornell-box"], "rsm": [-4]})", "rsm: -4");
  expect_error(R"({"scenes": ["cornell-box"], "resolutions": ["wide"]})", "wide");
  expect_error(R"({"scenes": ["cornell-box"], "ranges": ["sometimes"]})", "sometimes");
  expect_error(R"({"scenes": [)", "malformed");
  fs::remove(plan);
}

// The timer knows whose each pass is (render_frame hands it to the backend and back): the record's
// backend time is exactly the sum of the backend's own passes, the front end's passes and a
// backend's copy of its result (splat_copy) stay out of it, and every pass has an owner.
TEST(Record, BackendTimeIsTheSumOfTheBackendsOwnPasses) {
  RunOptions o;
  o.scene = "cornell-box", o.backends = {"splatting"};
  o.width = 48, o.height = 32, o.rsm = 8, o.frames = 2, o.warmup = 0, o.errors = false;
  nlohmann::json r = run_options(o).at(0);
  const nlohmann::json& owners = r["pass_owners"];
  EXPECT_EQ(owners.size(), r["passes"].size());
  for (const char* front : {"gbuffer", "rsm", "vpl_generate", "vpl_bounds", "interleave", "resolve", "direct"})
    EXPECT_EQ(owners.value(front, ""), "frontend") << front;
  EXPECT_EQ(owners.value("splat_copy", ""), "copy");
  size_t own = 0;
  for (auto& [pass, owner] : owners.items()) own += owner == "backend";
  EXPECT_GE(own, 1u) << "the backend timed no pass of its own";
  for (const nlohmann::json& frame : r["frames"]) {
    double sum = 0, all = 0;
    for (auto& [pass, owner] : owners.items()) {
      all += frame["times_ms"][pass].get<double>();
      if (owner == "backend") sum += frame["times_ms"][pass].get<double>();
    }
    EXPECT_DOUBLE_EQ(frame["times_ms"]["backend"].get<double>(), sum);
    EXPECT_DOUBLE_EQ(frame["times_ms"]["frame"].get<double>(), all);
    EXPECT_LT(sum, all);
  }
}
