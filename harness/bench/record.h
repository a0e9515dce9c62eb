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
// The record of CONFIG's backend number BACKEND's render R: every parameter of the table as used,
// and a plan's config_id; the caller adds the errors, images and temporal statistics it measured.
nlohmann::json run_record(const RunConfig& config, size_t backend, const Rendered& r);
// The record of a plan's run that failed (WHY): scene, backend, status, error_message, config_id.
nlohmann::json failed_record(const RunOptions& given, const std::string& why);
// The record's "parameters": every row of the table, as USED.
nlohmann::json recorded_parameters(const RunOptions& used);
// Medians over R's timed frames of the whole frame and of the backend's own passes, ms, and when
// the round of R began (unix_seconds).
struct FrameMedians {
  double frame = 0, backend = 0, started = 0;
};
FrameMedians frame_medians(const Rendered& r, double started);
// Seconds since the Unix epoch, by the system clock.
double unix_seconds();
// Adds each repeat's medians (round 0 first: the record's own) to RUN's times_ms.frame and
// times_ms.backend as `repeats`, and their min and max as `interval`; when each began to
// RUN's repeats_started_s.
void add_repeats(nlohmann::json& run, const std::vector<FrameMedians>& repeats);

}  // namespace slc
