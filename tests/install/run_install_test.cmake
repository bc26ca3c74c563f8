# The install as a user gets it: cmake --install the build into a fresh prefix, then from the
# prefix alone (no source tree, no FSRL_PLUGIN_PATH): build the installed examples as a project
# of their own (find_package(fsrl)), run them on the installed model and on a model of another
# kernel, let the robot loop swap in a model dropped into its folder, train a tiny run from an
# installed scenario by name, ask every command its version, read the man pages, and decide
# from the installed Python module.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGV} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed: ${ARGV}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
function(expect pattern)
  if(NOT last_output MATCHES "${pattern}")
    message(FATAL_ERROR "expected '${pattern}' in:\n${last_output}")
  endif()
  message(STATUS "${last_output}")
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
set(ENV{FSRL_PLUGIN_PATH} "")
set(ENV{FSRL_SCRIPTS} "")
unset(ENV{FSRL_SCRIPTS})
set(share ${prefix}/share/fsrl)
set(installed ${share}/models/inwalk_kick.h5 ${share}/examples/CMakeLists.txt)
if(NOT RUNTIME_ONLY)
  list(APPEND installed ${share}/scenarios/inwalk_kick_sharp.lua ${share}/scenarios/dribble_common.lua)
endif()
foreach(file ${installed})
  if(NOT EXISTS ${file})
    message(FATAL_ERROR "not installed: ${file}")
  endif()
endforeach()

# The examples, built from the prefix on their own.
set(toolchain)
if(TOOLCHAIN)
  set(toolchain -DCMAKE_TOOLCHAIN_FILE=${TOOLCHAIN})
endif()
run(${CMAKE_COMMAND} -S ${share}/examples -B ${WORK_DIR}/examples -DCMAKE_PREFIX_PATH=${prefix} ${toolchain})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/examples)
set(examples ${WORK_DIR}/examples)
run(${examples}/fsrl_example_cpp ${share}/models/inwalk_kick.h5)
expect("kernel triangular\nvx: vx=[-0-9.e]+ mm/s\nvy: vy=[-0-9.e]+ mm/s\nvtheta: vtheta=[-0-9.e]+ deg/s")
run(${prefix}/bin/fsrl-runtime make-model -o ${WORK_DIR}/epanechnikov.h5 --kernel epanechnikov)
run(${examples}/fsrl_example_cpp ${WORK_DIR}/epanechnikov.h5)
expect("kernel epanechnikov\n")
run(${examples}/fsrl_example_c ${share}/models/inwalk_kick.h5)
expect("agent 0: action [0-9]+, first output [-0-9.e]+\nagent 1: .*agent 2: ")
# The robot loops: 100 Hz for 5 s; a model dropped into the watched folder after 1 s is served
# from then on (version 2), every tick decided.
file(WRITE ${WORK_DIR}/drop_then_run.sh [=[
# drop_then_run.sh LOOP MODEL DIR NEXT: runs LOOP on MODEL for 10 s, NEXT moved into DIR after
# 1 s (the check of a dropped file runs in a child: under qemu on 2 busy cores it once took more
# than the 4 s a 5 s run left it)
(sleep 1; cp "$4" "$3/.next.h5" && mv "$3/.next.h5" "$3/next.h5") &
"$1" "$2" "$3" 10
rc=$?
wait
exit $rc
]=])
foreach(loop fsrl_robot_loop_cpp fsrl_robot_loop_c)
  file(REMOVE_RECURSE ${WORK_DIR}/drop-${loop})
  file(MAKE_DIRECTORY ${WORK_DIR}/drop-${loop})
  run(sh ${WORK_DIR}/drop_then_run.sh ${examples}/${loop} ${share}/models/inwalk_kick.h5 ${WORK_DIR}/drop-${loop}
      ${WORK_DIR}/epanechnikov.h5)
  expect("tick 0: deciding with model version 1 .*tick [0-9]+: deciding with model version 2 .*1000 decisions in 1000 ticks; last version 2")
endforeach()

# The commands: their versions, a tiny run from an installed scenario named without a path (a
# runtime-only build, for a robot, has the runtime's command alone).
set(commands fsrl-runtime)
if(NOT RUNTIME_ONLY)
  list(APPEND commands fsrl-train fsrl-sim)
endif()
foreach(command ${commands})
  run(${prefix}/bin/${command} --version)
  expect("^${command} [0-9]+\\.[0-9]+\\.[0-9]+\n$")
endforeach()
if(NOT RUNTIME_ONLY)
  run(${prefix}/bin/fsrl-train train inwalk_kick_sharp -o ${WORK_DIR}/run --trials 1 --episodes 3 --validate 0
      -q --no-plot)
  expect("wrote .*/run/model.h5")
  run(${prefix}/bin/fsrl-runtime check ${WORK_DIR}/run/model.h5)
  run(${prefix}/bin/fsrl-sim episode --robot 2.6,0.3,200 --svg ${WORK_DIR}/episode.svg)
  expect("ball")
endif()
if(MAN_PAGES)
  foreach(command fsrl-runtime fsrl-train fsrl-sim)
    set(page ${prefix}/share/man/man1/${command}.1)
    if(NOT EXISTS ${page})
      message(FATAL_ERROR "no man page: ${page}")
    endif()
    file(READ ${page} text)
    if(NOT text MATCHES "\\.SH NAME\n${command} \\\\- " OR NOT text MATCHES "\\\\-\\\\-version")
      message(FATAL_ERROR "man page ${page} lacks its name or options:\n${text}")
    endif()
  endforeach()
  file(READ ${prefix}/share/man/man1/fsrl-train.1 text)
  if(NOT text MATCHES "checkpoint\\\\-every")  # a subcommand's option: the whole --help-all
    message(FATAL_ERROR "fsrl-train.1 lacks the train subcommand's options")
  endif()
endif()

# The Python module from the prefix: its runtime and plugins found from where it lies.
if(PYTHON AND PYTHON_SITE)
  set(ENV{PYTHONPATH} "${prefix}/${PYTHON_SITE}")
  file(WRITE ${WORK_DIR}/decide.py "import sys\nimport fsrl\np = fsrl.Policy.load(sys.argv[1])\n"
       "print('python', fsrl.__version__, 'decided', p.decide([0.0] * p.state_dims)[0], 'from', fsrl.__file__)\n")
  run(${PYTHON} ${WORK_DIR}/decide.py ${share}/models/inwalk_kick.h5)
  expect("python [0-9.]+ decided .* from ${prefix}/")
endif()
