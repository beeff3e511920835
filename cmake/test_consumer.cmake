# Installs cutflow from BUILD into a fresh prefix under WORK, then configures, builds and runs the
# consumer project SOURCE against it on MESH. Fails at the first step that fails.
file(REMOVE_RECURSE "${WORK}")
function(step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message("${out}")
endfunction()
step(${CMAKE_COMMAND} --install "${BUILD}" --prefix "${WORK}/prefix")
step(${CMAKE_COMMAND} -S "${SOURCE}" -B "${WORK}/build" -DCMAKE_BUILD_TYPE=Release
     -DCMAKE_PREFIX_PATH=${WORK}/prefix)
step(${CMAKE_COMMAND} --build "${WORK}/build")
step("${WORK}/build/consumer" "${MESH}" "${WORK}/out")
if(NOT EXISTS "${WORK}/out/report.json" OR NOT EXISTS "${WORK}/out/pattern.svg")
  message(FATAL_ERROR "the consumer wrote no report.json or pattern.svg")
endif()
