// slcbench: devices | run | sweep | merge | parameters | backends | bound-slack. Every error ends in one message and a
// non-zero exit (exit_status.h), with no partial output left behind.
#include "bound_slack.h"
#include "capture.h"
#include "error.h"
#include "exit_status.h"
#include "record.h"
#include "images.h"
#include "merge.h"
#include "options.h"
#include "parameters.h"
#include "reference_cache.h"
#include "run.h"
#include "sweep.h"
#include "vk.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <fmt/core.h>
#include <map>

using namespace slc;

namespace slc {
extern const char* const kBuildCommit;  // build_commit.cpp, generated at build time
}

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

// x floor: VPLs/px over the floor (stats.floor_vpls_per_pixel), the backend's culling slack.
static void print_table(const std::vector<nlohmann::json>& runs) {
  fmt::print("{:<10} {:>12} {:>12} {:>10} {:>10} {:>8} {:>12}\n", "backend", "backend ms", "frame ms", "VPLs/px",
             "FP/px", "x floor", "RMSE");
  for (auto& r : runs) {
    auto stat = [&](const char* k) {
      return r.contains("stats") ? fmt::format("{:.2f}", r["stats"][k].get<double>()) : std::string("-");
    };
    double floor = r.contains("stats") ? r["stats"]["floor_vpls_per_pixel"].get<double>() : 0;
    std::string slack = floor > 0 ? fmt::format("{:.2f}", r["stats"]["vpls_per_pixel"].get<double>() / floor) : "-";
    std::string rmse = r.contains("error") ? fmt::format("{:.4g}", r["error"]["indirect"]["rmse"].get<double>()) : "-";
    fmt::print("{:<10} {:>12.3f} {:>12.3f} {:>10} {:>10} {:>8} {:>12}\n", r["backend"].get<std::string>(),
               r["times_ms"]["backend"]["median"].get<double>(), r["times_ms"]["frame"]["median"].get<double>(),
               stat("vpls_per_pixel"), stat("fp_vpls_per_pixel"), slack, rmse);
  }
}

// bound-slack's table: per case, the shares (%) of the paper's volume that each step removes, and
// the paper's and the clipped volume over the accepted region.
static void print_slack(const std::vector<nlohmann::json>& rows, int64_t samples) {
  const char* steps[] = {"fresnel_bound", "behind_tangent_plane", "out_of_plane", "ndf", "masking", "fresnel", "sphere",
                         "accepted"};
  fmt::print("{:<8} {:>6} {:>7} {:>5} {:>8} {:>7} {:>7} {:>7} {:>7} {:>8} {:>7} {:>9} {:>8} {:>9}\n", "lobe", "alpha",
             "theta_i", "F0", "Fmax", "behind", "narrow", "D", "G2", "Fresnel", "sphere", "accepted", "x paper",
             "x clipped");
  for (const nlohmann::json& r : rows) {
    bool glossy = r["kind"] == "glossy";
    std::vector<std::string> cells;
    for (const char* k : steps)
      cells.push_back(r["shares"].contains(k) ? fmt::format("{:.2f}", 100 * r["shares"][k]["share"].get<double>())
                                              : "-");
    auto num = [&](const char* k, const char* f) {
      return glossy ? fmt::format(fmt::runtime(f), r[k].get<double>()) : std::string("-");
    };
    fmt::print("{:<8} {:>6} {:>7} {:>5} {:>8} {:>7} {:>7} {:>7} {:>7} {:>8} {:>7} {:>9} {:>8.2f} {:>9.2f}\n",
               r["kind"].get<std::string>(), num("alpha", "{:g}"), num("incidence_deg", "{:g}"), num("f0", "{:g}"),
               cells[0], cells[1], cells[2], cells[3], cells[4], cells[5], cells[6], cells[7],
               r["paper_over_accepted"].get<double>(), r["clipped_over_accepted"].get<double>());
  }
  fmt::print(
      "Shares in % of the paper's volume ({} points uniform in it, each row's 95 % intervals in --json):\n"
      "Fmax: outside the volume with the Fresnel bound; behind: behind the VPL's tangent plane; narrow: outside\n"
      "the ellipsoid narrowed out of the plane of incidence; D, G2, Fresnel: outside the region with that term\n"
      "exact; sphere: outside the diffuse region; x paper, x clipped: the paper's volume and the clipped one\n"
      "(Fmax, narrowed, tangent plane: --bounds ellipsoid) over the accepted region.\n",
      samples);
}

// CLI11's label for the values of P: counts N, choices spelled out.
static std::string value_label(const Parameter& p) {
  switch (p.rule.kind) {
    case Rule::Integer:
      return "N";
    case Rule::Number:
      return "X";
    case Rule::Resolution:
      return "WxH";
    case Rule::EffectList:
      return "LIST";
    case Rule::Text: {
      std::string choices;
      for (const std::string& c : p.rule.choices) choices += (choices.empty() ? "" : "|") + c;
      return choices;
    }
    case Rule::Flag:
      break;
  }
  return "";
}

// Defaults are shown one way, "(default: X)" at the end of the help, never CLI11's "=X".
static std::string with_default(const std::string& help, const nlohmann::json& fallback) {
  if (fallback.is_null() || fallback.is_boolean()) return help;  // null: the help says what it is
  return fmt::format("{} (default: {})", help, fallback.is_string() ? fallback.get<std::string>() : fallback.dump());
}

int main(int argc, char** argv) {
  CLI::App app{"slcbench: stochastic light culling of VPLs, three culling backends on the same frames", "slcbench"};
  app.require_subcommand(1);
  app.set_version_flag("--version", fmt::format("slcbench {} (commit {})", SLC_VERSION, kBuildCommit),
                       "print the version and the commit of this build, and exit");
  app.add_subcommand("devices", "list Vulkan devices and the features that matter here");

  std::string device, out, capture;
  bool validation = false;
  auto* run = app.add_subcommand("run", "render one configuration with one or more backends");
  std::vector<std::string> scenes{"cornell-box"};
  run->add_option("--scene", scenes,
                  "built-in scene name or path to a scene JSON; repeat for several (default: cornell-box)")
      ->type_name("NAME|FILE");
  std::vector<std::string> backends{"all"};
  std::string backend_names_text;
  for (const std::string& name : backend_names()) backend_names_text += name + "|";
  run->add_option("--backend", backends, "a backend, or all of them; repeat for several (default: all)")
      ->type_name(backend_names_text + "all");
  // Every parameter of the table: its text as given, checked after parsing (a flag: present or not).
  std::map<std::string, std::string> texts;
  for (const Parameter& p : parameters()) {
    if (p.rule.kind == Rule::Flag) {
      run->add_flag(p.flag, p.help);
      continue;
    }
    run->add_option(p.flag, texts[p.key], with_default(p.help, p.fallback))->type_name(value_label(p));
  }
  // The old spelling of --bias-seeds, hidden from the help (group ""): it still works, with a note.
  std::string old_seeds;
  auto* old_seeds_option = run->add_option("--seeds", old_seeds)->group("");
  RunOptions o;
  run->add_option("--assets", o.assets, "folder with the scene assets (default: $SLC_ASSETS)")->type_name("DIR");
  run->add_option("--device", device, "device index or name substring (default: a discrete GPU, else lavapipe)")
      ->type_name("INDEX|NAME");
  run->add_option("--out", out, "results JSON to write")->type_name("FILE");
  run->add_option("--images", o.images, "folder for the EXR images")->type_name("DIR");
  run->add_flag("--validation", validation, "enable the Khronos validation layer");
  run->add_option("--capture", capture,
                  "capture the first frame of the first backend with RenderDoc (librenderdoc) into FILE.rdc")
      ->type_name("FILE");
  run->add_flag("--allow-long", o.allow_long, "run even when the estimate (after the first frame) is over a day");

  auto* parameters_cmd = app.add_subcommand("parameters",
                                            "the table of run parameters (flag, plan field, record key, "
                                            "default, accepted values) as JSON");
  bool backends_as_json = false;
  auto* backends_cmd = app.add_subcommand("backends", "the backends in registry order: name, kind, own parameters");
  backends_cmd->add_flag("--json", backends_as_json,
                         "as JSON: [{name, kind, parameters, defaults}] (what the scripts read)");
  SweepOptions sw;
  auto* sweep_cmd = app.add_subcommand("sweep", "run every configuration of a plan (scripts/plans/)");
  sweep_cmd->add_option("plan", sw.plan, "plan JSON")->required()->type_name("FILE");
  sweep_cmd->add_option("--out", sw.out, "results JSON, rewritten after every run")->required()->type_name("FILE");
  sweep_cmd->add_option("--images", sw.images, "folder for the EXR images of every run")->type_name("DIR");
  sweep_cmd->add_option("--assets", sw.assets, "folder with the scene assets (default: $SLC_ASSETS)")->type_name("DIR");
  sweep_cmd->add_option("--device", device, "device index or name substring (default: a discrete GPU, else lavapipe)")
      ->type_name("INDEX|NAME");
  sweep_cmd->add_flag("--resume", sw.resume, "keep the runs already in --out and do the rest");
  sweep_cmd->add_flag("--validation", validation, "enable the Khronos validation layer");
  sweep_cmd->add_flag("--allow-long", sw.allow_long, "run a configuration even when its estimate is over a day");
  std::string shard;
  sweep_cmd->add_option("--shard", shard, "only the K-th of N parts of the plan (merge them with slcbench merge)")
      ->type_name("K/N");

  MergeOptions mo;
  auto* merge_cmd = app.add_subcommand("merge", "one results file from the shards of a sweep (slcbench sweep --shard)");
  merge_cmd->add_option("out", mo.out, "merged results JSON to write")->required()->type_name("FILE");
  merge_cmd->add_option("inputs", mo.inputs, "results JSON of the shards")->required()->type_name("FILE");
  merge_cmd->add_option("--assets", mo.assets, "folder with the scene assets (default: $SLC_ASSETS)")->type_name("DIR");

  std::vector<double> slack_alphas{1, 0.4, 0.2, 0.1, 0.05}, slack_angles{0, 30, 60, 80}, slack_f0s{0.04, 0.9};
  int64_t slack_samples = 200000;
  bool slack_json = false;
  auto* slack_cmd = app.add_subcommand("bound-slack",
                                       "where the culling volumes' slack comes from: shares of a VPL's volume outside "
                                       "each step to the exact accepted region, on sampled points (CPU only)");
  slack_cmd->add_option("--alpha", slack_alphas, "GGX alphas (default: 1 0.4 0.2 0.1 0.05)")
      ->check(CLI::Range(1e-3, 1.0))
      ->type_name("X ...");
  slack_cmd->add_option("--incidence", slack_angles, "angles of incidence theta_i, degrees (default: 0 30 60 80)")
      ->check(CLI::Range(0.0, 89.9))
      ->type_name("DEG ...");
  slack_cmd->add_option("--f0", slack_f0s, "Schlick F0 values (default: 0.04 0.9)")
      ->check(CLI::Range(0.0, 1.0))
      ->type_name("X ...");
  slack_cmd->add_option("--samples", slack_samples, "points per case (default: 200000)")
      ->check(CLI::Range(int64_t(1000), int64_t(100000000)))
      ->type_name("N");
  slack_cmd->add_flag("--json", slack_json, "as JSON: one object per case, with 95 % intervals");

  app.footer(kExitStatusHelp);
  for (CLI::App* sub : app.get_subcommands({})) sub->footer(kExitStatusHelp);

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message and the usage line
    return kExitUsage;
  }

  // Until the device is created, an error is bad input (an option, plan, scene or device that is
  // not so): exit 2. After that, a failure of the run: exit 1.
  int failure = kExitUsage;
  try {
    if (app.got_subcommand(parameters_cmd)) {
      fmt::print("{}\n", parameters_json().dump(2));
      return kExitOk;
    }
    if (app.got_subcommand(backends_cmd)) {
      nlohmann::json list = backends_json();
      if (backends_as_json) {
        fmt::print("{}\n", list.dump(2));
        return kExitOk;
      }
      for (auto& b : list)
        fmt::print("{:<10} {:<9} {}\n", b["name"].get<std::string>(), b["kind"].get<std::string>(),
                   b["parameters"].dump());
      return kExitOk;
    }
    if (app.got_subcommand(slack_cmd)) {
      std::vector<nlohmann::json> rows;
      auto add = [&](const SlackCase& c) {
        rows.push_back(bound_slack_json(c, bound_slack(c, slack_samples, 20170628 + rows.size())));
      };
      add({SLC_KIND_DIFFUSE, 1, 0, 0});
      for (double f0 : slack_f0s)
        for (double angle : slack_angles)
          for (double alpha : slack_alphas) add({SLC_KIND_GLOSSY, alpha, angle, f0});
      if (slack_json)
        fmt::print("{}\n", nlohmann::json(rows).dump(2));
      else
        print_slack(rows, slack_samples);
      return kExitOk;
    }
    if (app.got_subcommand("devices")) {
      failure = kExitFailure;
      print_devices();
      return kExitOk;
    }
    if (app.got_subcommand("merge")) {
      size_t missing = merge(mo);
      if (missing) fmt::print(stderr, "slcbench: {} configurations missing (listed in {})\n", missing, mo.out);
      return missing ? kExitPartial : kExitOk;
    }
    if (app.got_subcommand("sweep")) {
      if (!shard.empty()) sw.shard = parse_shard(shard);
      std::vector<RunOptions> runs = expand_plan(sw.plan);
      for (RunOptions& r : runs) r.assets = sw.assets;
      SceneFiles scenes;  // each scene file read once, here
      // A bad plan or scene value fails before any device work.
      std::vector<RunConfig> configs = check_options(runs, &scenes);
      Device d = create_device(device, validation);
      failure = kExitFailure;
      int failed = 0;
      try {
        for (const RunConfig& c : configs) check_on_device(d, c, false);  // the device's limits, before any pass
        failed = sweep(d, sw, &scenes);
      } catch (...) {
        destroy_device(d);
        throw;
      }
      destroy_device(d);
      if (failed) fmt::print(stderr, "slcbench: {} runs failed (recorded in {})\n", failed, sw.out);
      return failed ? kExitPartial : kExitOk;
    }
    if (old_seeds_option->count()) {
      fmt::print(stderr, "slcbench: --seeds is deprecated: it is --bias-seeds (the plan's bias_seeds)\n");
      if (!run->count("--bias-seeds")) texts["seeds"] = old_seeds;
    }
    for (const Parameter& p : parameters())
      if (run->count(p.flag) || (p.flag == std::string("--bias-seeds") && old_seeds_option->count()))
        apply(o, p,
              p.rule.kind == Rule::Flag ? nlohmann::json(!p.fallback.get<bool>())
                                        : checked_text(p, texts[p.key], p.flag));
    if (std::find(backends.begin(), backends.end(), "all") != backends.end()) backends = backend_names();
    o.backends = backends;
    std::vector<RunOptions> runs;
    for (auto& scene : scenes) runs.push_back(o), runs.back().scene = scene;
    SceneFiles scenes;
    // Every value, scenes included, before any device work.
    std::vector<RunConfig> configs = check_options(runs, &scenes);
    if (!capture.empty()) capture_load(capture);  // RenderDoc's layer must see the instance made
    Device d = create_device(device, validation);
    failure = kExitFailure;
    int status = kExitOk;
    try {
      for (const RunConfig& c : configs) check_on_device(d, c);  // the device's limits, before any GPU pass
      nlohmann::json results = results_header(d);
      std::vector<PendingImage> images;
      ReferenceCache references;  // memory only
      for (const RunConfig& c : configs)
        for (auto& record : run_all(d, c, references, &images)) results["runs"].push_back(record);
      write_images(images);  // only now that every scene and backend has succeeded
      if (!out.empty()) write_file_atomic(out, results.dump(2) + "\n");
      print_table(results["runs"]);
      if (d.validation_messages && *d.validation_messages) {
        fmt::print(stderr, "slcbench: {} validation messages\n", *d.validation_messages);
        status = kExitFailure;
      }
    } catch (...) {
      destroy_device(d);
      throw;
    }
    destroy_device(d);
    return status;
  } catch (const std::exception& e) {
    fmt::print(stderr, "slcbench: error: {}\n", e.what());
    return failure;
  }
}
