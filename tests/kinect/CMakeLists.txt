# demoseg::kinect (issue 9): the model without a device, and replays of data/mockup30 through Debian's real
# libfreenect API with fakenect (LD_LIBRARY_PATH on its folder, FAKENECT_PATH on the recording, as the
# `fakenect` wrapper script of libfreenect-bin does).
set(_tool $<TARGET_FILE:demoseg_tool>)
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/kinect-scratch)
set(_rec ${_scratch}/mockup30-fakenect)
set(_defs DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
          DEMOSEG_KINECT_SCRATCH="${_scratch}" DEMOSEG_KINECT_RECORDING="${_rec}")

add_executable(demoseg_kinect_tests test_kinect_model.cpp test_kinect_registration.cpp test_kinect_compare.cpp
                                    test_fakenect_read.cpp)
target_link_libraries(demoseg_kinect_tests PRIVATE demoseg_test_main demoseg::kinect demoseg::core Catch2::Catch2
                      nlohmann_json::nlohmann_json)
target_include_directories(demoseg_kinect_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(demoseg_kinect_tests PRIVATE ${_defs})
demoseg_set_warnings(demoseg_kinect_tests)
catch_discover_tests(demoseg_kinect_tests EXTRA_ARGS --warn NoTests TEST_SPEC "[model],[fakenect-format]" TEST_PREFIX "kinect: "
                     PROPERTIES LABELS kinect)

if(NOT DEMOSEG_FAKENECT_DIR)
  message(WARNING "demoseg: fakenect not found (libfreenect0.5's <libdir>/fakenect); the Kinect replay tests are off")
  return()
endif()
set(_fakenect_env "FAKENECT_PATH=${_rec}" "LD_LIBRARY_PATH=${DEMOSEG_FAKENECT_DIR}")

add_test(NAME "kinect: tool: export-fakenect writes data/mockup30 as a fakenect recording"
         COMMAND ${_tool} export-fakenect ${PROJECT_SOURCE_DIR}/data/mockup30 --out ${_rec} --overwrite)
set_tests_properties("kinect: tool: export-fakenect writes data/mockup30 as a fakenect recording" PROPERTIES
                     LABELS "kinect;tool" FIXTURES_SETUP kinect_rec PASS_REGULAR_EXPRESSION "30 frames of .* 0 depth readings outside")

add_executable(demoseg_fakenect_tests test_fakenect_replay.cpp)
target_link_libraries(demoseg_fakenect_tests PRIVATE demoseg_test_main demoseg::kinect demoseg::core Catch2::Catch2)
target_include_directories(demoseg_fakenect_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(demoseg_fakenect_tests PRIVATE ${_defs})
demoseg_set_warnings(demoseg_fakenect_tests)
# Each test case runs in its own process (fakenect replays its recording once per process). Property values
# must not be lists here (catch_discover_tests splits them): the tests set FAKENECT_PATH themselves.
catch_discover_tests(demoseg_fakenect_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "kinect: "
                     PROPERTIES LABELS kinect ENVIRONMENT "LD_LIBRARY_PATH=${DEMOSEG_FAKENECT_DIR}"
                                FIXTURES_REQUIRED kinect_rec TIMEOUT 120)

# The grabber's dlsym route to freenect_copy_registration: this program exports stand-ins (in its dynamic symbol
# table, where dlsym(RTLD_DEFAULT) finds them before any library), fakenect the device. GNU ld exports them even
# without ENABLE_EXPORTS, because libfreenect.so in the link defines the same names; ENABLE_EXPORTS (-rdynamic)
# says so and does not depend on it. (Checked: with the grabber looking up a misspelt name both cases fail.)
pkg_check_modules(FREENECT_TEST REQUIRED libfreenect)
add_executable(demoseg_kinect_dlsym_tests test_kinect_dlsym.cpp)
set_target_properties(demoseg_kinect_dlsym_tests PROPERTIES ENABLE_EXPORTS ON)
target_link_libraries(demoseg_kinect_dlsym_tests PRIVATE demoseg_test_main demoseg::kinect demoseg::core Catch2::Catch2)
target_include_directories(demoseg_kinect_dlsym_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_include_directories(demoseg_kinect_dlsym_tests SYSTEM PRIVATE ${FREENECT_TEST_INCLUDE_DIRS})
target_compile_definitions(demoseg_kinect_dlsym_tests PRIVATE ${_defs})
demoseg_set_warnings(demoseg_kinect_dlsym_tests)
catch_discover_tests(demoseg_kinect_dlsym_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "kinect: "
                     PROPERTIES LABELS kinect ENVIRONMENT "LD_LIBRARY_PATH=${DEMOSEG_FAKENECT_DIR}"
                                FIXTURES_REQUIRED kinect_rec TIMEOUT 120)

# The tool says once which registration it uses, and a caller's --camera replaces it.
add_test(NAME "kinect: tool: segment --kinect under fakenect says once that it uses the default registration"
         COMMAND ${CMAKE_COMMAND} -DTOOL=${_tool} -DREC=${_rec} -DFAKENECT_DIR=${DEMOSEG_FAKENECT_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_registration_message.cmake)
set_tests_properties("kinect: tool: segment --kinect under fakenect says once that it uses the default registration"
                     PROPERTIES LABELS "kinect;tool;fakenect" FIXTURES_REQUIRED kinect_rec TIMEOUT 300)

# The tool under fakenect, and on the dataset, for the comparison in test_kinect_compare.cpp.
add_test(NAME "kinect: tool: segment on data/mockup30 (reference for --kinect)"
         COMMAND ${_tool} segment ${PROJECT_SOURCE_DIR}/data/mockup30 --variant odom-refined --json ${_scratch}/ref.json
                 --labels-out ${_scratch}/ref_labels)
set_tests_properties("kinect: tool: segment on data/mockup30 (reference for --kinect)" PROPERTIES
                     LABELS "kinect;tool" FIXTURES_SETUP kinect_outputs TIMEOUT 600 PASS_REGULAR_EXPRESSION "30 frames")
add_test(NAME "kinect: tool: segment --kinect segments the fakenect replay of data/mockup30"
         COMMAND ${CMAKE_COMMAND} -E env ${_fakenect_env}
                 ${_tool} segment --kinect --variant odom-refined --frames 30 --queue 64 --camera ${_rec}/camera.json
                 --odometry ${_rec}/odometry.txt --json ${_scratch}/live.json --labels-out ${_scratch}/live_labels)
set_tests_properties("kinect: tool: segment --kinect segments the fakenect replay of data/mockup30" PROPERTIES
                     LABELS "kinect;tool;fakenect" FIXTURES_REQUIRED kinect_rec FIXTURES_SETUP kinect_outputs TIMEOUT 600
                     PASS_REGULAR_EXPRESSION "30 frames from the Kinect, 0 dropped")
add_test(NAME "kinect: tool: record --kinect records the fakenect replay as a dataset"
         COMMAND ${CMAKE_COMMAND} -E env ${_fakenect_env}
                 ${_tool} record --kinect --frames 30 --queue 64 --camera ${_rec}/camera.json --odometry ${_rec}/odometry.txt
                 --out ${_scratch}/recorded --overwrite)
set_tests_properties("kinect: tool: record --kinect records the fakenect replay as a dataset" PROPERTIES
                     LABELS "kinect;tool;fakenect" FIXTURES_REQUIRED kinect_rec FIXTURES_SETUP kinect_outputs TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "record: 30 frames written")
catch_discover_tests(demoseg_kinect_tests EXTRA_ARGS --warn NoTests TEST_SPEC "[compare]" TEST_PREFIX "kinect: "
                     PROPERTIES LABELS kinect FIXTURES_REQUIRED kinect_outputs)

add_test(NAME "kinect: tool: the end of a fakenect replay is reported as a stall, exit 6, valid JSON"
         COMMAND ${CMAKE_COMMAND} -DTOOL=${_tool} -DREC=${_rec} -DOUT=${_scratch}/stall.json
                 -DFAKENECT_DIR=${DEMOSEG_FAKENECT_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_stall.cmake)
set_tests_properties("kinect: tool: the end of a fakenect replay is reported as a stall, exit 6, valid JSON" PROPERTIES
                     LABELS "kinect;tool;fakenect" FIXTURES_REQUIRED kinect_rec TIMEOUT 300)

# The real libfreenect with no Kinect attached (a CI machine): a clear message and a non-zero exit.
foreach(cmd "segment;--kinect" "record;--kinect;--frames;1;--out;none")
  string(REPLACE ";" " " _name "${cmd}")
  string(REPLACE ";none" ";${_scratch}/none" cmd "${cmd}")
  add_test(NAME "kinect: tool: ${_name} without a Kinect says so and exits 6"
           COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=${cmd}" -DEXPECT_RC=6 "-DEXPECT_ERR=no Kinect found"
                   -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
  set_tests_properties("kinect: tool: ${_name} without a Kinect says so and exits 6" PROPERTIES LABELS "kinect;tool")
endforeach()
