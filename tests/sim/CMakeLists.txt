# Tests of demoseg::sim against physics and the paper's set-up (issue 3, item 9), plus the tool's errors.
add_executable(demoseg_sim_tests
  test_kinect_physics.cpp
  test_geometry.cpp
  test_robot.cpp
  test_mockup.cpp
  test_excavation.cpp
  test_determinism.cpp
)
target_link_libraries(demoseg_sim_tests PRIVATE demoseg_test_main demoseg::sim demoseg::core Catch2::Catch2
                      nlohmann_json::nlohmann_json)
target_include_directories(demoseg_sim_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(demoseg_sim_tests PRIVATE
  DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
demoseg_set_warnings(demoseg_sim_tests)
catch_discover_tests(demoseg_sim_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "sim: " PROPERTIES LABELS sim TIMEOUT 600)

# The tool, as a user runs it: bad parameters are clear errors with the exit codes of docs/tool.md.
set(_tool $<TARGET_FILE:demoseg_tool>)
set(_expect ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/tool-scratch)
function(sim_tool_failure name args rc err)
  add_test(NAME "sim: tool: ${name}"
           COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=${args}" -DEXPECT_RC=${rc} "-DEXPECT_ERR=${err}" -P ${_expect})
  set_tests_properties("sim: tool: ${name}" PROPERTIES LABELS "sim;tool")
endfunction()
sim_tool_failure("an unknown scenario is an error naming the known ones"
                 "simulate;--scenario;castle;--out;${_scratch}/x" 2 "unknown scenario 'castle' (known: mockup, excavation, volume-pair, designation)")
sim_tool_failure("zero frames is an error" "simulate;--frames;0;--out;${_scratch}/x" 2 "frames must be > 0, got 0")
sim_tool_failure("negative frames is an error" "simulate;--frames;-3;--out;${_scratch}/x" 2 "frames must be > 0, got -3")
sim_tool_failure("volume-pair needs exactly two frames" "simulate;--scenario;volume-pair;--frames;5;--out;${_scratch}/x" 2
                 "frames must be 2, got 5")
# A folder inside a regular file can never be created, even by root.
sim_tool_failure("an output folder that cannot be created is an error naming it"
                 "simulate;--frames;1;--out;${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt/out" 7
                 "CMakeLists.txt/out: cannot create dataset folder")
sim_tool_failure("a missing --out is a usage error" "simulate;--frames;1" 2 "--out is required")
add_test(NAME "sim: tool: simulate writes a one-frame dataset that info reads back"
         COMMAND ${CMAKE_COMMAND} -E env ${_tool} simulate --frames 1 --out ${_scratch}/one --overwrite --quiet)
set_tests_properties("sim: tool: simulate writes a one-frame dataset that info reads back" PROPERTIES LABELS "sim;tool"
                     PASS_REGULAR_EXPRESSION "simulate: ok" FIXTURES_SETUP sim_one)
add_test(NAME "sim: tool: info reads the simulated dataset" COMMAND ${_tool} info ${_scratch}/one)
set_tests_properties("sim: tool: info reads the simulated dataset" PROPERTIES LABELS "sim;tool"
                     FIXTURES_REQUIRED sim_one PASS_REGULAR_EXPRESSION "scene.json yes")
sim_tool_failure("an existing dataset is not overwritten without --overwrite" "simulate;--frames;1;--out;${_scratch}/one" 3
                 "already holds a dataset (pass --overwrite to replace it)")
set_tests_properties("sim: tool: an existing dataset is not overwritten without --overwrite" PROPERTIES FIXTURES_REQUIRED sim_one)
