// The on-disk reference cache: where it lands, what it does with a damaged entry or a folder it
// cannot write, two sweeps sharing it, and how much of it a sweep keeps in memory.
#include "gpu.h"
#include "reference_cache.h"
#include "sweep.h"

#include <algorithm>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <functional>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace slc;
using namespace slc::test;
namespace fs = std::filesystem;

static fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / fmt::format("{}_{}", name, getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

static std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

static nlohmann::json read_json(const fs::path& path) { return nlohmann::json::parse(read_file(path)); }

// A sweep of two tiny configurations, each with an exact and an interleaved reference.
static std::string tiny_plan(const fs::path& dir) {
  std::string plan = (dir / "plan.json").string();
  std::ofstream(plan) << R"({"scenes": ["cornell-box"], "backends": ["unculled"], "resolutions": ["24x16"],
    "rsm": [8], "interleave": [2], "bounds": ["ellipsoid", "sphere"], "frames": 1, "warmup": 0})";
  return plan;
}

static std::vector<nlohmann::json> errors_of(const fs::path& results) {
  std::vector<nlohmann::json> errors;
  for (auto& r : read_json(results)["runs"]) errors.push_back(r.at("error"));
  return errors;
}

// File NAME ("key", "indirect.exr") of every entry (a folder) in CACHE.
static std::vector<fs::path> entries(const fs::path& cache, const std::string& name) {
  std::vector<fs::path> files;
  if (fs::exists(cache))
    for (auto& e : fs::directory_iterator(cache))
      if (e.is_directory() && fs::exists(e.path() / name)) files.push_back(e.path() / name);
  std::sort(files.begin(), files.end());
  return files;
}

// What a writer leaves only while it writes: its folder (.tmp) and the entry it replaces (.old).
static std::vector<fs::path> leftovers(const fs::path& cache) {
  std::vector<fs::path> found;
  for (auto& e : fs::recursive_directory_iterator(cache)) {
    std::string name = e.path().filename().string();
    if (name.ends_with(".tmp") || name.ends_with(".old")) found.push_back(e.path());
  }
  return found;
}

// Runs COMMAND in /bin/sh; returns its exit status and, in MAX_RSS_KB, its peak memory.
static int run_command(const std::string& command, long* max_rss_kb = nullptr) {
  pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), (char*)nullptr);
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  if (max_rss_kb) *max_rss_kb = usage.ru_maxrss;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// "r.json" has no parent path: its cache is ./cache, not /cache. So for "./r.json" and an absolute path.
TEST(ReferenceCache, LandsNextToTheResultsFile) {
  fs::path dir = fresh_dir("slc_cache_where");
  std::string plan = tiny_plan(dir);
  bool root_cache_before = fs::exists("/cache");
  for (std::string out : {std::string("r.json"), std::string("./r.json"), (dir / "abs" / "r.json").string()}) {
    fs::remove_all(dir / "cache"), fs::remove_all(dir / "abs");
    std::string cmd =
        fmt::format("cd {} && \"{}\" sweep {} --out {} 2> {}/log", dir.string(), SLC_BIN, plan, out, dir.string());
    ASSERT_EQ(run_command(cmd), 0) << cmd << "\n" << read_file(dir / "log");
    fs::path expected = out.starts_with("/") ? dir / "abs" / "cache" : dir / "cache";
    EXPECT_EQ(entries(expected, "key").size(), 2u) << out << ": no cache in " << expected;
    if (out.starts_with("/")) {
      EXPECT_FALSE(fs::exists(dir / "cache")) << out << ": a cache in the working directory";
    }
    if (!root_cache_before) {
      EXPECT_FALSE(fs::exists("/cache")) << out << ": a cache at the root of the file system";
    }
  }
  fs::remove_all(dir);
}

// A damaged entry (truncated, its bytes replaced by another valid reference's, its key file gone)
// is reported with the file and the reason, rendered again and replaced: the errors are those of
// a sweep with a clean cache, and the next sweep finds the entry whole.
TEST(ReferenceCache, ADamagedEntryIsReportedRenderedAgainAndReplaced) {
  fs::path dir = fresh_dir("slc_cache_damaged");
  std::string plan = tiny_plan(dir);
  fs::path cache = dir / "cache";
  auto sweep_logged = [&](const std::string& name, std::string& log) {
    SweepOptions o{plan, (dir / name).string(), "", ""};
    testing::internal::CaptureStderr();
    int failed = sweep(device(), o);
    log = testing::internal::GetCapturedStderr();
    EXPECT_EQ(failed, 0) << log;
    return errors_of(dir / name);
  };
  std::string log;
  std::vector<nlohmann::json> clean = sweep_logged("clean.json", log);
  std::vector<fs::path> images = entries(cache, "indirect.exr"), keys = entries(cache, "key");
  ASSERT_EQ(images.size(), 2u);
  ASSERT_EQ(keys.size(), 2u);
  std::string whole = read_file(images[0]);

  struct Damage {
    const char* name;
    std::function<void()> apply;
    std::string file, reason;  // what stderr must name
  };
  std::vector<Damage> damages = {
      {"truncated", [&] { fs::resize_file(images[0], 1000); }, images[0].string(), "content hash"},
      {"swapped bytes", [&] { fs::copy_file(images[1], images[0], fs::copy_options::overwrite_existing); },
       images[0].string(), "content hash"},
      {"missing key file", [&] { fs::remove(keys[0]); }, keys[0].string(), "missing"},
  };
  for (const Damage& d : damages) {
    d.apply();
    std::vector<nlohmann::json> errors = sweep_logged(fmt::format("{}.json", d.name), log);
    EXPECT_EQ(errors, clean) << d.name << ": the damaged entry was used";
    EXPECT_NE(log.find(d.file), std::string::npos) << d.name << ": stderr does not name the file:\n" << log;
    EXPECT_NE(log.find(d.reason), std::string::npos) << d.name << ": stderr does not give the reason:\n" << log;
    EXPECT_EQ(read_file(images[0]), whole) << d.name << ": the entry was not replaced";
    sweep_logged("again.json", log);
    EXPECT_EQ(log.find("reference cache:"), std::string::npos) << d.name << ": the replaced entry:\n" << log;
    EXPECT_EQ(log.find("reference cornell-box"), std::string::npos) << d.name << ": rendered though cached:\n" << log;
  }
  fs::remove_all(dir);
}

// A cache folder the sweep cannot write: a warning, no disk cache, and the sweep succeeds. Root
// writes anywhere, so as root the sweep runs as nobody.
TEST(ReferenceCache, AFolderThatCannotBeWrittenFallsBackToNoCache) {
  fs::path dir = fresh_dir("slc_cache_readonly");
  std::string plan = tiny_plan(dir);
  fs::create_directories(dir / "cache");
  fs::permissions(dir, fs::perms::all);
  fs::permissions(dir / "cache", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                     fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  std::string as = "";
  if (geteuid() == 0) {
    if (run_command("command -v setpriv > /dev/null") != 0) GTEST_SKIP() << "root without setpriv";
    as = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
  }
  std::string cmd =
      fmt::format("{}\"{}\" sweep {} --out {}/r.json 2> {}/log", as, SLC_BIN, plan, dir.string(), dir.string());
  EXPECT_EQ(run_command(cmd), 0) << cmd << "\n" << read_file(dir / "log");
  std::string log = read_file(dir / "log");
  EXPECT_NE(log.find("warning: reference cache " + (dir / "cache").string()), std::string::npos) << log;
  EXPECT_NE(log.find("without a disk cache"), std::string::npos) << log;
  EXPECT_TRUE(fs::is_empty(dir / "cache"));
  for (auto& r : read_json(dir / "r.json")["runs"]) {
    EXPECT_EQ(r["status"], "ok");
    EXPECT_TRUE(r.contains("error")) << "measured against the reference all the same";
  }
  fs::permissions(dir / "cache", fs::perms::all);
  fs::remove_all(dir);
}

// Two sweeps started together on the same references, sharing one cache folder: both succeed,
// neither finds a damaged (half-written, mixed) entry, and their errors are identical.
TEST(ReferenceCache, TwoSweepsRacingOnOneFolderAgree) {
  fs::path dir = fresh_dir("slc_cache_race");
  std::string plan = tiny_plan(dir);
  for (int round = 0; round < 20; ++round) {
    fs::remove_all(dir / "cache");
    // Without the validation layer, whose start-up would be half of each round: the race is in the files.
    auto sweep_cmd = [&](const char* name) {
      return fmt::format("env -u SLC_VALIDATION \"{}\" sweep {} --out {}/{}.json 2> {}/{}.log", SLC_BIN, plan,
                         dir.string(), name, dir.string(), name);
    };
    std::string cmd = fmt::format("{} & a=$!; {}; b=$?; wait $a && exit $b", sweep_cmd("a"), sweep_cmd("b"));
    ASSERT_EQ(run_command(cmd), 0) << "round " << round << "\n" << read_file(dir / "a.log") << read_file(dir / "b.log");
    for (const char* log : {"a.log", "b.log"})
      ASSERT_EQ(read_file(dir / log).find("reference cache:"), std::string::npos)
          << "round " << round << ": " << read_file(dir / log);
    ASSERT_EQ(errors_of(dir / "a.json"), errors_of(dir / "b.json")) << "round " << round;
    ASSERT_EQ(entries(dir / "cache", "key").size(), 2u);
    ASSERT_TRUE(leftovers(dir / "cache").empty()) << "round " << round << ": temporaries left behind";
  }
  fs::remove_all(dir);
}

// A sweep that looks for an entry while another writes it, slowly (SLC_CACHE_WRITE_DELAY_MS: a
// second after each of its parts): it finds no entry, not a half-written one (which it would
// report, so a wrong write order or a missing rename fails here), renders the reference itself,
// and both agree. B must look inside A's 3-second write: a try where B came too late (it read
// A's entry whole) is repeated, up to 3 times.
TEST(ReferenceCache, AnEntryBeingWrittenIsNotSeen) {
  fs::path dir = fresh_dir("slc_cache_slow_writer");
  std::string plan = tiny_plan(dir);
  auto sweep_cmd = [&](const char* name) {
    return fmt::format("\"{}\" sweep {} --out {}/{}.json 2> {}/{}.log", SLC_BIN, plan, dir.string(), name, dir.string(),
                       name);
  };
  bool looked_during_a_write = false;
  for (int attempt = 0; attempt < 3 && !looked_during_a_write; ++attempt) {
    fs::remove_all(dir / "cache");
    fs::remove(dir / "a.log");
    // A writes with the delay; B starts once A has rendered its first reference (the line
    // "  reference cornell-box ...: S s" comes before its entry is written).
    std::string cmd = fmt::format(
        "SLC_CACHE_WRITE_DELAY_MS=1000 {} & a=$!; "
        "until grep -q '^  reference cornell-box' {}/a.log 2>/dev/null || ! kill -0 $a; do sleep 0.02; done; {}; b=$?; "
        "wait $a && exit $b",
        sweep_cmd("a"), dir.string(), sweep_cmd("b"));
    ASSERT_EQ(run_command(cmd), 0) << read_file(dir / "a.log") << read_file(dir / "b.log");
    std::string a = read_file(dir / "a.log"), b = read_file(dir / "b.log");
    ASSERT_EQ(b.find("reference cache:"), std::string::npos) << "B saw A's entry half-written:\n" << b;
    ASSERT_EQ(a.find("reference cache:"), std::string::npos) << a;
    ASSERT_EQ(errors_of(dir / "a.json"), errors_of(dir / "b.json"));
    ASSERT_EQ(entries(dir / "cache", "key").size(), 2u);
    ASSERT_TRUE(leftovers(dir / "cache").empty());
    ASSERT_NE(a.find("  reference cornell-box"), std::string::npos) << a;
    std::string first = a.substr(a.find("  reference cornell-box"));
    first = first.substr(0, first.find(':'));  // "  reference cornell-box 24x16 rsm 8 interleave N"
    looked_during_a_write = b.find(first) != std::string::npos;
  }
  EXPECT_TRUE(looked_during_a_write) << "B never looked while A wrote: the test saw no race";
  fs::remove_all(dir);
}

// A sweep keeps in memory only the references its remaining runs use: its peak memory over 16
// configurations, each with references of its own (a resolution each), stays within a constant of
// that over 4. Kept for the whole sweep, the 12 more would hold about 5 MB each.
TEST(ReferenceCache, MemoryDoesNotGrowWithTheSweep) {
  fs::path dir = fresh_dir("slc_cache_memory");
  auto peak_kb = [&](int configurations) {
    nlohmann::json plan = {{"scenes", {"cornell-box"}},
                           {"backends", {"unculled"}},
                           {"rsm", {8}},
                           {"interleave", {2}},
                           {"frames", 1},
                           {"warmup", 0}};
    for (int i = 0; i < configurations; ++i) plan["resolutions"].push_back(fmt::format("{}x180", 320 + 2 * i));
    std::string path = (dir / fmt::format("plan{}.json", configurations)).string();
    std::ofstream(path) << plan.dump();
    long kb = 0;
    // Without the validation layer, whose own records of the objects would be measured too.
    std::string cmd = fmt::format("env -u SLC_VALIDATION \"{}\" sweep {} --out {}/r{}.json 2> /dev/null", SLC_BIN, path,
                                  dir.string(), configurations);
    EXPECT_EQ(run_command(cmd, &kb), 0) << cmd;
    return kb;
  };
  long few = peak_kb(4), many = peak_kb(16);
  EXPECT_LT(many - few, 24 * 1024) << "peak RSS " << few << " kB over 4 configurations, " << many << " kB over 16";
  fs::remove_all(dir);
}
