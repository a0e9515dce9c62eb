// The orchestrator: one configuration rendered by one or more backends on the same frames, with
// the error against the exact reference, the images and one results record per backend.
#pragma once
#include "options.h"
#include "render.h"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace slc {

struct ReferenceCache;

// Runs every backend of CONFIG on the same configuration; one record per backend, measured
// against the exact references of REFERENCES. Images are written when every backend has
// rendered; with PENDING they are appended there instead, for the caller to write once all of its
// work has succeeded.
struct PendingImage {
  std::string path;
  std::vector<float> rgba;
  int width = 0, height = 0;
};
std::vector<nlohmann::json> run_all(Device& device, const RunConfig& config, ReferenceCache& references,
                                    std::vector<PendingImage>* pending = nullptr);
void write_images(const std::vector<PendingImage>& images);
// Frames a run renders per backend: warmup, timed, the stats frame and the bias seeds' (the cost
// model of sweep's shards and of run's estimate).
uint64_t frames_rendered(const RunConfig& config);
// Every limit of DEVICE that CONFIG could exceed, checked before any GPU pass: the front end's
// (check_device_limits) for the run and its references and, with BACKENDS, each backend's own (it
// is created, which records no GPU work). Throws slc::Error naming the option and value.
void check_on_device(Device& device, const RunConfig& config, bool backends = true);
// The reference_key of each exact reference run_all would use for CONFIG (none without errors).
std::vector<std::string> reference_keys(const Device& device, const RunConfig& config);

}  // namespace slc
