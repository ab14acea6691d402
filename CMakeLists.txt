cmake_minimum_required(VERSION 3.16...3.25)
project(demoseg VERSION 0.1.0 DESCRIPTION "Perception for autonomous indoor-demolition robots" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build demoseg as shared libraries" ON)
option(DEMOSEG_BUILD_TOOLS "Build the demoseg command-line tool" ON)
option(DEMOSEG_BUILD_TESTS "Build the Catch2 test suite" ON)
option(DEMOSEG_BUILD_EXAMPLES "Build the example programs" ON)
option(DEMOSEG_BUILD_BENCHMARKS "Build the benchmark executables" ON)
option(DEMOSEG_WITH_KINECT "Build the optional demoseg::kinect adapter (libfreenect)" OFF)
option(DEMOSEG_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(DemosegWarnings)

# libFuzzer targets for the readers (tests/fuzz, docs/fuzzing.md). Effective with clang only: such a build
# tree (build/fuzz, scripts/fuzz.sh) holds nothing but the fuzzers and the reader sources they compile, so
# the PCL-heavy library is not built a second time. With any other compiler the option is ignored.
option(DEMOSEG_BUILD_FUZZERS "Build only the libFuzzer targets of the readers (clang; tests/fuzz)" OFF)
if(DEMOSEG_BUILD_FUZZERS)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    configure_file(cmake/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/demoseg/version.hpp" @ONLY)
    enable_testing()
    add_subdirectory(tests/fuzz)
    find_package(Eigen3 REQUIRED NO_MODULE)
    add_subdirectory(tests/tsan)
    return()
  endif()
  message(WARNING "demoseg: DEMOSEG_BUILD_FUZZERS needs clang (CC=clang CXX=clang++); ignored for "
                  "${CMAKE_CXX_COMPILER_ID}")
endif()

include(DemosegDependencies)

# ROS 1 (issue 10, docs/ros.md): on by default where Debian's ROS packages are found; the library core never
# includes ROS, only the targets below do.
include(DemosegRos)
set(_demoseg_ros_targets "demoseg::ros, demoseg_node, 'demoseg export-rosbag' and the ros tests")
option(DEMOSEG_WITH_ROS "Build the optional ROS 1 targets (${_demoseg_ros_targets})" ${DEMOSEG_ROS_FOUND})
if(DEMOSEG_WITH_ROS AND NOT DEMOSEG_ROS_FOUND)
  message(FATAL_ERROR "demoseg: DEMOSEG_WITH_ROS=ON but ROS 1 was not found (missing: ${DEMOSEG_ROS_MISSING}); "
                      "install it with scripts/install-deps.sh or configure with -DDEMOSEG_WITH_ROS=OFF")
elseif(NOT DEMOSEG_WITH_ROS)
  if(DEMOSEG_ROS_MISSING)
    set(_why "not found: ${DEMOSEG_ROS_MISSING}")
  else()
    set(_why "-DDEMOSEG_WITH_ROS=OFF")
  endif()
  message(STATUS "demoseg: ROS 1 off (${_why}); skipping ${_demoseg_ros_targets} and demoseg::youbot")
endif()
set(_demoseg_youbot_default OFF)
if(DEMOSEG_WITH_ROS AND DEMOSEG_GENMSG_PYTHON AND DEMOSEG_GENCPP AND DEMOSEG_GENCPP_TEMPLATES)
  set(_demoseg_youbot_default ON)
endif()
option(DEMOSEG_WITH_YOUBOT "Build demoseg::youbot, the youBot driver's ROS 1 topics (needs DEMOSEG_WITH_ROS)"
       ${_demoseg_youbot_default})
if(DEMOSEG_WITH_YOUBOT AND NOT DEMOSEG_WITH_ROS)
  message(FATAL_ERROR "demoseg: DEMOSEG_WITH_YOUBOT needs DEMOSEG_WITH_ROS (the youBot driver speaks ROS 1)")
endif()
if(DEMOSEG_WITH_YOUBOT AND (NOT DEMOSEG_GENMSG_PYTHON OR NOT DEMOSEG_GENCPP OR NOT DEMOSEG_GENCPP_TEMPLATES))
  message(FATAL_ERROR "demoseg: DEMOSEG_WITH_YOUBOT needs Debian's gencpp (python3-gencpp, python3-genmsg) to "
                      "generate brics_actuator's messages; install them or configure with -DDEMOSEG_WITH_YOUBOT=OFF")
endif()

# Relocatable install: the tool finds libdemoseg_* next to it in ../lib.
file(RELATIVE_PATH _rel "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}")
set(CMAKE_INSTALL_RPATH "$ORIGIN/${_rel}")

if(DEMOSEG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen stops trusting glibc's 16-byte malloc alignment under ASan and switches to its "handmade" aligned
  # allocator, while Debian's PCL binaries were built with plain malloc: clouds allocated inside libpcl and
  # freed in our code (or the reverse) then mismatch (found by ASan in PCL's NARF code). Keep the ABI of the
  # libraries we link.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

configure_file(cmake/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/demoseg/version.hpp" @ONLY)

add_subdirectory(src)


if(DEMOSEG_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(DEMOSEG_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(DEMOSEG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# ---- install + package config -------------------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(DIRECTORY include/demoseg DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/demoseg/version.hpp"
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/demoseg)
set(DEMOSEG_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/demoseg)
install(EXPORT demosegTargets NAMESPACE demoseg:: DESTINATION ${DEMOSEG_CMAKE_DIR})
configure_package_config_file(cmake/demosegConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/demosegConfig.cmake"
                              INSTALL_DESTINATION ${DEMOSEG_CMAKE_DIR})
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/demosegConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/demosegConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/demosegConfigVersion.cmake"
              cmake/DemosegPclDeps.cmake
        DESTINATION ${DEMOSEG_CMAKE_DIR})
