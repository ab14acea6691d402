add_executable(demoseg_tool
  demoseg/main.cpp
  demoseg/cmd_info.cpp
  demoseg/cmd_segment.cpp
  demoseg/cmd_bench.cpp
  demoseg/cmd_simulate.cpp
  demoseg/cmd_diff.cpp
  demoseg/cmd_progress.cpp
)
set_target_properties(demoseg_tool PROPERTIES OUTPUT_NAME demoseg RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(demoseg_tool PRIVATE demoseg::core CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(demoseg_tool PRIVATE demoseg::sim)
# `demoseg bench --planning` (issue 7): the arm-planning benchmark.
target_sources(demoseg_tool PRIVATE demoseg/cmd_bench_planning.cpp)
target_link_libraries(demoseg_tool PRIVATE demoseg::planning)
# `demoseg designate` (issue 8): laser designation.
target_sources(demoseg_tool PRIVATE demoseg/cmd_designate.cpp)
target_link_libraries(demoseg_tool PRIVATE demoseg::hri)
# `demoseg demolish` (issue 7): the closed loop.
target_sources(demoseg_tool PRIVATE demoseg/cmd_demolish.cpp)
target_link_libraries(demoseg_tool PRIVATE demoseg::autonomy)
if(TARGET demoseg::kinect)
  target_sources(demoseg_tool PRIVATE demoseg/cmd_kinect.cpp)
  target_link_libraries(demoseg_tool PRIVATE demoseg::kinect)
else()
  target_sources(demoseg_tool PRIVATE demoseg/cmd_kinect_off.cpp)
endif()
# `demoseg demolish --ros` (issue 10): the closed loop over the youBot driver's topics.
if(TARGET demoseg::youbot)
  target_sources(demoseg_tool PRIVATE demoseg/cmd_demolish_ros.cpp)
  target_link_libraries(demoseg_tool PRIVATE demoseg::youbot)
  target_compile_definitions(demoseg_tool PRIVATE DEMOSEG_HAVE_YOUBOT_ROS)
endif()
# `demoseg export-rosbag` (issue 10): the ROS 1 bag exporter of demoseg::ros.
if(TARGET demoseg::ros)
  target_sources(demoseg_tool PRIVATE demoseg/cmd_rosbag.cpp)
  target_link_libraries(demoseg_tool PRIVATE demoseg::ros)
else()
  target_sources(demoseg_tool PRIVATE demoseg/cmd_rosbag_off.cpp)
endif()
# `demoseg serve` (issue 8, docs/serve.md): cpp-httplib from Debian (header plus its shared library, whose
# pkg-config flags must match the header's build: OpenSSL, zlib, brotli on). The page's files come from web/,
# three.js from web/node_modules (npm ci, scripts/install-deps.sh), found at run time.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET GLOBAL cpp-httplib)
endif()
# tests/serve reads it
set(DEMOSEG_HAVE_SERVE ${HTTPLIB_FOUND} CACHE INTERNAL "demoseg serve is built")
if(HTTPLIB_FOUND)
  target_sources(demoseg_tool PRIVATE demoseg/cmd_serve.cpp)
  find_package(Threads REQUIRED)
  target_link_libraries(demoseg_tool PRIVATE PkgConfig::HTTPLIB Threads::Threads)
  target_compile_definitions(demoseg_tool PRIVATE DEMOSEG_SOURCE_WEB_DIR="${PROJECT_SOURCE_DIR}/web")
  install(FILES ${PROJECT_SOURCE_DIR}/web/index.html ${PROJECT_SOURCE_DIR}/web/app.js ${PROJECT_SOURCE_DIR}/web/style.css
          DESTINATION ${CMAKE_INSTALL_DATADIR}/demoseg/web)
  set(_three ${PROJECT_SOURCE_DIR}/web/node_modules/three)
  if(EXISTS ${_three}/build/three.module.js)
    install(FILES ${_three}/build/three.module.js ${_three}/build/three.core.js ${_three}/LICENSE
            DESTINATION ${CMAKE_INSTALL_DATADIR}/demoseg/web/node_modules/three/build)
    install(FILES ${_three}/examples/jsm/controls/OrbitControls.js
            DESTINATION ${CMAKE_INSTALL_DATADIR}/demoseg/web/node_modules/three/examples/jsm/controls)
    install(FILES ${_three}/examples/jsm/loaders/PCDLoader.js
            DESTINATION ${CMAKE_INSTALL_DATADIR}/demoseg/web/node_modules/three/examples/jsm/loaders)
  else()
    message(STATUS "demoseg: web/node_modules/three is missing (npm ci in web/): `demoseg serve` will not find three.js "
                   "until it is there")
  endif()
else()
  target_sources(demoseg_tool PRIVATE demoseg/cmd_serve_off.cpp)
  message(STATUS "demoseg: skipping `demoseg serve` (no cpp-httplib: install libcpp-httplib-dev)")
endif()
demoseg_set_warnings(demoseg_tool)
install(TARGETS demoseg_tool EXPORT demosegTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
