cmake_minimum_required(VERSION 3.25)
# MIT licence (LICENSE); the optional assets keep their own (scenes/CREDITS.md).
project(slcbench VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "Benchmark harness for stochastic light culling of VPLs (MIT licence)"
  HOMEPAGE_URL "https://github.com/slcbench/slcbench")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SLC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SLC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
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

# Build-time SPIR-V: one .spv per shader; a compile error fails the build with file and line.
file(GLOB SHADER_SOURCES CONFIGURE_DEPENDS shaders/*.comp shaders/*.vert shaders/*.frag shaders/*.geom)
file(GLOB SHADER_INCLUDES CONFIGURE_DEPENDS shaders/*.glsl shaders/*.h)
set(SPIRV_DIR ${CMAKE_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${SPIRV_DIR})
set(SPIRV_FILES)
function(add_spirv src spv)  # further arguments: glslang options such as -DNAME
  add_custom_command(OUTPUT ${spv}
    COMMAND ${GLSLANG} --quiet -V --target-env vulkan1.3 -I${CMAKE_SOURCE_DIR}/shaders ${ARGN} ${src} -o ${spv}
    DEPENDS ${src} ${SHADER_INCLUDES}
    COMMENT "glslang ${spv}" VERBATIM)
  set(SPIRV_FILES ${SPIRV_FILES} ${spv} PARENT_SCOPE)
endfunction()
foreach(src ${SHADER_SOURCES})
  get_filename_component(name ${src} NAME)
  add_spirv(${src} ${SPIRV_DIR}/${name}.spv)
endforeach()
# A variant whose capability a device may lack is a second module, not a specialization constant.
add_spirv(${CMAKE_SOURCE_DIR}/shaders/tile_cull.comp ${SPIRV_DIR}/tile_cull_ballot.comp.spv -DSLC_LIST_BALLOT)
# Clustered's conservative vertex pulling, for devices without geometry shaders (issue 27).
add_spirv(${CMAKE_SOURCE_DIR}/shaders/cluster_raster.vert ${SPIRV_DIR}/cluster_raster_pull.vert.spv -DCLUSTER_PULL)
add_custom_target(shaders ALL DEPENDS ${SPIRV_FILES})

file(GLOB HARNESS_SOURCES CONFIGURE_DEPENDS harness/*.cpp)
list(REMOVE_ITEM HARNESS_SOURCES ${CMAKE_SOURCE_DIR}/harness/main.cpp)
file(GLOB BACKEND_SOURCES CONFIGURE_DEPENDS backends/*.cpp backends/*/*.cpp)
# The commit the build is made from (and "-dirty" with changes), checked at every build.
set(SLC_BUILD_COMMIT ${CMAKE_BINARY_DIR}/build_commit.cpp)
add_custom_target(build_commit BYPRODUCTS ${SLC_BUILD_COMMIT}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${SLC_BUILD_COMMIT}
    -P ${CMAKE_SOURCE_DIR}/cmake/build_commit.cmake)
add_library(slc STATIC ${HARNESS_SOURCES} ${BACKEND_SOURCES} ${SLC_BUILD_COMMIT})
add_dependencies(slc shaders build_commit)
target_include_directories(slc PUBLIC harness backends shaders)
target_compile_definitions(slc PUBLIC
  SLC_SPIRV_DIR="${SPIRV_DIR}" SLC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLM_FORCE_DEPTH_ZERO_TO_ONE GLM_FORCE_RADIANS GLM_ENABLE_EXPERIMENTAL)
target_link_libraries(slc PUBLIC Vulkan::Vulkan glm::glm nlohmann_json::nlohmann_json
  OpenEXR::OpenEXR assimp::assimp fmt::fmt)

add_executable(slcbench harness/main.cpp)
target_link_libraries(slcbench PRIVATE slc CLI11::CLI11)
target_compile_definitions(slcbench PRIVATE SLC_VERSION="${PROJECT_VERSION}")

enable_testing()
add_subdirectory(tests)
add_subdirectory(harness/microbench)

# The scene loader under libFuzzer (clang only): a bounded run is a test.
option(SLC_FUZZ "Build the libFuzzer target for the scene loader (needs clang)" OFF)
if(SLC_FUZZ)
  add_executable(fuzz_scene tests/fuzz/fuzz_scene.cpp harness/scene.cpp harness/scene_json.cpp harness/primitives.cpp
    harness/mesh_import.cpp harness/animation.cpp)
  target_include_directories(fuzz_scene PRIVATE harness shaders)
  target_compile_definitions(fuzz_scene PRIVATE SLC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_scene PRIVATE glm::glm nlohmann_json::nlohmann_json assimp::assimp)
  set(SLC_FUZZ_SECONDS 60 CACHE STRING "Length of the fuzz test")
  add_test(NAME fuzz_scene COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
    sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && \"$0\" -max_total_time=${SLC_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \"$1\" \"$2\""
    $<TARGET_FILE:fuzz_scene> ${CMAKE_BINARY_DIR}/fuzz_corpus ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus)
  set_tests_properties(fuzz_scene PROPERTIES LABELS unit TIMEOUT 600)
endif()
