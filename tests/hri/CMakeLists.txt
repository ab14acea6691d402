# Tests of demoseg::hri against the simulator's ground truth (issue 8, items 2-4, 7), the acknowledgement WAV,
# and the `designate` tool as a user runs it.
add_executable(demoseg_hri_tests
  test_spot.cpp
  test_dwell.cpp
  test_gesture.cpp
  test_tone.cpp
)
target_link_libraries(demoseg_hri_tests PRIVATE demoseg_test_main demoseg::hri demoseg::sim demoseg::core Catch2::Catch2)
demoseg_set_warnings(demoseg_hri_tests)
catch_discover_tests(demoseg_hri_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "hri: " PROPERTIES LABELS hri TIMEOUT 900)

set(_tool $<TARGET_FILE:demoseg_tool>)
set(_expect ${CMAKE_CURRENT_SOURCE_DIR}/expect_nonzero.cmake)
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/tool-scratch)
add_test(NAME "hri: tool: simulate writes a designation dataset"
         COMMAND ${_tool} simulate --scenario designation --frames 300 --seed 2 --out ${_scratch}/d2 --overwrite --quiet)
set_tests_properties("hri: tool: simulate writes a designation dataset" PROPERTIES LABELS "hri;tool"
                     PASS_REGULAR_EXPRESSION "simulate: ok" FIXTURES_SETUP hri_d2)
add_test(NAME "hri: tool: designate writes per-frame spots, way-points and primitives"
         COMMAND ${CMAKE_COMMAND} -DTOOL=${_tool} -DDATASET=${_scratch}/d2 -DJSON=${_scratch}/d2.json
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_designate.cmake)
set_tests_properties("hri: tool: designate writes per-frame spots, way-points and primitives" PROPERTIES
                     LABELS "hri;tool" FIXTURES_REQUIRED hri_d2 PASS_REGULAR_EXPRESSION "check_designate: ok")
function(hri_tool_failure name args rc err)
  add_test(NAME "hri: tool: ${name}"
           COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=${args}" -DEXPECT_RC=${rc} "-DEXPECT_ERR=${err}" -P ${_expect})
  set_tests_properties("hri: tool: ${name}" PROPERTIES LABELS "hri;tool")
endfunction()
hri_tool_failure("designate on a missing dataset names it" "designate;/nonexistent/ds;--json;${_scratch}/x.json" 1
                 "/nonexistent/ds")
hri_tool_failure("designate with a dwell time outside 2-3 s is an error" "designate;/nonexistent/ds;--json;${_scratch}/x.json;--dwell-time;5"
                 1 "time_s must be in 2..3 s")
add_test(NAME "hri: tool: designate to an unwritable JSON names the file"
         COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=designate;${_scratch}/d2;--json;/nonexistent/dir/out.json;--quiet"
                 -DEXPECT_RC=1 "-DEXPECT_ERR=/nonexistent/dir/out.json: cannot write" -P ${_expect})
set_tests_properties("hri: tool: designate to an unwritable JSON names the file" PROPERTIES LABELS "hri;tool"
                     FIXTURES_REQUIRED hri_d2)
