// Work that would fail late or run silently for years: a device limit is checked before the first
// GPU pass, run states its estimate and stops one over a day unless --allow-long, and an effect
// given twice or one the scene cannot produce is named. A long banded pass (the exact reference)
// prints its progress.
#include "error.h"
#include "gpu.h"
#include "reference_cache.h"

#include <fmt/core.h>

using namespace slc;
using namespace slc::test;

static RunOptions tiny_run() {
  RunOptions o;
  o.scene = "cornell-box", o.backends = {"unculled"};
  o.width = 24, o.height = 16, o.rsm = 8, o.frames = 1, o.warmup = 0;
  return o;
}

// The smallest interleave whose resolve filter window does not fit in the device's shared memory.
static int interleave_over_shared_memory() {
  int n = 1;
  while (uint64_t(8 + n - 1) * uint64_t(8 + n - 1) * 28 <= device().info.shared_memory) ++n;
  return n;
}

TEST(LongWork, ADeviceLimitFailsBeforeTheReferenceIsRendered) {
  RunOptions o = tiny_run();
  o.interleave = interleave_over_shared_memory();
  int rendered = references().spent.rendered;
  try {
    run_options(o);
    ADD_FAILURE() << "interleave " << *o.interleave << " accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fmt::format("--interleave: {}", *o.interleave)), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(references().spent.rendered, rendered) << "a reference was rendered before the limit was checked";
}

TEST(LongWork, RunStatesItsEstimateAndStopsOneOverADay) {
  RunOptions o = tiny_run();
  o.frames = 100000000;
  testing::internal::CaptureStderr();
  try {
    run_options(o);
    ADD_FAILURE() << "1e8 frames started without --allow-long";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--allow-long"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("days"), std::string::npos) << e.what();
  }
  std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("100000001 frames: "), std::string::npos) << "no estimate before the first frame:\n" << log;

  o.frames = 1, o.seeds = 1000000000;
  EXPECT_THROW(run_options(o), Error) << "1e9 seeds started without --allow-long";
}

TEST(LongWork, ProgressStopsOnlyAnEstimateOverADayWithoutAllowLong) {
  testing::internal::CaptureStderr();
  Progress over{"x", 100000, false};
  EXPECT_THROW(over.frame_done(1.0), Error) << "100000 frames of 1 s: over a day";
  Progress allowed{"x", 100000, true};
  EXPECT_NO_THROW(allowed.frame_done(1.0));
  Progress under{"x", 80000, false};
  EXPECT_NO_THROW(under.frame_done(1.0)) << "80000 frames of 1 s: under a day";
  testing::internal::GetCapturedStderr();
}

// A pass in bands (backends/submit_bands.h) prints a line every SLC_PROGRESS_INTERVAL_S: with a
// bound of 0.1 us (a band a row) and an interval of 0, one after every band but the last; with the
// default 10 s, none for so short a pass.
TEST(LongWork, ABandedPassPrintsItsProgress) {
  Scene scene = load_scene("cornell-box");
  FrameSettings s = small_frame(scene, 24, 16, 8, 1);
  auto log_of = [&](const char* interval) {
    setenv("SLC_SUBMIT_BOUND_MS", "0.0001", 1);
    if (interval) setenv("SLC_PROGRESS_INTERVAL_S", interval, 1);
    testing::internal::CaptureStderr();
    render(device(), scene, frame_config(s, scene_effects(scene), {}, Timeline{.frames = 1, .warmup = 0}), "reference",
           RenderHooks{.stats = false});
    unsetenv("SLC_SUBMIT_BOUND_MS");
    unsetenv("SLC_PROGRESS_INTERVAL_S");
    return testing::internal::GetCapturedStderr();
  };
  std::string log = log_of("0");
  EXPECT_NE(log.find("  reference: 1/16 rows in 1 bands, "), std::string::npos) << log;
  EXPECT_NE(log.find("  reference: 15/16 rows in 15 bands, "), std::string::npos) << log;
  EXPECT_NE(log.find(" s left\n"), std::string::npos) << log;
  EXPECT_EQ(log.find("16/16 rows"), std::string::npos) << "the last band goes with the frame: " << log;
  EXPECT_EQ(log_of(nullptr), "") << "progress lines for a pass of milliseconds";
}

TEST(LongWork, AnEffectGivenTwiceIsAnError) {
  try {
    parse_effects({"diffuse", "glossy", "glossy"}, "--effects");
    ADD_FAILURE() << "glossy twice accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--effects: diffuse,glossy,glossy: glossy given twice"), std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(parse_effects({"direct", "diffuse", "glossy"}, "--effects"));
}

TEST(LongWork, AnEffectTheSceneCannotProduceIsWarnedOfWithItsMaterials) {
  RunOptions o = tiny_run();
  o.effects = "diffuse,glossy";
  testing::internal::CaptureStderr();
  check_options({o});
  std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("warning: "), std::string::npos) << log;
  EXPECT_NE(log.find("cornell-box.json: effect glossy:"), std::string::npos) << log;
  EXPECT_NE(log.find("white (diffuse)"), std::string::npos) << "the scene's materials are not named: " << log;
  o.effects = "diffuse";
  testing::internal::CaptureStderr();
  check_options({o});
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "a warning for an effect the scene has";
}
