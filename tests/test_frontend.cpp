// The front end: radiometry of the RSM, the GPU reference against a double-precision CPU
// oracle, the CLI's handling of bad input.
#include "gpu.h"
#include "images.h"
#include "slc_math.h"

#include <algorithm>
#include <cstdlib>
#include <fmt/core.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>
#include <tuple>

using namespace slc;
using namespace slc::test;

static std::string fixture(const char* name) { return std::string(SLC_SOURCE_DIR) + "/tests/data/scenes/" + name; }

// Renders one frame with BACKEND and returns the frontend for read-backs (caller destroys).
static Frontend frame_with(const Scene& scene, const FrameSettings& s, const char* backend) {
  Device& d = device();
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  auto b = create_backend(d, backend, f.layout, backend_options({}, f.layout));
  GpuTimer timer = create_timer(d, 64);
  render_frame(d, f, *b, timer, false);
  return f;
}

// Flux through the spot's cone: 2 pi int_0^cutoff I(theta) sin(theta) dtheta.
static double analytic_flux(double intensity, double beam, double cutoff) {
  const int n = 200000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    double t = (i + 0.5) * cutoff / n;
    sum += spot_falloff(std::cos(t), beam, cutoff) * std::sin(t);
  }
  return 2 * kPi * intensity * sum * cutoff / n;
}

TEST(Frontend, VplFluxSumsToTheSpotFlux) {
  Scene scene = load_scene(fixture("flux-plane.json"));
  Frontend f = frame_with(scene, small_frame(scene, 64, 36, 256, 1), "reference");
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  VplCounts counts = read_counts(f);
  ASSERT_GT(vpls.size(), 40000u);
  EXPECT_EQ(counts.vpls + counts.texels_dropped, 256u * 256u) << "every texel is a VPL or counted as dropped";
  glm::dvec3 sum(0);
  for (auto& v : vpls) sum += glm::dvec3(glm::vec3(v.flux));
  const SpotLight& l = scene.light;
  double beam = glm::radians(double(l.beam_deg)), cutoff = glm::radians(double(l.cutoff_deg));
  for (int c = 0; c < 3; ++c) {
    double expected = analytic_flux(l.intensity[c], beam, cutoff);
    EXPECT_NEAR(sum[c] / expected, 1.0, 0.005)
        << "channel " << c << ": VPLs " << sum[c] << " W, analytic " << expected << " W";
  }
}

// The exact VPL sum in double precision over the G-buffer and VPLs the GPU used.
TEST(Frontend, ReferenceMatchesCpuOracle) {
  Scene scene = load_scene("cornell-box");
  FrameSettings s = small_frame(scene, 64, 36, 40, 1);  // 40^2 texels: ~1000 VPLs
  Frontend f = frame_with(scene, s, "reference");
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  std::vector<gpu::GSample> samples = read_samples(f);
  std::vector<glm::vec4> shading = read_shading(f);
  glm::dvec3 eye(glm::vec3(f.data.eye));
  ASSERT_GT(vpls.size(), 800u);
  double num = 0, den = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const gpu::GSample& g = samples[i];
    if (!(g.pos_depth.w > 0)) continue;
    const Material& m = scene.materials[size_t(g.normal_mat.w)];
    glm::dvec3 p(glm::vec3(g.pos_depth)), n(glm::vec3(g.normal_mat));
    glm::dvec3 sum(0);
    for (auto& v : vpls)
      sum += vpl_contribution(unpack_vpl<double>(v), p, n, glm::normalize(eye - p), glm::dvec3(m.diffuse),
                              glm::dvec3(m.f0), std::max(double(m.alpha), SLC_ALPHA_MIN), double(s.dmin))
                 .c;
    glm::dvec3 gpu(glm::vec3(shading[i]));
    num += glm::dot(gpu - sum, gpu - sum), den += glm::dot(sum, sum);
  }
  ASSERT_GT(den, 0);
  EXPECT_LT(std::sqrt(num / den), 1e-4);
}

// The CLI: one clear message naming the field and value, a non-zero exit, no output left.
struct CliCase {
  const char* args;
  const char* message;
};

class BadInput : public ::testing::TestWithParam<CliCase> {};

// Runs `slcbench run ARGS` and expects a non-zero exit, one of MESSAGES in its output, and no
// output left behind.
static void expect_fails_cleanly(std::string args, const std::vector<std::string>& messages) {
  namespace fs = std::filesystem;
  fs::path dir =
      fs::temp_directory_path() /
      ("slc_bad_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string out = (dir / "r.json").string(), images = (dir / "img").string(), log = (dir / "log.txt").string();
  if (args.find("--frames") == std::string::npos) args += " --frames 1 --warmup 0";
  std::string cmd = fmt::format("\"{}\" run {} --out {} --images {} > {} 2>&1", SLC_BIN, args, out, images, log);
  int status = std::system(cmd.c_str());
  std::ifstream file(log);
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  EXPECT_NE(status, 0) << cmd;
  EXPECT_TRUE(std::any_of(messages.begin(), messages.end(),
                          [&](const std::string& m) { return text.find(m) != std::string::npos; }))
      << "output: " << text;
  EXPECT_FALSE(fs::exists(out)) << "a results file was left behind";
  EXPECT_FALSE(fs::exists(images)) << "images were left behind";
  fs::remove_all(dir);
}

TEST_P(BadInput, FailsCleanly) { expect_fails_cleanly(GetParam().args, {GetParam().message}); }

// Sizes beyond the device's own limits, derived from what it reports (the tool picks the same
// default device as the tests): the smallest RSM whose VPL buffer exceeds maxStorageBufferRange,
// and the smallest square image whose two G-buffer images alone (position and normal, 16 bytes a
// pixel each, the front end's first allocations) exceed the largest memory heap. Each is tried where
// it fits the device's largest image side; a device on which it cannot is said so.
TEST(BadInputLimits, BeyondTheDevicesLimitsFailsCleanly) {
  const Device& d = device();
  Scene scene = load_scene("cornell-box");
  FrameSettings s = small_frame(scene, 16, 16, 16, 1);
  int cases = 0;
  while (vpl_slots(s, scene_effects(scene)) * sizeof(gpu::Vpl) <= d.info.max_storage_buffer_range) s.rsm += 16;
  if (uint32_t(s.rsm) <= d.info.max_image_dimension) {
    SCOPED_TRACE(fmt::format("--rsm {}", s.rsm));
    expect_fails_cleanly(fmt::format("--rsm {} --resolution 16x16 --interleave 1", s.rsm), {"maxStorageBufferRange"});
    ++cases;
  }
  uint64_t heap = 0;
  for (uint32_t i = 0; i < d.memory.memoryHeapCount; ++i) heap = std::max(heap, uint64_t(d.memory.memoryHeaps[i].size));
  uint64_t side = uint64_t(std::sqrt(double(heap) / 32)) + 1;
  if (side <= d.info.max_image_dimension) {
    SCOPED_TRACE(fmt::format("--resolution {}x{}", side, side));
    expect_fails_cleanly(fmt::format("--resolution {}x{} --rsm 4 --interleave 1", side, side), {"memory heap"});
    ++cases;
  }
  std::printf(
      "[ limits ] %s: maxStorageBufferRange %.0f MiB, largest heap %.0f MiB, largest image side %u: %d of 2 "
      "cases fit the device\n",
      d.info.name.c_str(), double(d.info.max_storage_buffer_range) / (1 << 20), double(heap) / (1 << 20),
      d.info.max_image_dimension, cases);
}

INSTANTIATE_TEST_SUITE_P(
    Cli, BadInput,
    ::testing::Values(CliCase{"--resolution 0x36", "--resolution: 0x36"},
                      CliCase{"--resolution 64", "--resolution: 64"},
                      CliCase{"--backend nope --resolution 16x16 --rsm 4", "--backend: nope"},
                      CliCase{"--device 99 --resolution 16x16 --rsm 4", "--device: 99"},
                      CliCase{"--device nosuchgpu --resolution 16x16 --rsm 4", "--device: nosuchgpu"},
                      CliCase{"--scene /nonexistent/scene.json", "/nonexistent/scene.json"},
                      CliCase{"--scene cornell-box --scene /nonexistent/second.json --resolution 16x16 --rsm 4",
                              "/nonexistent/second.json"},
                      CliCase{"--scene " SLC_SOURCE_DIR "/tests/data/scenes/malformed.json", "malformed.json"},
                      CliCase{"--scene " SLC_SOURCE_DIR "/tests/data/scenes/missing-mesh.json", "missing-mesh.json"},
                      CliCase{"--scene " SLC_SOURCE_DIR "/tests/data/scenes/unknown-field.json", "unknown-field.json"},
                      CliCase{"--rsm 0 --resolution 16x16", "--rsm: 0"},
                      CliCase{"--rsm -3 --resolution 16x16", "--rsm: -3"},
                      CliCase{"--error-bound -1 --resolution 16x16 --rsm 4", "--error-bound: -1"},
                      CliCase{"--error-bound nan --resolution 16x16 --rsm 4", "--error-bound"},
                      CliCase{"--range sometimes --resolution 16x16 --rsm 4", "--range: sometimes"},
                      CliCase{"--bounds cube --resolution 16x16 --rsm 4", "--bounds: cube"},
                      CliCase{"--alpha 1.5 --scene glossy-ring --resolution 16x16 --rsm 4", "--alpha: 1.5"},
                      CliCase{"--interleave 0 --resolution 16x16 --rsm 4", "--interleave: 0"},
                      CliCase{"--frames 0 --resolution 16x16 --rsm 4", "--frames: 0"},
                      CliCase{"--frames 1 --warmup -1 --resolution 16x16 --rsm 4", "--warmup: -1"},
                      CliCase{"--resolution 20000x10 --rsm 4", "--resolution: 20000x10"},
                      CliCase{"--rsm 20000 --resolution 16x16", "--rsm: 20000"},
                      CliCase{"--effects sparkle --resolution 16x16 --rsm 4", "--effects: sparkle"}));

// Every option, plan field and scene value is checked before any device work: with a device
// that does not exist, the bad value is what the run reports, at the scene's full default size
// (whose exact reference would take minutes), in `run` and in `sweep` alike.
struct EarlyCase {
  std::string args, plan, message;  // PLAN: a sweep plan's text; empty: `run ARGS`
};
class BadValueBeforeDevice : public ::testing::TestWithParam<EarlyCase> {};

TEST_P(BadValueBeforeDevice, IsReportedBeforeAnyDeviceWork) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / fmt::format("slc_early_{}_{}", getpid(), GetParam().message.size());
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string out = (dir / "out" / "r.json").string(), log = (dir / "log.txt").string(), cmd;
  if (GetParam().plan.empty()) {
    cmd = fmt::format("\"{}\" run {} --device nosuchgpu --out {} > {} 2>&1", SLC_BIN, GetParam().args, out, log);
  } else {
    std::ofstream((dir / "plan.json").string()) << GetParam().plan;
    cmd = fmt::format("\"{}\" sweep {} --device nosuchgpu --out {} > {} 2>&1", SLC_BIN, (dir / "plan.json").string(),
                      out, log);
  }
  int status = std::system(cmd.c_str());
  std::ifstream file(log);
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  EXPECT_NE(status, 0) << cmd;
  EXPECT_NE(text.find(GetParam().message), std::string::npos) << "output: " << text;
  EXPECT_EQ(text.find("nosuchgpu"), std::string::npos) << "the device was looked for first: " << text;
  EXPECT_FALSE(fs::exists(dir / "out")) << "output was left behind";
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    Cli, BadValueBeforeDevice,
    ::testing::Values(
        EarlyCase{"--scene cornell-box --backend nosuch", "", "--backend: nosuch"},
        EarlyCase{"--scene cornell-box --error-bound -1", "", "--error-bound: -1"},
        EarlyCase{"--scene cornell-box --error-bound nan", "", "--error-bound: nan"},
        EarlyCase{"--scene cornell-box --dmin 0", "", "--dmin: 0"},
        EarlyCase{"--backend tiled --tile 200", "", "--tile: 200"},
        EarlyCase{"--backend all --cluster-tile 5000", "", "--cluster-tile: 5000"},
        EarlyCase{"--backend clustered --conservative maybe", "", "--conservative: maybe"},
        EarlyCase{"--bias-seeds 0", "", "--bias-seeds: 0"}, EarlyCase{"--frames 0", "", "--frames: 0"},
        EarlyCase{"--scene cornell-box --scene " SLC_SOURCE_DIR "/tests/data/scenes/nan.json", "", "nan.json"},
        EarlyCase{"", R"({"scenes": ["cornell-box"], "backends": ["tiled"], "error_bounds": [0.01, -1]})", "-1"},
        EarlyCase{"", R"({"scenes": ["cornell-box"], "backends": ["tiled"], "tile": 1000})", "plan.json: tile: 1000"},
        EarlyCase{"", R"({"scenes": ["cornell-box"], "backends": ["nosuch"]})", "nosuch"},
        EarlyCase{"", R"({"scenes": ["cornell-box", ")" SLC_SOURCE_DIR R"(/tests/data/scenes/nan.json"]})", "nan.json"},
        EarlyCase{"", R"({"scenes": ["glossy-ring"], "alphas": [0.1, 2]})", "plan.json: alphas: 2"}));

// Interleaved sampling assigns subsets per RSM texel with a stratified pattern: both lobes of a
// texel share a subset, VPLs are stored subset-major, and on a floor where every texel makes a
// diffuse and a glossy VPL each subset holds each lobe's count within a few percent of the mean.
TEST(Frontend, SubsetsHoldBothLobesInEqualShares) {
  Scene scene = load_scene("two-lobe-floor");
  FrameSettings s = small_frame(scene, 64, 64, 128, 8);
  Frontend f = frame_with(scene, s, "unculled");
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  std::vector<uint32_t> firsts = read_subset_firsts(f);
  VplCounts counts = read_counts(f);
  const uint32_t subsets = 64;
  ASSERT_EQ(firsts.size(), subsets + 1);
  EXPECT_EQ(firsts.front(), 0u);
  EXPECT_EQ(firsts.back(), counts.vpls);
  EXPECT_TRUE(std::is_sorted(firsts.begin(), firsts.end()));
  ASSERT_GT(counts.glossy, 8000u) << "the floor must make many two-lobe texels";
  std::vector<double> lobe_count[2] = {std::vector<double>(subsets), std::vector<double>(subsets)};
  size_t unpaired = 0;
  for (uint32_t k = 0; k < subsets; ++k) {
    std::set<std::tuple<float, float, float>> diffuse_at;
    for (uint32_t j = firsts[k]; j < firsts[k + 1]; ++j) {
      bool glossy = vpls[j].pos.w == SLC_KIND_GLOSSY;
      lobe_count[glossy][k] += 1;
      if (!glossy) diffuse_at.insert({vpls[j].pos.x, vpls[j].pos.y, vpls[j].pos.z});
    }
    for (uint32_t j = firsts[k]; j < firsts[k + 1]; ++j)  // a floor texel's glossy VPL has its diffuse twin here
      unpaired += vpls[j].pos.w == SLC_KIND_GLOSSY && !diffuse_at.count({vpls[j].pos.x, vpls[j].pos.y, vpls[j].pos.z});
  }
  EXPECT_EQ(unpaired, 0u) << "glossy VPLs whose texel's diffuse VPL is in another subset";
  for (int lobe = 0; lobe < 2; ++lobe) {
    double mean = std::accumulate(lobe_count[lobe].begin(), lobe_count[lobe].end(), 0.0) / subsets;
    auto [lo, hi] = std::minmax_element(lobe_count[lobe].begin(), lobe_count[lobe].end());
    EXPECT_GT(*lo, 0.95 * mean) << (lobe ? "glossy" : "diffuse") << ": a subset with too few VPLs of the lobe";
    EXPECT_LT(*hi, 1.05 * mean) << (lobe ? "glossy" : "diffuse") << ": a subset with too many VPLs of the lobe";
    std::printf("[ %s ] per subset: mean %.1f, min %.0f, max %.0f\n", lobe ? "glossy" : "diffuse", mean, *lo, *hi);
  }
}

// The resolve filter as one loop per pixel over its N x N window (the filter before it gathered
// each group's apron in shared memory), in float, tap for tap in the shader's order.
static std::vector<glm::vec4> per_pixel_filter(const Frontend& f, const std::vector<gpu::GSample>& samples,
                                               const std::vector<glm::vec4>& shading) {
  int w = f.settings.width, h = f.settings.height, n = f.settings.interleave;
  const gpu::FrameData& d = f.data;
  auto index = [&](int x, int y) {
    return size_t((y % n) * d.shading.w + y / n) * d.shading.x + (x % n) * d.shading.z + x / n;
  };
  std::vector<glm::vec4> out(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const gpu::GSample& g = samples[index(x, y)];
      glm::vec3 sum(shading[index(x, y)]);
      if (n > 1 && g.pos_depth.w > 0) {
        float count = 1;
        for (int dy = -n / 2; dy < -n / 2 + n; ++dy)
          for (int dx = -n / 2; dx < -n / 2 + n; ++dx) {
            int qx = x + dx, qy = y + dy;
            if ((dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
            const gpu::GSample& o = samples[index(qx, qy)];
            bool same = std::abs(o.pos_depth.w - g.pos_depth.w) < 0.05f * g.pos_depth.w &&
                        glm::dot(glm::vec3(o.normal_mat), glm::vec3(g.normal_mat)) > 0.9f;
            if (same) sum += glm::vec3(shading[index(qx, qy)]), count += 1;
          }
        sum /= count;
      }
      out[size_t(y) * w + x] = glm::vec4(sum, g.pos_depth.w > 0 ? 1 : 0);
    }
  return out;
}

// The shared-memory filter against the per-pixel one: a size that no group side divides, the
// image edge, N = 8, 5 (odd) and 2 and 1. The taps and sums are the same, so only a float
// contraction the two compilers make differently could part them: the error is bounded at 1e-6
// relative, and the pixels that differ at all are counted (0 on lavapipe).
TEST(Frontend, ResolveFilterEqualsPerPixelFilter) {
  for (const char* name : {"cornell-box", "glossy-ring"})
    for (int n : {8, 5, 2, 1}) {
      Scene scene = load_scene(name);
      Frontend f = frame_with(scene, small_frame(scene, 101, 67, 32, n), "unculled");
      std::vector<glm::vec4> expected = per_pixel_filter(f, read_samples(f), read_shading(f));
      const glm::vec4* got = static_cast<const glm::vec4*>(f.indirect.data);
      double num = 0, den = 0;
      size_t differ = 0;
      for (size_t i = 0; i < expected.size(); ++i) {
        glm::dvec4 e = glm::dvec4(got[i]) - glm::dvec4(expected[i]);
        num += glm::dot(e, e), den += glm::dot(glm::dvec4(expected[i]), glm::dvec4(expected[i]));
        differ += got[i] != expected[i];
      }
      double error = std::sqrt(num / den);
      EXPECT_LE(error, 1e-6) << name << " N " << n;
      std::printf("  %-12s N %d: relative RMSE against the per-pixel filter %.2g, %zu of %zu pixels differ\n", name, n,
                  error, differ, expected.size());
    }
}
