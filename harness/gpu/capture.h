// One frame captured through RenderDoc's in-application API: `slcbench run --capture FILE.rdc`.
// RenderDoc hooks the whole process (its Vulkan layer wraps every instance made after it is
// loaded), so this is process state, not a device's: load it before the first Vulkan instance.
#pragma once
#include <vulkan/vulkan.h>

#include <string>

namespace slc {

// Loads librenderdoc.so (Debian package librenderdoc) and sends its capture to PATH (.rdc).
// Throws slc::Error naming the option and what is missing. Before create_device.
void capture_load(const std::string& path);
// The next frame render_frame records is captured: a no-op unless capture_load ran, and after the
// one capture is made.
void capture_arm();
// Called by render_frame around one frame's submit: begin returns whether this frame is captured;
// end writes the capture to the path given to capture_load (throws slc::Error if RenderDoc wrote none).
bool capture_begin(VkInstance instance);
void capture_end(VkInstance instance);

}  // namespace slc
