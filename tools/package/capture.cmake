# SPDX-License-Identifier: Apache-2.0
# cmake -DCOMMAND="prog;args" -DOUT=file -P capture.cmake: runs COMMAND with
# its standard output in OUT (a build step without shell redirection).
execute_process(COMMAND ${COMMAND} OUTPUT_FILE ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(REMOVE ${OUT})
  message(FATAL_ERROR "${COMMAND}: exit status ${rc}")
endif()
