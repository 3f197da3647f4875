# Runs `PY SCRIPT FILE`; passes when it exits non-zero and its output matches EXPECT (a regex).
execute_process(COMMAND ${PY} ${SCRIPT} ${FILE} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "h5part_check accepted ${FILE}:\n${out}${err}")
endif()
if(NOT "${out}${err}" MATCHES "${EXPECT}")
  message(FATAL_ERROR "h5part_check rejected ${FILE} without the expected message '${EXPECT}':\n${out}${err}")
endif()
message(STATUS "rejected as expected: ${out}${err}")
