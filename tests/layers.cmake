# Fails if a file includes a header of a layer it must not see (docs/trainer.md, "Layers").
# Each folder below is one layer; a quoted include is either a header of the runtime's public API
# ("fsrl/X.h", runtime/include), a header of a layer the folder may see ("fsrl/<layer>/X.h"), or a
# private header of the same folder's library (no "fsrl/" and no "..", found beside the file or in
# the library's own src/). Anything else fails, with the file, its line and the rule.
# Usage: cmake -DROOT=<source tree> -P layers.cmake        (the tree)
#        cmake -DSELF_TEST=<scratch folder> -P layers.cmake (the check finds planted violations)

# folder | layers it may include (besides the runtime's public headers) | runtime headers allowed
# ("*" all of runtime/include/fsrl; else a list) | other folders whose private headers it may use
cmake_minimum_required(VERSION 3.25)  # (empty list fields kept, IN_LIST)
set(FSRL_LAYER_RULES
  "runtime/include||*"
  "runtime/src|h5|*"
  "runtime/validator||*"
  "runtime/h5|h5|error.h export.h model.h"
  "runtime/model_tools|model_tools|*"
  "runtime/cli|model_tools|*"
  "runtime/bench|model_tools|*"
  "runtime/examples||fsrl.h policy.h deployer.h error.h"
  "plugins||basis_abi.h basis_plugin_define.h"
  "sim|sim|error.h text.h"
  "trainer/learning|learning|*"
  "trainer/environments|learning environments sim|*"
  "trainer/scenario|learning scenario|*"
  "trainer/run|learning scenario run h5|*"
  "trainer/cli|learning scenario run|*|trainer/mpi"
  "trainer/mpi|learning scenario run|*"
  "trainer/bench|learning scenario environments run|*"
  "python|model_tools learning scenario run|*")

# Appends to ${out} one line per violation under ${root}.
function(fsrl_check_layers root out)
  set(problems "")
  set(checked 0)
  foreach(rule ${FSRL_LAYER_RULES})
    string(REPLACE "|" ";" parts "${rule}")
    list(GET parts 0 folder)
    list(GET parts 1 layers)
    list(GET parts 2 runtime_allowed)
    set(friends "")
    list(LENGTH parts nparts)
    if(nparts GREATER 3)
      list(GET parts 3 friends)
    endif()
    set(layers_text "${layers}")
    set(allowed_text "${runtime_allowed}")
    string(REPLACE " " ";" layers "${layers}")
    string(REPLACE " " ";" runtime_allowed "${runtime_allowed}")
    file(GLOB_RECURSE sources LIST_DIRECTORIES false "${root}/${folder}/*.h" "${root}/${folder}/*.cc"
         "${root}/${folder}/*.c")
    foreach(source ${sources})
      math(EXPR checked "${checked} + 1")
      file(RELATIVE_PATH shown "${root}" "${source}")
      get_filename_component(here "${source}" DIRECTORY)
      file(STRINGS "${source}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
      foreach(line ${lines})
        string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*$" "\\1" inc "${line}")
        if(inc MATCHES "\\.\\.")
          list(APPEND problems "${shown}: #include \"${inc}\" climbs out of its folder")
        elseif(inc MATCHES "^fsrl/([a-z_0-9]+)/")
          set(layer "${CMAKE_MATCH_1}")
          if(NOT layer IN_LIST layers)
            list(APPEND problems "${shown}: #include \"${inc}\": ${folder} must not see the layer '${layer}' (it may see: ${layers_text})")
          endif()
        elseif(inc MATCHES "^fsrl/([^/]+)$")
          set(name "${CMAKE_MATCH_1}")
          if(NOT EXISTS "${root}/runtime/include/fsrl/${name}")
            list(APPEND problems "${shown}: #include \"${inc}\" is no header of the runtime's API")
          elseif(NOT runtime_allowed STREQUAL "*" AND NOT name IN_LIST runtime_allowed)
            list(APPEND problems "${shown}: #include \"${inc}\": ${folder} may use only ${allowed_text} of the runtime")
          endif()
        else()
          # A private header: beside the file, or in the src/ of the folder's library.
          string(REGEX REPLACE "^(.*/${folder}(/[^/]+)?)/(src|include)(/.*)?$" "\\1" library "${here}")
          set(found FALSE)
          foreach(dir "${here}" "${library}/src" ${friends})
            if(NOT IS_ABSOLUTE "${dir}")
              set(dir "${root}/${dir}")
            endif()
            if(EXISTS "${dir}/${inc}")
              set(found TRUE)
            endif()
          endforeach()
          if(NOT found)
            list(APPEND problems "${shown}: #include \"${inc}\" is no private header of its own library")
          endif()
        endif()
      endforeach()
    endforeach()
  endforeach()
  set(${out} "${problems}" PARENT_SCOPE)
  set(${out}_checked ${checked} PARENT_SCOPE)
endfunction()

if(SELF_TEST)
  # A planted tree: each violation once, and one honest file of each kind.
  file(REMOVE_RECURSE "${SELF_TEST}")
  file(WRITE "${SELF_TEST}/runtime/include/fsrl/model.h" "")
  file(WRITE "${SELF_TEST}/trainer/learning/src/ok.cc" "#include \"fsrl/learning/a.h\"\n#include \"fsrl/model.h\"\n#include \"private.h\"\n")
  file(WRITE "${SELF_TEST}/trainer/learning/src/private.h" "")
  file(WRITE "${SELF_TEST}/trainer/learning/src/up.cc" "#include \"fsrl/scenario/lua_sandbox.h\"\n")
  file(WRITE "${SELF_TEST}/trainer/scenario/src/sim.cc" "  #  include \"fsrl/sim/world.h\"\n")
  file(WRITE "${SELF_TEST}/trainer/run/src/steal.cc" "#include \"../../scenario/src/scenario_declarations.h\"\n#include \"scenario_declarations.h\"\n")
  file(WRITE "${SELF_TEST}/sim/src/runtime.cc" "#include \"fsrl/policy.h\"\n")
  file(WRITE "${SELF_TEST}/runtime/include/fsrl/policy.h" "")
  fsrl_check_layers("${SELF_TEST}" problems)
  list(LENGTH problems n)
  foreach(expected "up.cc: #include \"fsrl/scenario/lua_sandbox.h\": trainer/learning must not see the layer 'scenario'"
                   "sim.cc: #include \"fsrl/sim/world.h\": trainer/scenario must not see the layer 'sim'"
                   "steal.cc: #include \"../../scenario/src/scenario_declarations.h\" climbs out of its folder"
                   "steal.cc: #include \"scenario_declarations.h\" is no private header of its own library"
                   "runtime.cc: #include \"fsrl/policy.h\": sim may use only error.h text.h of the runtime")
    string(FIND "${problems}" "${expected}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "the layer check missed: ${expected}\nit found: ${problems}")
    endif()
  endforeach()
  if(NOT n EQUAL 5)
    message(FATAL_ERROR "the layer check found ${n} problems in the planted tree, expected 5: ${problems}")
  endif()
  message(STATUS "the layer check finds each of the 5 planted violations and nothing else")
  return()
endif()

fsrl_check_layers("${ROOT}" problems)
if(problems)
  string(REPLACE ";" "\n  " text "${problems}")
  message(FATAL_ERROR "includes that cross a layer's wall:\n  ${text}")
endif()
if(problems_checked LESS 120)
  message(FATAL_ERROR "checked only ${problems_checked} files: the check would see too little")
endif()
message(STATUS "${problems_checked} files, every include within its layer's rules")
