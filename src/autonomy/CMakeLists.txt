# demoseg::autonomy (issue 7): the closed-loop demolition over a RobotInterface, and the simulator as one
# such robot; the designation episode before it (issue 8) through demoseg::hri. Its own library: it links
# the planner (OMPL) and the simulator, which perception-only
# consumers of demoseg::core do not want on their link line.
add_library(demoseg_autonomy
  demolition.cpp
  sim_robot.cpp
  report.cpp
  designation.cpp
  landmarks.cpp
)
add_library(demoseg::autonomy ALIAS demoseg_autonomy)
set_target_properties(demoseg_autonomy PROPERTIES EXPORT_NAME autonomy OUTPUT_NAME demoseg_autonomy
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_link_libraries(demoseg_autonomy PUBLIC demoseg::core demoseg::sim demoseg::hri PRIVATE demoseg::planning nlohmann_json::nlohmann_json)
target_compile_features(demoseg_autonomy PUBLIC cxx_std_17)
demoseg_set_warnings(demoseg_autonomy)
install(TARGETS demoseg_autonomy EXPORT demosegTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
