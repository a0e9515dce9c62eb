cmake_minimum_required(VERSION 3.25)
# MIT licence (LICENSE); the optional assets keep their own (scenes/CREDITS.md).
project(slcbench VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "Benchmark harness for stochastic light culling of VPLs (MIT licence)"
  HOMEPAGE_URL "https://github.com/slcbench/slcbench")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# A library's files compiled in batches (CMake's unity build): the headers they share (nlohmann/json,
# fmt, GLM, Vulkan) are parsed once a batch, not once a file, which takes a clean build of slcbench from
# 304 to 117 s of CPU. -DCMAKE_UNITY_BUILD=OFF rebuilds file by file, for small incremental changes.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SLC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SLC_SANITIZE)
  # -O1: at -O0 the sanitized tests run 40x slower than Release (test_shard); -O1 keeps the stacks readable.
  # Line tables are all a sanitizer's report needs, and a sixth less to compile than full -g.
  add_compile_options(-O1 -gline-tables-only -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)

find_package(Vulkan REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(assimp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_program(GLSLANG glslangValidator REQUIRED)

# Build-time SPIR-V: one .spv per shader, named by its file (shaders/<layer>/NAME -> NAME.spv);
# a compile error fails the build with file and line.
file(GLOB_RECURSE SHADER_SOURCES CONFIGURE_DEPENDS shaders/*.comp shaders/*.vert shaders/*.frag shaders/*.geom)
file(GLOB_RECURSE SHADER_INCLUDES CONFIGURE_DEPENDS shaders/*.glsl shaders/*.h)
set(SPIRV_DIR ${CMAKE_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${SPIRV_DIR})
set(SPIRV_FILES)
function(add_spirv src spv)  # further arguments: glslang options such as -DNAME
  add_custom_command(OUTPUT ${spv}
    COMMAND ${GLSLANG} --quiet -V --target-env vulkan1.2 -I${CMAKE_SOURCE_DIR}/shaders ${ARGN} ${src} -o ${spv}
    DEPENDS ${src} ${SHADER_INCLUDES}
    COMMENT "glslang ${spv}" VERBATIM)
  set(SPIRV_FILES ${SPIRV_FILES} ${spv} PARENT_SCOPE)
endfunction()
foreach(src ${SHADER_SOURCES})
  get_filename_component(name ${src} NAME)
  add_spirv(${src} ${SPIRV_DIR}/${name}.spv)
endforeach()
# A variant whose capability a device may lack is a second module, not a specialization constant.
add_spirv(${CMAKE_SOURCE_DIR}/shaders/tiled/tile_cull.comp ${SPIRV_DIR}/tile_cull_ballot.comp.spv -DSLC_LIST_BALLOT)
# Clustered's conservative vertex pulling, for devices without geometry shaders.
add_spirv(${CMAKE_SOURCE_DIR}/shaders/clustered/cluster_raster.vert ${SPIRV_DIR}/cluster_raster_pull.vert.spv
  -DCLUSTER_PULL)
add_custom_target(shaders ALL DEPENDS ${SPIRV_FILES})

# The layers, each a library that links only the ones below it (docs/architecture.md):
#   core      errors, the shared math (mirrors shaders/slc_math.glsl), parameter rows, frame settings
#   gpu       the Vulkan helpers
#   scene     scene files, meshes, animation
#   backends  the culling backends behind backends/backend.h: gpu and core only
#   frame     front end, render, metrics, images
#   bench     parameters through merge: what the slcbench CLI runs
add_library(slc_core STATIC harness/core/bound_slack.cpp harness/core/parameter.cpp harness/core/progress.cpp
  harness/core/settings.cpp)
target_include_directories(slc_core PUBLIC harness/core shaders)
target_compile_definitions(slc_core PUBLIC GLM_FORCE_DEPTH_ZERO_TO_ONE GLM_FORCE_RADIANS GLM_ENABLE_EXPERIMENTAL)
target_link_libraries(slc_core PUBLIC glm::glm nlohmann_json::nlohmann_json fmt::fmt)

file(GLOB GPU_SOURCES CONFIGURE_DEPENDS harness/gpu/*.cpp)
add_library(slc_gpu STATIC ${GPU_SOURCES})
add_dependencies(slc_gpu shaders)
target_include_directories(slc_gpu PUBLIC harness/gpu)
target_compile_definitions(slc_gpu PRIVATE SLC_SPIRV_DIR="${SPIRV_DIR}")
target_link_libraries(slc_gpu PUBLIC slc_core Vulkan::Vulkan PRIVATE ${CMAKE_DL_LIBS})

file(GLOB SCENE_SOURCES CONFIGURE_DEPENDS harness/scene/*.cpp)
add_library(slc_scene STATIC ${SCENE_SOURCES})
target_include_directories(slc_scene PUBLIC harness/scene)
target_compile_definitions(slc_scene PRIVATE SLC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(slc_scene PUBLIC slc_core PRIVATE assimp::assimp)

file(GLOB BACKEND_SOURCES CONFIGURE_DEPENDS backends/*.cpp backends/*/*.cpp)
add_library(slc_backends STATIC ${BACKEND_SOURCES})
target_include_directories(slc_backends PUBLIC backends)
target_link_libraries(slc_backends PUBLIC slc_gpu)

file(GLOB FRAME_SOURCES CONFIGURE_DEPENDS harness/frame/*.cpp)
add_library(slc_frame STATIC ${FRAME_SOURCES})
target_include_directories(slc_frame PUBLIC harness/frame)
target_link_libraries(slc_frame PUBLIC slc_backends slc_scene PRIVATE OpenEXR::OpenEXR)

# The commit the build is made from (and "-dirty" with changes), checked at every build.
set(SLC_BUILD_COMMIT ${CMAKE_BINARY_DIR}/build_commit.cpp)
add_custom_target(build_commit BYPRODUCTS ${SLC_BUILD_COMMIT}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${SLC_BUILD_COMMIT}
    -P ${CMAKE_SOURCE_DIR}/cmake/build_commit.cmake)
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS harness/bench/*.cpp)
list(REMOVE_ITEM BENCH_SOURCES ${CMAKE_SOURCE_DIR}/harness/bench/main.cpp)
add_library(slc_bench STATIC ${BENCH_SOURCES} ${SLC_BUILD_COMMIT})
add_dependencies(slc_bench build_commit)
target_include_directories(slc_bench PUBLIC harness/bench)
target_link_libraries(slc_bench PUBLIC slc_frame)

add_executable(slcbench harness/bench/main.cpp)
target_link_libraries(slcbench PRIVATE slc_bench CLI11::CLI11)
target_compile_definitions(slcbench PRIVATE SLC_VERSION="${PROJECT_VERSION}")

enable_testing()
add_subdirectory(tests)
add_subdirectory(tests/microbench)

# The scene loader under libFuzzer (clang only): a bounded run is a test.
option(SLC_FUZZ "Build the libFuzzer target for the scene loader (needs clang)" OFF)
if(SLC_FUZZ)
  # libFuzzer's coverage instrumentation in the scene layer it drives (the sanitizer runtime gives
  # the other tests that link it do-nothing hooks), so that the scene sources compile once.
  target_compile_options(slc_scene PRIVATE -fsanitize=fuzzer-no-link)
  add_executable(fuzz_scene tests/fuzz/fuzz_scene.cpp)
  target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_scene PRIVATE slc_scene)
  add_dependencies(unit_tests fuzz_scene)
  set(SLC_FUZZ_SECONDS 30 CACHE STRING "Length of the fuzz test")
  add_test(NAME fuzz_scene COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
    sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && \"$0\" -max_total_time=${SLC_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \"$1\" \"$2\""
    $<TARGET_FILE:fuzz_scene> ${CMAKE_BINARY_DIR}/fuzz_corpus ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus)
  set_tests_properties(fuzz_scene PROPERTIES LABELS unit TIMEOUT 600)
endif()
