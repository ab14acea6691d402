# Runs CMD with ARGS and checks it fails (any non-zero exit: the tool's status per error kind is its own
# contract, docs/tool.md) with a stderr containing EXPECT_ERR.
execute_process(COMMAND ${CMD} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "expected a failure, got exit 0\nstdout: ${out}\nstderr: ${err}")
endif()
string(FIND "${err}" "${EXPECT_ERR}" pos)
if(pos EQUAL -1)
  message(FATAL_ERROR "stderr does not contain '${EXPECT_ERR}':\n${err}")
endif()
message(STATUS "ok: exit ${rc}, stderr: ${err}")
