// GPU microbenchmarks (google/benchmark): every backend's passes on every built-in scene, one
// benchmark "gpu/<scene>/<backend>" each, registered at run time. One iteration renders one
// whole frame (front end, backend, resolve); its time is the GPU timestamps of the backend's own
// passes (manual time), not the wall clock. The front end's passes are a counter.
//
// Environment: SLC_BENCH_RESOLUTION=WxH (default 160x90), SLC_BENCH_RSM=N (default 32),
// SLC_DEVICE (device selector, as slcbench --device), SLC_VALIDATION=1 (validation layer).
#include "error.h"
#include "run.h"

#include <benchmark/benchmark.h>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace slc;

const char* const kScenes[] = {"cornell-box", "glossy-ring"};

struct Config {
  int width = 160, height = 90, rsm = 32;
};

Config config_from_env() {
  Config c;
  if (const char* r = std::getenv("SLC_BENCH_RESOLUTION")) {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(r, "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1)
      throw Error(std::string("SLC_BENCH_RESOLUTION: ") + r + ": must be WxH, e.g. 160x90");
    c.width = w, c.height = h;
  }
  if (const char* r = std::getenv("SLC_BENCH_RSM")) {
    char* end = nullptr;
    long n = std::strtol(r, &end, 10);
    if (!*r || *end || n < 1 || n > 8192)
      throw Error(std::string("SLC_BENCH_RSM: ") + r + ": must be an integer in [1, 8192]");
    c.rsm = int(n);
  }
  return c;
}

Device* g_device = nullptr;  // created in main after flag parsing, before any benchmark runs

struct SceneSetup {
  Scene scene;
  FrameSettings settings;
  Effects effects;
};

void bench_backend(benchmark::State& state, const SceneSetup* setup, const std::string& backend_name) {
  Device& device = *g_device;
  Frontend f = create_frontend(device, setup->scene, setup->settings, setup->effects);
  GpuTimer timer{};
  try {
    std::unique_ptr<Backend> backend = create_backend(device, backend_name, f.layout, backend_options({}, f.layout));
    timer = create_timer(device, kFrameTimedPasses);
    render_frame(device, f, *backend, timer, false);  // warm-up: first-use costs stay out of the numbers
    double frontend_ms = 0;
    std::map<std::string, double> pass_ms;
    for (auto _ : state) {
      render_frame(device, f, *backend, timer, false);
      double backend_ms = 0;
      for (const TimedPass& p : timer_read(device, timer)) {
        if (p.owner == PassOwner::Backend)
          backend_ms += p.ms, pass_ms[p.name] += p.ms;
        else
          frontend_ms += p.ms;
      }
      state.SetIterationTime(backend_ms * 1e-3);
    }
    state.counters["frontend_ms"] = benchmark::Counter(frontend_ms, benchmark::Counter::kAvgIterations);
    for (auto& [name, ms] : pass_ms)
      state.counters["pass_ms:" + name] = benchmark::Counter(ms, benchmark::Counter::kAvgIterations);
    VplCounts counts = read_counts(f);
    state.counters["vpls"] = double(counts.vpls);
    render_frame(device, f, *backend, timer, true);
    VplStats stats = read_vpl_stats(f);
    state.counters["vpls_per_pixel"] = stats.all.vpls_per_pixel;
    state.counters["glossy_vpls_per_pixel"] = stats.glossy.vpls_per_pixel;
    state.counters["backend_mib"] = double(backend->memory_bytes()) / double(1 << 20);
    state.SetLabel(std::to_string(f.settings.width) + "x" + std::to_string(f.settings.height) + " rsm " +
                   std::to_string(f.settings.rsm));
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    Config config = config_from_env();
    // Scenes live for the whole run: the registered lambdas point at them.
    static std::vector<std::unique_ptr<SceneSetup>> setups;
    for (const char* name : kScenes) {
      auto s = std::make_unique<SceneSetup>();
      RunOptions o;
      o.scene = name;
      o.width = config.width, o.height = config.height, o.rsm = config.rsm;
      RunConfig c = resolve(o);
      s->scene = *c.scene;
      s->settings = c.frame.settings;
      s->effects = c.frame.effects;
      for (const std::string& backend : backend_names()) {
        const SceneSetup* setup = s.get();
        benchmark::RegisterBenchmark(("gpu/" + std::string(name) + "/" + backend).c_str(),
                                     [setup, backend](benchmark::State& st) { bench_backend(st, setup, backend); })
            ->UseManualTime()
            ->Unit(benchmark::kMicrosecond);
      }
      setups.push_back(std::move(s));
    }
    const char* selector = std::getenv("SLC_DEVICE");
    static Device device = create_device(selector ? selector : "", false);
    g_device = &device;
    benchmark::AddCustomContext("device", device.info.name);
    benchmark::AddCustomContext("driver", device.info.driver);
    benchmark::AddCustomContext("device_type", device.info.type);
    benchmark::AddCustomContext("resolution", std::to_string(config.width) + "x" + std::to_string(config.height));
    benchmark::AddCustomContext("rsm", std::to_string(config.rsm));
    if (!device.info.timestamps) {
      std::fprintf(stderr, "slc_microbench_gpu: %s has no timestamp queries: no GPU times\n", device.info.name.c_str());
      return 1;
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    uint32_t messages = device.validation_messages ? *device.validation_messages : 0;
    destroy_device(device);
    if (messages) {  // only with SLC_VALIDATION=1 (the smoke test sets it)
      std::fprintf(stderr, "slc_microbench_gpu: %u validation layer messages\n", messages);
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slc_microbench_gpu: %s\n", e.what());
    return 1;
  }
  return 0;
}
