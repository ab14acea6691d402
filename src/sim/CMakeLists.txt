# demoseg::sim, the mock-up simulator (issue 3): its own library, so that nothing in demoseg::core can include
# it. Its headers need Eigen only (depth images are ray cast with Eigen); it writes datasets through
# demoseg::core's io.
add_library(demoseg_sim
  geometry.cpp
  kinect.cpp
  robot.cpp
  mockup.cpp
  excavation.cpp
  designation.cpp
  scenario.cpp
  simulate.cpp
  preview.cpp
  faults.cpp
)
add_library(demoseg::sim ALIAS demoseg_sim)
set_target_properties(demoseg_sim PROPERTIES EXPORT_NAME sim OUTPUT_NAME demoseg_sim
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_link_libraries(demoseg_sim PUBLIC demoseg::core PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(demoseg_sim PUBLIC cxx_std_17)
demoseg_set_warnings(demoseg_sim)
install(TARGETS demoseg_sim EXPORT demosegTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
