cmake_minimum_required(VERSION 3.25)
project(slcbench LANGUAGES CXX)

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
foreach(src ${SHADER_SOURCES})
  get_filename_component(name ${src} NAME)
  set(spv ${SPIRV_DIR}/${name}.spv)
  add_custom_command(OUTPUT ${spv}
    COMMAND ${GLSLANG} --quiet -V --target-env vulkan1.3 -I${CMAKE_SOURCE_DIR}/shaders ${src} -o ${spv}
    DEPENDS ${src} ${SHADER_INCLUDES}
    COMMENT "glslang ${name}" VERBATIM)
  list(APPEND SPIRV_FILES ${spv})
endforeach()
add_custom_target(shaders ALL DEPENDS ${SPIRV_FILES})

file(GLOB HARNESS_SOURCES CONFIGURE_DEPENDS harness/*.cpp)
list(REMOVE_ITEM HARNESS_SOURCES ${CMAKE_SOURCE_DIR}/harness/main.cpp)
file(GLOB BACKEND_SOURCES CONFIGURE_DEPENDS backends/*.cpp backends/*/*.cpp)
add_library(slc STATIC ${HARNESS_SOURCES} ${BACKEND_SOURCES})
add_dependencies(slc shaders)
target_include_directories(slc PUBLIC harness backends shaders)
target_compile_definitions(slc PUBLIC
  SLC_SPIRV_DIR="${SPIRV_DIR}" SLC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GLM_FORCE_DEPTH_ZERO_TO_ONE GLM_FORCE_RADIANS GLM_ENABLE_EXPERIMENTAL)
target_link_libraries(slc PUBLIC Vulkan::Vulkan glm::glm nlohmann_json::nlohmann_json
  OpenEXR::OpenEXR assimp::assimp fmt::fmt)

add_executable(slcbench harness/main.cpp)
target_link_libraries(slcbench PRIVATE slc CLI11::CLI11)

enable_testing()
add_subdirectory(tests)
