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
# The cases that run there: every test of a binary, or a chosen subset where the whole would add
# minutes (measured on the loaded 2-core machine, SwiftShader: TiledGpu.MatchesUnculled 131 s,
# Splatting.EqualsUnculled 77 s, Core's two convergence tests 69 s); all 70 cases took 10.5 min,
# this subset about 4.5 min. Every case passes there (checked once with "*").
set(SLC_SWIFTSHADER_FILTERS
  "test_clustered=*-Clustered.BatchesEqualUnculled"
  "test_tiled=TiledGpu.BallotAndAtomicListBitsAgree:TiledGpu.EmptyTilesAreZero:TiledGpu.GlslMatchesCpuRecount:TileCull.*"
  "test_splatting=*-Splatting.EqualsUnculled"
  "test_core=Core.SameSeedSameImage:Core.DifferentSeedsDifferentImages:Core.GpuBoundsEqualCpp:Core.HardAlphasStayFinite"
  "test_determinism=*"
  "test_glsl_mirror=*"
  "test_vk=*")  # reflection, bind() checks and owners on the descriptor-set path (7 s)
function(slc_swiftshader_test name)
  foreach(entry ${SLC_SWIFTSHADER_FILTERS})
    string(REPLACE "=" ";" pair "${entry}")
    list(GET pair 0 binary)
    list(GET pair 1 filter)
    if(SLC_SWIFTSHADER_ICD AND binary STREQUAL name)
      add_test(NAME ${name}.swiftshader COMMAND ${name} --gtest_filter=${filter})
      set_tests_properties(${name}.swiftshader PROPERTIES LABELS swiftshader TIMEOUT 900
        ENVIRONMENT "SLC_VALIDATION=1;VK_ICD_FILENAMES=${SLC_SWIFTSHADER_ICD}")
    endif()
  endforeach()
endfunction()
