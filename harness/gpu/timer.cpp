// GPU timestamps around named passes, each also a debug label for captures.
#include "vk.h"
#include "error.h"

namespace slc {

GpuTimer create_timer(Device& device, uint32_t max_passes) {
  GpuTimer timer;
  timer.capacity = max_passes * 2;
  VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = timer.capacity;
  timer.device = &device, ++device.objects;
  VK_CHECK(vkCreateQueryPool(device.device, &info, nullptr, &timer.pool));
  return timer;
}

void free_timer(TimerObjects& timer) {
  if (!timer.device) return;
  if (timer.pool) vkDestroyQueryPool(timer.device->device, timer.pool, nullptr);
  --timer.device->objects;
  timer = TimerObjects{};
}

void timer_reset(VkCommandBuffer cmd, GpuTimer& timer) {
  vkCmdResetQueryPool(cmd, timer.pool, 0, timer.capacity);
  timer.passes.clear();
}

void timer_begin(VkCommandBuffer cmd, GpuTimer& timer, const std::string& name, bool copy) {
  if (timer.passes.size() * 2 >= timer.capacity) throw Error("internal: too many timed passes");
  // Full barriers after the begin stamp and before the end stamp. The stamps' own scopes should
  // suffice, but lavapipe takes a stamp only when its rasterizer flushes, after compute work that
  // came later has already run synchronously: without the barriers it booked a compute pass's
  // time to the next draw (the filter read 0 ms) and left ~200 ms of a 640x360 frame untimed.
  // With them the stamps cover the frame (sum of passes = host wall time within 1%).
  vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timer.pool, uint32_t(timer.passes.size() * 2));
  pass_barrier(cmd);
  timer.passes.push_back({name, copy ? PassOwner::Copy : timer.owner});
  if (timer.device && timer.device->begin_label) {
    VkDebugUtilsLabelEXT label{VK_STRUCTURE_TYPE_DEBUG_UTILS_LABEL_EXT};
    label.pLabelName = name.c_str();
    timer.device->begin_label(cmd, &label);
  }
}

void timer_end(VkCommandBuffer cmd, GpuTimer& timer) {
  if (timer.device && timer.device->end_label) timer.device->end_label(cmd);
  pass_barrier(cmd);  // see timer_begin
  vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timer.pool, uint32_t(timer.passes.size() * 2 - 1));
}

std::vector<TimedPass> timer_read(Device& device, GpuTimer& timer) {
  std::vector<uint64_t> ticks(timer.passes.size() * 2);
  std::vector<TimedPass> times = timer.passes;
  if (ticks.empty()) return times;
  VK_CHECK(vkGetQueryPoolResults(device.device, timer.pool, 0, uint32_t(ticks.size()), ticks.size() * 8, ticks.data(),
                                 8, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  for (size_t i = 0; i < times.size(); ++i)
    times[i].ms = double(ticks[2 * i + 1] - ticks[2 * i]) * device.info.timestamp_period * 1e-6;
  return times;
}

}  // namespace slc
