// slcbench: devices | run | sweep | merge. Every error ends in one message and a non-zero exit,
// with no partial output left behind.
#include "error.h"
#include "record.h"
#include "images.h"
#include "merge.h"
#include "options.h"
#include "parameters.h"
#include "run.h"
#include "sweep.h"
#include "vk.h"

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <map>

using namespace slc;

static void print_devices() {
  for (const DeviceInfo& i : list_devices()) {
    fmt::print("[{}] {} ({}, {})\n", i.index, i.name, i.type, i.driver);
    fmt::print("    Vulkan {}.{}.{}  timestamps: {}  geometry shaders: {}  VK_EXT_conservative_rasterization: {}\n",
               VK_API_VERSION_MAJOR(i.api_version), VK_API_VERSION_MINOR(i.api_version),
               VK_API_VERSION_PATCH(i.api_version), i.timestamps ? "yes" : "no", i.geometry_shader ? "yes" : "no",
               i.conservative_raster ? "yes" : "no");
    fmt::print(
        "    shared memory: {} KiB  subgroup size: {}  maxStorageBufferRange: {} MiB  device-local memory: {} MiB\n",
        i.shared_memory / 1024, i.subgroup_size, i.max_storage_buffer_range >> 20, i.device_local_bytes >> 20);
  }
}

static void print_table(const std::vector<nlohmann::json>& runs) {
  fmt::print("{:<10} {:>12} {:>12} {:>10} {:>10} {:>12}\n", "backend", "backend ms", "frame ms", "VPLs/px", "FP/px",
             "RMSE");
  for (auto& r : runs) {
    auto stat = [&](const char* k) {
      return r.contains("stats") ? fmt::format("{:.2f}", r["stats"][k].get<double>()) : std::string("-");
    };
    std::string rmse = r.contains("error") ? fmt::format("{:.4g}", r["error"]["indirect"]["rmse"].get<double>()) : "-";
    fmt::print("{:<10} {:>12.3f} {:>12.3f} {:>10} {:>10} {:>12}\n", r["backend"].get<std::string>(),
               r["times_ms"]["backend"]["median"].get<double>(), r["times_ms"]["frame"]["median"].get<double>(),
               stat("vpls_per_pixel"), stat("fp_vpls_per_pixel"), rmse);
  }
}

int main(int argc, char** argv) {
  CLI::App app{"slcbench: stochastic light culling of VPLs, three culling backends on the same frames"};
  app.require_subcommand(1);
  app.add_subcommand("devices", "list Vulkan devices and the features that matter here");

  std::string device, out;
  bool validation = false;
  auto* run = app.add_subcommand("run", "render one configuration with one or more backends");
  std::vector<std::string> scenes{"cornell-box"};
  run->add_option("--scene", scenes, "built-in scene name or path to a scene JSON (repeat for several)")
      ->capture_default_str();
  std::string backend = "reference";
  std::string backend_help;
  for (const std::string& name : backend_names()) backend_help += name + " | ";
  run->add_option("--backend", backend, backend_help + "all")->capture_default_str();
  // Every parameter of the table: its text as given, checked after parsing (a flag: present or not).
  std::map<std::string, std::string> texts;
  for (const Parameter& p : parameters()) {
    if (p.rule.kind == Rule::Flag) {
      run->add_flag(p.flag, p.help);
      continue;
    }
    const char* type = p.rule.kind == Rule::Integer      ? "INT"
                       : p.rule.kind == Rule::Number     ? "NUMBER"
                       : p.rule.kind == Rule::Resolution ? "WxH"
                       : p.rule.kind == Rule::EffectList ? "LIST"
                                                         : "TEXT";
    auto* option = run->add_option(p.flag, texts[p.key], p.help)->type_name(type);
    if (!p.fallback.is_null())
      option->default_str(p.fallback.is_string() ? p.fallback.get<std::string>() : p.fallback.dump());
  }
  RunOptions o;
  run->add_option("--assets", o.assets, "folder with the scene assets (else SLC_ASSETS)");
  run->add_option("--device", device, "device index or name substring (default: a discrete GPU, else lavapipe)");
  run->add_option("--out", out, "results JSON");
  run->add_option("--images", o.images, "folder for the EXR images");
  run->add_flag("--validation", validation, "enable the Khronos validation layer");
  run->add_flag("--allow-long", o.allow_long, "run even when the estimate (after the first frame) is over a day");

  auto* parameters_cmd = app.add_subcommand("parameters",
                                            "the table of run parameters (flag, plan field, record key, "
                                            "default, accepted values) as JSON");
  SweepOptions sw;
  auto* sweep_cmd = app.add_subcommand("sweep", "run every configuration of a plan (scripts/plans/)");
  sweep_cmd->add_option("plan", sw.plan, "plan JSON")->required();
  sweep_cmd->add_option("--out", sw.out, "results JSON, rewritten after every run")->required();
  sweep_cmd->add_option("--images", sw.images, "folder for the EXR images of every run");
  sweep_cmd->add_option("--assets", sw.assets, "folder with the scene assets (else SLC_ASSETS)");
  sweep_cmd->add_option("--device", device, "device index or name substring");
  sweep_cmd->add_flag("--resume", sw.resume, "keep the runs already in --out and do the rest");
  sweep_cmd->add_flag("--validation", validation, "enable the Khronos validation layer");
  sweep_cmd->add_flag("--allow-long", sw.allow_long, "run a configuration even when its estimate is over a day");
  std::string shard;
  sweep_cmd->add_option("--shard", shard, "K/N: only the K-th of N parts of the plan (merge them with slcbench merge)");

  MergeOptions mo;
  auto* merge_cmd = app.add_subcommand("merge", "one results file from the shards of a sweep (slcbench sweep --shard)");
  merge_cmd->add_option("out", mo.out, "merged results JSON")->required();
  merge_cmd->add_option("inputs", mo.inputs, "results JSON of the shards")->required();
  merge_cmd->add_option("--assets", mo.assets, "folder with the scene assets (else SLC_ASSETS)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    if (app.got_subcommand(parameters_cmd)) {
      fmt::print("{}\n", parameters_json().dump(2));
      return 0;
    }
    if (app.got_subcommand("devices")) {
      print_devices();
      return 0;
    }
    if (app.got_subcommand("merge")) {
      size_t missing = merge(mo);
      if (missing) fmt::print(stderr, "slcbench: {} configurations missing (listed in {})\n", missing, mo.out);
      return missing ? 2 : 0;
    }
    if (app.got_subcommand("sweep")) {
      if (!shard.empty()) sw.shard = parse_shard(shard);
      std::vector<RunOptions> runs = expand_plan(sw.plan);
      for (RunOptions& r : runs) r.assets = sw.assets;
      SceneFiles scenes;             // each scene file read once, here
      check_options(runs, &scenes);  // a bad plan or scene value fails before any device work
      Device d = create_device(device, validation);
      int failed = 0;
      try {
        for (RunOptions& r : runs) check_on_device(d, r, &scenes, false);  // the device's limits, before any pass
        failed = sweep(d, sw, &scenes);
      } catch (...) {
        destroy_device(d);
        throw;
      }
      destroy_device(d);
      if (failed) fmt::print(stderr, "slcbench: {} runs failed (recorded in {})\n", failed, sw.out);
      return failed ? 3 : 0;  // partial results
    }
    for (const Parameter& p : parameters())
      if (run->count(p.flag))
        apply(o, p,
              p.rule.kind == Rule::Flag ? nlohmann::json(!p.fallback.get<bool>())
                                        : checked_text(p, texts[p.key], p.flag));
    o.backends = {backend};
    std::vector<RunOptions> runs;
    for (auto& scene : scenes) runs.push_back(o), runs.back().scene = scene;
    SceneFiles scenes;
    check_options(runs, &scenes);  // every value, scenes included, before any device work
    Device d = create_device(device, validation);
    int status = 0;
    try {
      for (auto& r : runs) check_on_device(d, r, &scenes);  // the device's limits, before any GPU pass
      nlohmann::json results = results_header(d);
      std::vector<PendingImage> images;
      for (auto& r : runs)
        for (auto& record : run_all(d, r, &images, &scenes)) results["runs"].push_back(record);
      write_images(images);  // only now that every scene and backend has succeeded
      if (!out.empty()) write_file_atomic(out, results.dump(2) + "\n");
      print_table(results["runs"]);
      if (d.validation_messages && *d.validation_messages) {
        fmt::print(stderr, "slcbench: {} validation messages\n", *d.validation_messages);
        status = 3;
      }
    } catch (...) {
      destroy_device(d);
      throw;
    }
    destroy_device(d);
    return status;
  } catch (const std::exception& e) {
    fmt::print(stderr, "slcbench: error: {}\n", e.what());
    return 1;
  }
}
