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

}  // namespace slc
