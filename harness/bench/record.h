// The results file's records (results/README.md, schema.json): its header with the device and
// build, and the record of one rendered run.
#pragma once
#include "metrics.h"
#include "options.h"
#include "render.h"

#include <nlohmann/json.hpp>

namespace slc {

nlohmann::json device_json(const Device& device);
nlohmann::json results_header(const Device& device);
nlohmann::json error_json(const ImageError& error);
// The record of backend NAME's render R of SCENE with the options USED (resolved_options: every
// parameter of the table is recorded as used); the caller adds the errors, images and temporal
// statistics it measured.
nlohmann::json run_record(const Scene& scene, const FrameSettings& settings, const Effects& effects,
                          const RunOptions& used, const std::string& name, const Rendered& r);
// Medians over R's timed frames of the whole frame and of the backend's own passes, ms.
struct FrameMedians {
  double frame = 0, backend = 0;
};
FrameMedians frame_medians(const Rendered& r);
// Adds each repeat's medians (round 0 first: the record's own) to RUN's times_ms.frame and
// times_ms.backend as `repeats`, and their min and max as `interval`.
void add_repeats(nlohmann::json& run, const std::vector<FrameMedians>& repeats);

}  // namespace slc
