# demoseg::kinect (issue 9): the Kinect v1 adapter on Debian's libfreenect 0.5.3. Its own library, so that
# nothing in demoseg::core can include libfreenect; its public headers include neither libfreenect nor PCL's
# point types. libfreenect-dev has only the pkg-config file `libfreenect` (libfreenect_sync, which is not in it,
# is not used: docs/kinect.md says why).
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(FREENECT REQUIRED libfreenect)
# Debian's fakenect: a libfreenect.so replacement that replays recordings (the tests use it).
find_path(DEMOSEG_FAKENECT_DIR NAMES libfreenect.so.0.5 libfreenect.so
          PATHS ${FREENECT_LIBRARY_DIRS}/fakenect /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/fakenect NO_DEFAULT_PATH)

add_library(demoseg_kinect
  calibration.cpp
  fakenect.cpp
  fakenect_read.cpp
  grabber.cpp
  registration.cpp
)
add_library(demoseg::kinect ALIAS demoseg_kinect)
set_target_properties(demoseg_kinect PROPERTIES EXPORT_NAME kinect OUTPUT_NAME demoseg_kinect
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_link_libraries(demoseg_kinect PUBLIC demoseg::core PRIVATE ${FREENECT_LINK_LIBRARIES} Threads::Threads
                      ${CMAKE_DL_LIBS})  # dlsym: freenect_copy_registration at run time (fakenect lacks it)
target_include_directories(demoseg_kinect SYSTEM PRIVATE ${FREENECT_INCLUDE_DIRS})
target_compile_features(demoseg_kinect PUBLIC cxx_std_17)
demoseg_set_warnings(demoseg_kinect)
install(TARGETS demoseg_kinect EXPORT demosegTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
