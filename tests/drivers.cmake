# A second Vulkan driver for the GPU tests (issue 27): Google's SwiftShader, which Debian's
# chromium package ships (scripts/setup installs it). An independent implementation with its own
# compiler, subgroup size 4, no geometry shaders and no VK_KHR_push_descriptor, so it takes the
# descriptor-set binding path. The GPU tests listed here run once more on it, each as NAME.swiftshader
# (label swiftshader) with only its ICD visible; where it is not installed they run on lavapipe alone.
find_file(SLC_SWIFTSHADER_ICD vk_swiftshader_icd.json PATHS /usr/lib/chromium NO_DEFAULT_PATH)
if(NOT SLC_SWIFTSHADER_ICD)
  message(STATUS "SwiftShader (chromium's vk_swiftshader_icd.json) not found: GPU tests run on lavapipe only")
  set(SLC_SWIFTSHADER_ICD "")
endif()
set(SLC_SWIFTSHADER_TESTS test_core test_tiled test_splatting test_clustered test_determinism test_glsl_mirror)
# test_drivers compares the two in one process (it adds SwiftShader to the loader's drivers).
