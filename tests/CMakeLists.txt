include(GoogleTest)
# Three kinds of test binary:
#   unit   CPU only, linking the scene layer and below (and header-only CPU mirrors such as
#          tiled/tile_cull.h): the sanitizer build runs these (target unit_tests).
#   host   CPU only, the plan logic of the harness: they link all of it, GPU layers included, which
#          would more than double the sanitizer build (205 s of CPU to compile beside its 153), so only
#          the Release build runs them.
#   gpu    every other test_*.cpp: a Vulkan device, under the validation layer.
set(SLC_UNIT_TESTS test_bound_slack test_bounds test_estimator test_beckmann test_scene test_tile_test)
set(SLC_HOST_TESTS test_plans test_shard test_parameters)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS test_*.cpp)
include(drivers.cmake)
# What every test target is built with: LIBRARY, -O1 (a test file is mostly gtest and JSON set-up,
# and at -O3 their code generation was most of the build: 475 of 790 s of CPU; the libraries under
# test stay at the build type's level), the paths it is told.
function(slc_test_flags name library)
  target_link_libraries(${name} PRIVATE ${library} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/backends)
  target_compile_options(${name} PRIVATE -O1)
  target_compile_definitions(${name} PRIVATE SLC_BIN="$<TARGET_FILE:slcbench>" SLC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()
# The headers every test file parses (gtest, nlohmann/json, fmt, GLM, Vulkan), precompiled once
# with those flags and reused by every test; the layers above the scene's add include paths only.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/test_pch.cpp "")
add_library(slc_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/test_pch.cpp)
slc_test_flags(slc_test_pch slc_scene)
target_precompile_headers(slc_test_pch PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <fmt/core.h> <glm/glm.hpp>
  <vulkan/vulkan.h> <algorithm> <filesystem> <fstream> <map> <string> <vector>)
add_custom_target(unit_tests)
foreach(src ${TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_precompile_headers(${name} REUSE_FROM slc_test_pch)
  if(name IN_LIST SLC_UNIT_TESTS)
    slc_test_flags(${name} slc_scene)
    add_dependencies(unit_tests ${name})
    set(label unit)
  elseif(name IN_LIST SLC_HOST_TESTS)
    slc_test_flags(${name} slc_bench)
    set(label host)
  else()
    slc_test_flags(${name} slc_bench)
    set(label gpu)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT SLC_VALIDATION=1 TIMEOUT 600 LABELS ${label})
  if(name STREQUAL test_drivers AND SLC_SWIFTSHADER_ICD)
    target_compile_definitions(${name} PRIVATE SLC_SWIFTSHADER_ICD="${SLC_SWIFTSHADER_ICD}")
  endif()
  slc_swiftshader_test(${name})  # the second driver (tests/drivers.cmake)
endforeach()
# scripts/device-bundle: a relocated bundle runs under env -i with no library from outside.
add_test(NAME device_bundle COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_bundle.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(device_bundle PROPERTIES TIMEOUT 300)

# Results schema, report and perf-check (Python, from the venv that scripts/setup makes).
set(SLC_PYTHON ${CMAKE_SOURCE_DIR}/.venv/bin/python)
# findings and measured read the same report of the fixture: one process makes it once.
foreach(part schema analysis intervals plans ladder analyze "findings measured" report browser perfcheck backends variants
    noexec)
  string(REPLACE " " "_" name "${part}")
  separate_arguments(parts UNIX_COMMAND "${part}")
  add_test(NAME report_${name} COMMAND ${SLC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py ${parts})
  set_tests_properties(report_${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 COST 20)
endforeach()
# --version, the README's scene, exit statuses of the binary and scripts, export-csv, compare, schema descriptions.
foreach(part version readme exit_status csv compare schema backends)
  add_test(NAME cli_${part} COMMAND ${SLC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py $<TARGET_FILE:slcbench> ${part})
  set_tests_properties(cli_${part} PROPERTIES TIMEOUT 300)
endforeach()
# `slcbench run --capture`: a RenderDoc capture that replays and holds every timed pass by name
# (skipped only where RenderDoc is not installed: tests/check_skips.py).
add_test(NAME capture COMMAND ${SLC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_capture.py $<TARGET_FILE:slcbench>)
set_tests_properties(capture PROPERTIES LABELS gpu SKIP_RETURN_CODE 77 TIMEOUT 300)
# perf-check's time part is advisory with --times advisory (scripts/test), its counts strict.
add_test(NAME perfcheck_times COMMAND ${SLC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_perfcheck_times.py)
# The tool's real output validates against the schema, and the report reads it.
set(SLC_RESULTS_DIR ${CMAKE_CURRENT_BINARY_DIR}/results-check)
add_test(NAME results_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${SLC_RESULTS_DIR})
add_test(NAME results_slcbench COMMAND $<TARGET_FILE:slcbench> run --scene cornell-box --backend all
  --resolution 48x32 --rsm 16 --frames 1 --out ${SLC_RESULTS_DIR}/r.json --images ${SLC_RESULTS_DIR}/img)
add_test(NAME results_schema COMMAND ${SLC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validate_results.py
  ${SLC_RESULTS_DIR}/r.json ${CMAKE_SOURCE_DIR}/results/schema.json)
add_test(NAME results_report COMMAND ${SLC_PYTHON} ${CMAKE_SOURCE_DIR}/scripts/report
  ${SLC_RESULTS_DIR}/r.json --out ${SLC_RESULTS_DIR}/report)
# The schema's run parameters are the parameter table's (slcbench parameters), and so are those
# the tool records.
add_test(NAME parameters_schema COMMAND ${SLC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_parameters.py
  $<TARGET_FILE:slcbench> ${CMAKE_SOURCE_DIR}/results/schema.json ${SLC_RESULTS_DIR}/r.json)
set_tests_properties(results_clean PROPERTIES FIXTURES_SETUP slc_results_clean)
set_tests_properties(results_slcbench PROPERTIES FIXTURES_SETUP slc_results FIXTURES_REQUIRED slc_results_clean TIMEOUT 600)
set_tests_properties(results_schema results_report parameters_schema PROPERTIES FIXTURES_REQUIRED slc_results TIMEOUT 300)
# scripts/sweep-slurm on a single-node Slurm cluster that the test starts and stops (root;
# skipped only where slurm-wlm or munge is not installed).
add_test(NAME slurm_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh $<TARGET_FILE:slcbench>
  ${CMAKE_CURRENT_SOURCE_DIR}/data/plans/slurm.json ${SLC_PYTHON})
set_tests_properties(slurm_sweep PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 900 COST 40)
# Every C++ file is as clang-format (.clang-format: lines up to 120 characters) writes it.
file(GLOB_RECURSE SLC_CXX_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/harness/*.cpp ${CMAKE_SOURCE_DIR}/harness/*.h
  ${CMAKE_SOURCE_DIR}/backends/*.cpp ${CMAKE_SOURCE_DIR}/backends/*.h ${CMAKE_SOURCE_DIR}/tests/*.cpp
  ${CMAKE_SOURCE_DIR}/tests/*.h ${CMAKE_SOURCE_DIR}/shaders/config.h)
find_program(SLC_CLANG_FORMAT clang-format)
if(SLC_CLANG_FORMAT)
  add_test(NAME format COMMAND ${SLC_CLANG_FORMAT} --dry-run --Werror ${SLC_CXX_FILES})
  set_tests_properties(format PROPERTIES LABELS unit)
endif()
