# Progress of the long commands: shown on a terminal or when FINGERTRACK_PROGRESS=1 asks for it,
# never otherwise (ctest's pipes are not a terminal), and it only watches: the take is the same.
include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)

file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
# 10 minutes at 240 Hz: the simulation's longest stage lasts over the half second a pass is quiet.
set(SYNTH synth --layout live5 --seconds 600 --seed 71 --side right --occlusion 0.003 --ghosts 0.003)
run_rc(0 ${CMAKE_COMMAND} -E env FINGERTRACK_PROGRESS=1 ${BIN} ${SYNTH} -o ${DIR}/shown.c3d)
expect("synth: markers +[0-9]+ % \\([0-9]+ of 144000 frames, [0-9]+ frames/s, [0-9]+ s left\\)")
expect("wrote .*shown.c3d: 144000 frames at 240 Hz")
run_rc(0 ${BIN} ${SYNTH} -o ${DIR}/quiet.c3d)
expect_not("synth: ")
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${DIR}/shown.c3d ${DIR}/quiet.c3d RESULT_VARIABLE same)
if(NOT same EQUAL 0)
  message(FATAL_ERROR "synth wrote another take when it showed its progress")
endif()

# solve: each pass, quiet when FINGERTRACK_PROGRESS=0 even if asked by a terminal.
run_rc(0 ${CMAKE_COMMAND} -E env FINGERTRACK_PROGRESS=1 ${BIN} solve ${DIR}/quiet.c3d --side right -o ${DIR}/shown-solved.c3d)
expect("solve: (first|second) pass +[0-9]+ % \\([0-9]+ of 144000 frames, [0-9]+ frames/s")
expect("solved 144000 frames")
run_rc(0 ${CMAKE_COMMAND} -E env FINGERTRACK_PROGRESS=0 ${BIN} solve ${DIR}/quiet.c3d --side right -o ${DIR}/quiet-solved.c3d)
expect_not("solve: [a-z ]+ +[0-9]+ %")
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${DIR}/shown-solved.c3d ${DIR}/quiet-solved.c3d RESULT_VARIABLE same)
if(NOT same EQUAL 0)
  message(FATAL_ERROR "solve wrote another take when it showed its progress")
endif()
