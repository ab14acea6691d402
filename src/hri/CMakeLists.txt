# demoseg::hri, laser designation (issue 8; paper Sect. 5; docs/hri.md): spot detection and tracking, dwell
# way-points, the acoustic acknowledgement, the gesture grammar. Its own library: its headers use Eigen and
# demoseg's core value types only (no PCL); libsndfile (pkg-config `sndfile`, Debian libsndfile1-dev) is
# private to it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
add_library(demoseg_hri
  spot_detector.cpp
  spot_point.cpp
  tracker.cpp
  dwell.cpp
  wall.cpp
  gesture.cpp
  tone.cpp
  designator.cpp
  designation_json.cpp
)
add_library(demoseg::hri ALIAS demoseg_hri)
set_target_properties(demoseg_hri PROPERTIES EXPORT_NAME hri OUTPUT_NAME demoseg_hri
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_link_libraries(demoseg_hri PUBLIC demoseg::core PRIVATE PkgConfig::SNDFILE nlohmann_json::nlohmann_json)
target_compile_features(demoseg_hri PUBLIC cxx_std_17)
demoseg_set_warnings(demoseg_hri)
install(TARGETS demoseg_hri EXPORT demosegTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
