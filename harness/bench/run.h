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

// Runs every backend of CONFIGS, in turn, on the same frames; one record per backend, in order,
// measured against the exact references of REFERENCES. CONFIGS differ only in their backends and
// backend options (methods of one comparison: the first one's scene, settings and references serve
// all), and each round of --repeats times every backend of every config in turn. Images are written
// when every backend has rendered, each to its config's folder; with PENDING they are appended
// there instead, for the caller to write once all of its work has succeeded.
struct PendingImage {
  std::string path;
  std::vector<float> rgba;
  int width = 0, height = 0;
};
std::vector<nlohmann::json> run_all(Device& device, const std::vector<const RunConfig*>& configs,
                                    ReferenceCache& references, std::vector<PendingImage>* pending = nullptr);
inline std::vector<nlohmann::json> run_all(Device& device, const RunConfig& config, ReferenceCache& references,
                                           std::vector<PendingImage>* pending = nullptr) {
  return run_all(device, {&config}, references, pending);
}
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
