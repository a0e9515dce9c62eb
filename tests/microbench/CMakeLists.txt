# Google Benchmark microbenchmarks: the shared core on the CPU and every backend's GPU passes.
# See README.md here.
add_executable(slc_microbench_core bench_core.cpp)  # CPU only: the core and tiled/tile_cull.h
target_link_libraries(slc_microbench_core PRIVATE slc_core benchmark::benchmark)
target_include_directories(slc_microbench_core PRIVATE ${CMAKE_SOURCE_DIR}/backends)
add_dependencies(unit_tests slc_microbench_core)

add_executable(slc_microbench_gpu bench_gpu.cpp)
target_link_libraries(slc_microbench_gpu PRIVATE slc_bench benchmark::benchmark)

# Smoke tests: a short run whose JSON output must parse and hold error-free benchmarks.
set(SLC_MICROBENCH_CHECK ${CMAKE_SOURCE_DIR}/.venv/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/check_json.py)
add_test(NAME microbench_core COMMAND ${SLC_MICROBENCH_CHECK} $<TARGET_FILE:slc_microbench_core> --benchmark_min_time=0.01
  "--benchmark_filter=diffuse|glossy/alpha_milli:100/|spheroid_vs_frustum/alpha_milli:100/|sphere_vs_frustum|tile_test/glossy:1/alpha_milli:100|inside_bounds")
set_tests_properties(microbench_core PROPERTIES LABELS unit TIMEOUT 120)
add_test(NAME microbench_gpu COMMAND ${SLC_MICROBENCH_CHECK} $<TARGET_FILE:slc_microbench_gpu> --benchmark_min_time=0.01
  "--benchmark_filter=^gpu/cornell-box/")
set_tests_properties(microbench_gpu PROPERTIES LABELS gpu TIMEOUT 300
  ENVIRONMENT "SLC_VALIDATION=1;SLC_BENCH_RESOLUTION=64x36;SLC_BENCH_RSM=16")
