# A second Vulkan driver for the GPU tests: Google's SwiftShader, which Debian's
# chromium package ships (scripts/setup installs it). An independent implementation with its own
# compiler, subgroup size 4, no geometry shaders and no VK_KHR_push_descriptor (so it takes the
# descriptor-set binding path and clustered's vertex pulling). Each binary below runs once more on
# it, as the CTest BINARY.swiftshader (label swiftshader), under the validation layer with only its
# ICD visible. Where it is not installed the GPU tests run on lavapipe alone and CMake says so.
find_file(SLC_SWIFTSHADER_ICD vk_swiftshader_icd.json PATHS /usr/lib/chromium NO_DEFAULT_PATH)
if(NOT SLC_SWIFTSHADER_ICD)
  message(STATUS "SwiftShader (chromium's vk_swiftshader_icd.json) not found: GPU tests run on lavapipe only")
  set(SLC_SWIFTSHADER_ICD "")
endif()
# The cases that run there: every GPU test binary but test_drivers (which compares the two drivers
# itself), test_ellipsoid (one case, 74 s there) and test_reference_cache (file logic that no driver
# touches, and sweeps that the other binaries run there too), each whole or without its costliest
# cases. The 19 binaries but test_drivers, whole, took 1195 s on SwiftShader (measured with both cores busy), as long as
# the rest of the suite; this set takes about 250 s. What is left out (seconds there) runs on
# lavapipe, and each left-out property has a cheaper case here on the same path: statistical
# convergence (Core.StochasticMean 40, Core.FixedRangeBias 39, the two Beckmann convergences 24 + 29,
# ToolRecord.Seeds 28), the widest parameter grids (TiledGpu.MatchesUnculled 67 and BatchesAndTileShapes
# 19, Splatting.EqualsUnculled 48, Batching 48, TileCullingGpu.OptionsMatchUnculled 37, Dynamic's
# animations 22-25), sweeps over many runs (Sweep.ShardsMerged 22, Interrupted 11, AnEditedScene 8)
# and VPL flux sums (36, 19, 19); and TiledGpu.TileGroupsByTheFrame (15: a rule of the host code, six
# backends made).
# Splatting.EqualsUnculledNeedleSpheroids runs there the case that failed before splat.vert dilated
# its proxies (roughness-plane-beckmann at alpha 0.001: a needle under SwiftShader's 4 sub-pixel
# bits missed a pixel's VPL; docs/device-check.md).
set(SLC_SWIFTSHADER_FILTERS
  "test_batching=*-Batching.BandedPassesEqualOneDispatchBitForBit"
  "test_beckmann_gpu=Beckmann.GlslEqualsCpp:Beckmann.OneBounceMatchesQuadrature:Beckmann.CullingBackendsEqualUnculled"
  "test_clustered=*"
  "test_core=*-Core.StochasticMeanConvergesToReference:Core.FixedRangeBiasDoesNotFall"
  "test_determinism=*"
  "test_dynamic=Dynamic.BadTimelineNamesTheOption:Dynamic.TemporalMetricsOfAStaticScene"
  "test_effects=Effects.*:Radiometry.VplSumMatchesQuadratureOfOneBounce:Assets/AssetScene.EveryBackendEqualsUnculled/1"
  "test_frontend=*-Frontend.VplFluxSumsToTheSpotFlux"
  "test_glsl_mirror=*"
  "test_long_work=*"
  "test_oracle=*"
  "test_record=ToolRecord.FinalIsDirectPlusIndirectAndErrorsAreItsImages"
  "test_runner=Metrics.*:Record.*:Sweep.AFailedConfigurationIsRecordedAndTheSweepGoesOn:Sweep.BadPlanNamesFileFieldAndValue"
  "test_splatting=*-Splatting.EqualsUnculled"
  "test_tile_culling=TileCullingGpu.GlslMatchesCpuRecount"
  "test_tiled=*-TiledGpu.MatchesUnculled:TiledGpu.BatchesAndTileShapes:TiledGpu.TileGroupsByTheFrame"
  "test_vk=*")
function(slc_swiftshader_test name)
  foreach(entry ${SLC_SWIFTSHADER_FILTERS})
    string(REPLACE "=" ";" pair "${entry}")
    list(GET pair 0 binary)
    list(GET pair 1 filter)
    if(SLC_SWIFTSHADER_ICD AND binary STREQUAL name)
      add_test(NAME ${name}.swiftshader COMMAND ${name} --gtest_filter=${filter})
      # COST: a long test starts first, so that a clean clone (no CTest timings yet) ends on short ones.
      set_tests_properties(${name}.swiftshader PROPERTIES LABELS swiftshader TIMEOUT 900 COST 30
        ENVIRONMENT "SLC_VALIDATION=1;VK_ICD_FILENAMES=${SLC_SWIFTSHADER_ICD}")
    endif()
  endforeach()
endfunction()
