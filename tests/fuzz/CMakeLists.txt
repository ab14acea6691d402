# libFuzzer targets, one per reader (docs/fuzzing.md). Only reached from the top-level CMakeLists.txt when
# DEMOSEG_BUILD_FUZZERS=ON and the compiler is clang; that build tree holds nothing else. The readers' sources
# are compiled here once more, instrumented (-fsanitize=fuzzer-no-link,address,undefined), into one static
# library; PCL, libpng and the other dependencies are Debian's uninstrumented binaries.
include(DemosegPclDeps)  # PCL (io, common) and Eigen, found as the library finds them
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

set(DEMOSEG_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
# As in DEMOSEG_SANITIZE: keep Eigen's allocator ABI equal to that of Debian's PCL binaries under ASan.
# FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION (the usual name): the PNG reader ignores chunk CRCs (src/io/png.cpp).
set(DEMOSEG_FUZZ_DEFS EIGEN_MALLOC_ALREADY_ALIGNED=1 FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)

add_library(demoseg_fuzz_readers STATIC
  ${PROJECT_SOURCE_DIR}/src/core/types.cpp
  ${PROJECT_SOURCE_DIR}/src/io/text.cpp
  ${PROJECT_SOURCE_DIR}/src/io/trajectory.cpp
  ${PROJECT_SOURCE_DIR}/src/io/png.cpp
  ${PROJECT_SOURCE_DIR}/src/io/backproject.cpp
  ${PROJECT_SOURCE_DIR}/src/io/dataset.cpp
  ${PROJECT_SOURCE_DIR}/src/io/cloud_io.cpp
  ${PROJECT_SOURCE_DIR}/src/kinect/fakenect_read.cpp
)
target_include_directories(demoseg_fuzz_readers
  PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
target_include_directories(demoseg_fuzz_readers SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(demoseg_fuzz_readers PUBLIC ${PCL_DEFINITIONS} ${DEMOSEG_FUZZ_DEFS})
target_compile_options(demoseg_fuzz_readers PUBLIC ${DEMOSEG_FUZZ_FLAGS} PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(demoseg_fuzz_readers
  PUBLIC Eigen3::Eigen pcl_common pcl_io PRIVATE PNG::PNG nlohmann_json::nlohmann_json)
demoseg_set_warnings(demoseg_fuzz_readers)

# Seconds each target runs under `ctest -L fuzz` (CI: scripts/fuzz.sh).
set(DEMOSEG_FUZZ_SECONDS 60 CACHE STRING "Run time of each fuzz target in the fuzz CTest label, seconds")

# CI runs each target for a fixed number of inputs from a fixed seed, so that a run is the same on every
# machine and a gate never depends on luck or speed (about 20-40 s a target here); long exploratory runs are
# `-max_total_time` runs by hand (docs/fuzzing.md). 0 = run for DEMOSEG_FUZZ_SECONDS instead.
set(DEMOSEG_FUZZ_RUNS 1 CACHE STRING "1: a fixed number of inputs per target from seed 1 (CI); 0: timed runs")
set(DEMOSEG_FUZZ_TARGETS pcd ply camera_json trajectory png fakenect scene_json tum_list)
set(fuzz_runs_pcd 40000)
set(fuzz_runs_ply 40000)
set(fuzz_runs_camera_json 80000)
set(fuzz_runs_trajectory 80000)
set(fuzz_runs_png 20000)
set(fuzz_runs_fakenect 2000)
set(fuzz_runs_scene_json 80000)
set(fuzz_runs_tum_list 40000)
foreach(t IN LISTS DEMOSEG_FUZZ_TARGETS)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE demoseg_fuzz_readers)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  demoseg_set_warnings(fuzz_${t})
  # The working corpus (new inputs land there) lives in the build tree; the committed seeds are read only.
  set(work "${CMAKE_CURRENT_BINARY_DIR}/corpus/${t}")
  set(art "${CMAKE_CURRENT_BINARY_DIR}/artifacts/${t}")
  file(MAKE_DIRECTORY "${work}" "${art}")
  set(dict)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.dict")
    set(dict "-dict=${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.dict")
  endif()
  if(DEMOSEG_FUZZ_RUNS)
    set(budget -seed=1 -runs=${fuzz_runs_${t}})
  else()
    set(budget -max_total_time=${DEMOSEG_FUZZ_SECONDS})
  endif()
  add_test(NAME fuzz.${t}
           COMMAND fuzz_${t} ${budget} -timeout=10 -rss_limit_mb=2048
                   -print_final_stats=1 ${dict} -artifact_prefix=${art}/ "${work}"
                   "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}")
  # Label fuzz gates CI (scripts/fuzz.sh runs ctest -L '^fuzz$'); a target whose known finding is not fixed
  # yet would move to fuzz-open, which runs only by hand.
  set(label fuzz)
  set_tests_properties(fuzz.${t} PROPERTIES LABELS ${label} TIMEOUT 600)
endforeach()
