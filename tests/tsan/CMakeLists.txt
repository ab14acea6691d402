# ThreadSanitizer targets for the code that runs threads (docs/reliability.md, "Sanitizers"). Reached from
# the top-level CMakeLists.txt only in the clang sanitizer tree (DEMOSEG_BUILD_FUZZERS=ON, scripts/fuzz.sh):
# the OpenMP stages' sources are compiled once more with -fsanitize=thread and LLVM's libomp, whose OMPT tool
# Archer (libarcher.so, Debian's libomp-14-dev) tells TSan about OpenMP's barriers and reductions; GCC's libgomp
# is not instrumented and would report its own barriers. PCL is used for its headers only.
set(DEMOSEG_TSAN_FLAGS -fsanitize=thread -fno-omit-frame-pointer -g -O1)
find_package(Threads)

# demoseg_node's hand-off between roscpp's spinner thread and its processing thread: the node's own
# NodeMailbox (include/demoseg/ros/mailbox.hpp, header-only and free of ROS) driven by plain threads, since
# roscpp is not instrumented. Needs neither ROS, PCL nor OpenMP, hence ahead of the checks below.
add_executable(tsan_node_mailbox tsan_node_mailbox.cpp)
target_include_directories(tsan_node_mailbox PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_options(tsan_node_mailbox PRIVATE ${DEMOSEG_TSAN_FLAGS})
target_link_options(tsan_node_mailbox PRIVATE -fsanitize=thread)
target_link_libraries(tsan_node_mailbox PRIVATE Threads::Threads)
demoseg_set_warnings(tsan_node_mailbox)
add_test(NAME tsan.ros_mailbox COMMAND tsan_node_mailbox)
# ignore_noninstrumented_modules=0 as for the grabber below: at 1, clang 14's TSan ignores the accesses
# inside interceptors (memcpy and the like), and no libomp here needs it.
set_tests_properties(tsan.ros_mailbox PROPERTIES LABELS tsan TIMEOUT 300 ENVIRONMENT
                     "TSAN_OPTIONS=ignore_noninstrumented_modules=0 halt_on_error=1 exitcode=66 history_size=7")

find_package(OpenMP COMPONENTS CXX)
find_library(DEMOSEG_ARCHER NAMES archer libarcher.so PATHS /usr/lib/llvm-14/lib /usr/lib/llvm-15/lib)
if(NOT OpenMP_CXX_FOUND OR NOT DEMOSEG_ARCHER)
  # Not a silent skip: the gate runs the tsan label, and this test fails it with the reason.
  message(WARNING "demoseg: no OpenMP for clang or no libarcher.so (apt-get install libomp-dev): TSan targets not built")
  add_test(NAME tsan.unavailable COMMAND ${CMAKE_COMMAND} -E echo "no OpenMP for clang or no libarcher.so: apt-get install libomp-dev")
  set_tests_properties(tsan.unavailable PROPERTIES LABELS tsan WILL_FAIL ON)
  return()
endif()
find_path(DEMOSEG_PCL_INCLUDE pcl/point_types.h PATH_SUFFIXES pcl-1.13 pcl-1.12 pcl-1.14)

add_library(demoseg_tsan_stages STATIC
  ${PROJECT_SOURCE_DIR}/src/core/types.cpp
  ${PROJECT_SOURCE_DIR}/src/registration/preprocess.cpp
  ${PROJECT_SOURCE_DIR}/src/segmentation/classify.cpp
  ${PROJECT_SOURCE_DIR}/src/segmentation/wall_plane.cpp
)
target_include_directories(demoseg_tsan_stages PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
target_include_directories(demoseg_tsan_stages SYSTEM PUBLIC ${DEMOSEG_PCL_INCLUDE})
target_compile_options(demoseg_tsan_stages PUBLIC ${DEMOSEG_TSAN_FLAGS})
target_link_libraries(demoseg_tsan_stages PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)

set(tsan_env "OMP_TOOL_LIBRARIES=${DEMOSEG_ARCHER}"
             "TSAN_OPTIONS=ignore_noninstrumented_modules=1 halt_on_error=1 exitcode=66 history_size=7")
foreach(t stages selftest)
  add_executable(tsan_${t} tsan_${t}.cpp)
  target_compile_options(tsan_${t} PRIVATE ${DEMOSEG_TSAN_FLAGS})
  target_link_options(tsan_${t} PRIVATE -fsanitize=thread)
  target_link_libraries(tsan_${t} PRIVATE OpenMP::OpenMP_CXX)
  add_test(NAME tsan.${t} COMMAND tsan_${t})
  set_tests_properties(tsan.${t} PROPERTIES LABELS tsan TIMEOUT 300 ENVIRONMENT "${tsan_env}")
endforeach()
target_link_libraries(tsan_stages PRIVATE demoseg_tsan_stages)
demoseg_set_warnings(tsan_stages)
# The self-test must be caught: TSan's report (exit 66) is its pass.
set_tests_properties(tsan.selftest PROPERTIES PASS_REGULAR_EXPRESSION "ThreadSanitizer: data race")

# The Kinect grabber's event-loop std::thread on Debian's fakenect, which replays a recording through the real
# libfreenect API, so the loop thread runs the same code as on a device. libfreenect and fakenect stay
# uninstrumented C; the grabber needs PCL's headers only, and core/types.cpp from demoseg_tsan_stages. Not
# fakenect.cpp (the writer needs demoseg's io library): the test writes its own recording. src/kinect is not
# part of this tree, hence its fakenect search once more.
find_package(PkgConfig)
find_package(Threads)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(FREENECT libfreenect)
endif()
find_path(DEMOSEG_FAKENECT_DIR NAMES libfreenect.so.0.5 libfreenect.so
          PATHS ${FREENECT_LIBRARY_DIRS}/fakenect /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/fakenect NO_DEFAULT_PATH)
if(NOT FREENECT_FOUND OR NOT DEMOSEG_FAKENECT_DIR OR NOT Threads_FOUND)
  # As tsan.unavailable: install-deps.sh installs libfreenect-dev, so its absence fails the gate, not skips it.
  message(WARNING "demoseg: no libfreenect-dev or no fakenect (<libdir>/fakenect): tsan.kinect_grabber not built")
  add_test(NAME tsan.kinect_unavailable COMMAND ${CMAKE_COMMAND} -E echo "no libfreenect or fakenect: apt-get install libfreenect-dev")
  set_tests_properties(tsan.kinect_unavailable PROPERTIES LABELS tsan WILL_FAIL ON)
  return()
endif()
add_library(demoseg_tsan_kinect STATIC
  ${PROJECT_SOURCE_DIR}/src/kinect/calibration.cpp
  ${PROJECT_SOURCE_DIR}/src/kinect/fakenect_read.cpp
  ${PROJECT_SOURCE_DIR}/src/kinect/grabber.cpp
  ${PROJECT_SOURCE_DIR}/src/kinect/registration.cpp
)
target_include_directories(demoseg_tsan_kinect SYSTEM PRIVATE ${FREENECT_INCLUDE_DIRS})
target_link_libraries(demoseg_tsan_kinect PUBLIC demoseg_tsan_stages PRIVATE ${FREENECT_LINK_LIBRARIES}
                      Threads::Threads ${CMAKE_DL_LIBS})
add_executable(tsan_grabber tsan_grabber.cpp)
target_link_options(tsan_grabber PRIVATE -fsanitize=thread)
target_link_libraries(tsan_grabber PRIVATE demoseg_tsan_kinect)
demoseg_set_warnings(tsan_grabber)
# Linked against the real libfreenect; LD_LIBRARY_PATH puts fakenect's first, as libfreenect-bin's `fakenect`
# wrapper does. The program writes its recording and sets FAKENECT_PATH for the replays itself.
add_test(NAME tsan.kinect_grabber COMMAND tsan_grabber ${CMAKE_CURRENT_BINARY_DIR}/kinect-scratch)
# ignore_noninstrumented_modules=0 here: with 1 (which libomp needs), clang 14's TSan also ignores the
# accesses inside interceptors such as memcpy, and a stats() copy without its lock went unreported (0 of 6
# runs; 4 of 4 with 0). No OpenMP here, and libfreenect's own threads are clean at 0.
set(tsan_grabber_env "TSAN_OPTIONS=ignore_noninstrumented_modules=0 halt_on_error=1 exitcode=66 history_size=7")
set_tests_properties(tsan.kinect_grabber PROPERTIES LABELS tsan TIMEOUT 300
                     ENVIRONMENT "${tsan_grabber_env};LD_LIBRARY_PATH=${DEMOSEG_FAKENECT_DIR}")
