# demoseg::youbot (issue 10, item 2; docs/ros.md): the youBot driver's topics over ROS 1. brics_actuator's
# messages are generated here from their published definitions (msg/brics_actuator/*.msg) with Debian's
# gencpp (python3-gencpp, python3-genmsg), not downloaded and not hand-written.
set(_msg_dir ${CMAKE_CURRENT_SOURCE_DIR}/msg/brics_actuator)
set(_gen_root ${PROJECT_BINARY_DIR}/generated)
set(_gen ${_gen_root}/brics_actuator)
set(_headers "")
foreach(m Poison JointValue JointPositions)
  add_custom_command(OUTPUT ${_gen}/${m}.h
    COMMAND ${DEMOSEG_GENMSG_PYTHON} ${DEMOSEG_GENCPP} ${_msg_dir}/${m}.msg -p brics_actuator -o ${_gen}
            -e ${DEMOSEG_GENCPP_TEMPLATES} -I brics_actuator:${_msg_dir}
    DEPENDS ${_msg_dir}/Poison.msg ${_msg_dir}/JointValue.msg ${_msg_dir}/JointPositions.msg
    COMMENT "gencpp brics_actuator/${m}" VERBATIM)
  list(APPEND _headers ${_gen}/${m}.h)
endforeach()
add_custom_target(demoseg_brics_actuator_msgs DEPENDS ${_headers})

add_library(demoseg_youbot youbot_ros.cpp ros_robot.cpp)
add_library(demoseg::youbot ALIAS demoseg_youbot)
add_dependencies(demoseg_youbot demoseg_brics_actuator_msgs)
set_target_properties(demoseg_youbot PROPERTIES EXPORT_NAME youbot OUTPUT_NAME demoseg_youbot
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(demoseg_youbot SYSTEM PUBLIC $<BUILD_INTERFACE:${_gen_root}>)
target_link_libraries(demoseg_youbot PUBLIC demoseg::core demoseg::autonomy demoseg::ros demoseg_ros_deps
                      PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(demoseg_youbot PUBLIC cxx_std_17)
demoseg_set_warnings(demoseg_youbot)
install(TARGETS demoseg_youbot LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# demoseg_sim_youbot: the simulator as the youBot's driver and its Kinect, for `demoseg demolish --ros` without a
# robot (tests/ros, docs/ros.md).
add_executable(demoseg_sim_youbot sim_youbot_node.cpp)
target_link_libraries(demoseg_sim_youbot PRIVATE demoseg::youbot demoseg::autonomy nlohmann_json::nlohmann_json)
set_target_properties(demoseg_sim_youbot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
demoseg_set_warnings(demoseg_sim_youbot)
install(TARGETS demoseg_sim_youbot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
