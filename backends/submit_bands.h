// Bounded submits. A pass whose work grows with pixels x VPLs is one dispatch or draw that, at
// 1920x1080 with RSM 256, outlasts a display driver's watchdog (about 2 s: Windows TDR, Linux
// with a display) and loses the device. So such a pass goes in bands of consecutive items (rows,
// rows of tiles, subsets, instances), each submitted and waited for and each about the bound
// long: 100 ms, or SLC_SUBMIT_BOUND_MS. The first band holds the pixel-VPL pairs a device of
// 1e6 pairs/s (slower than lavapipe on a loaded CPU) does in the bound, at least one item; each
// next band as many as the rate measured on the band before fits (the rate carries over to the
// next frame). The last band goes with the rest of the frame's submit, so work that fits in the
// first band is one submit as before.
//
// Summation order: a band holds whole pixels (each pixel's VPLs are all in its band), whole
// subsets (the cluster raster, whose marks are ORed) or, for splatting, a range of every subset's
// instances taken in order; either way each pixel adds its VPLs in the same order whatever the
// bands, so banded images and counts equal one dispatch's bit for bit (tests/test_batching.cpp).
//
// A pass that runs long says so: every SLC_PROGRESS_INTERVAL_S seconds (default 10) a line on
// stderr with the items done, the bands and the time left at the rate so far (core/progress.h).
#pragma once
#include "vk.h"

#include <functional>
#include <string>

namespace slc {

struct SubmitBands {
  std::string pass;  // the timed pass, named in progress lines: "reference"
  std::string unit;  // what an item is: "rows"
  double bound = 0;  // seconds a submit should take
  double rate = 0;   // pixel-VPL pairs a second: measured on the last band, 1e6 before the first

  SubmitBands(std::string pass, std::string unit);
  // Whether PAIRS fit in one band at the rate known now.
  bool fits(double pairs) const { return pairs <= rate * bound; }
  // Records items [0, COUNT) of ITEM_PAIRS pairs each in bands, in order: BAND(first, end) records
  // items [first, end) on CMD, timed as a pass named PASS; between bands the commands recorded so
  // far are submitted and waited for (flush_commands: CMD stays the handle).
  void record(Device& device, VkCommandBuffer cmd, GpuTimer& timer, uint32_t count, double item_pairs,
              const std::function<void(uint32_t first, uint32_t end)>& band);
};

}  // namespace slc
