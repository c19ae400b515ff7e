# The layering check (cmake -P): fails when a lower layer includes a higher
# one, when the runtime (anc::engine, anc::platform) includes Eigen or a
# threads header in its own sources or links Eigen or a threads library, or
# when two targets compile the same source file.
#
#   cmake -DSOURCE_DIR=<tree> [-DFACTS=<build>/layering_facts.cmake] -P check_layers.cmake
#
# FACTS is written at configure time (layering.cmake): the transitive link
# closure of the runtime targets and every source of every project target.
# Without it only the include rules are checked (the fixture test does that).

cmake_minimum_required(VERSION 3.25)

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layers: SOURCE_DIR not set")
endif()

# Layer name -> folders (relative to SOURCE_DIR) and the anc/<name>/ headers
# it may include. A folder listed under a deeper layer is excluded from the
# shallower one (engine/sim is not engine, io/audio is not io).
set(layers dsp platform engine sim io audio umbrella)
set(dirs_dsp dsp)
set(dirs_platform platform)
set(dirs_engine engine)
set(dirs_sim engine/sim)
set(dirs_io io)
set(dirs_audio io/audio)
set(dirs_umbrella engine/umbrella)
set(allow_dsp dsp)
set(allow_platform dsp platform)
set(allow_engine dsp platform engine)
set(allow_sim dsp platform engine sim)
set(allow_io dsp platform engine io)
set(allow_audio dsp platform audio)
set(allow_umbrella dsp platform engine sim io)
set(excluded engine/sim engine/umbrella io/audio)
# The runtime may not use these in its own sources.
set(runtime_layers dsp platform engine)
set(runtime_forbidden "Eigen/" "thread" "mutex" "condition_variable" "future" "shared_mutex")

set(violations "")

foreach(layer IN LISTS layers)
  foreach(dir IN LISTS dirs_${layer})
    file(GLOB_RECURSE files LIST_DIRECTORIES false
      "${SOURCE_DIR}/${dir}/*.hpp" "${SOURCE_DIR}/${dir}/*.h" "${SOURCE_DIR}/${dir}/*.cpp" "${SOURCE_DIR}/${dir}/*.inc")
    foreach(f IN LISTS files)
      file(RELATIVE_PATH rel "${SOURCE_DIR}" "${f}")
      set(skip FALSE)
      foreach(ex IN LISTS excluded)
        if(NOT dir STREQUAL ex AND rel MATCHES "^${ex}/")
          set(skip TRUE)
        endif()
      endforeach()
      if(skip)
        continue()
      endif()
      file(STRINGS "${f}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
      foreach(line IN LISTS includes)
        string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*[<\"]([^>\"]+)[>\"].*$" "\\1" inc "${line}")
        if(inc STREQUAL "anc/anc.hpp")
          list(APPEND violations "${rel}: a library layer includes the umbrella anc/anc.hpp")
        endif()
        if(inc MATCHES "^anc/([a-z_]+)/")
          set(target_layer "${CMAKE_MATCH_1}")
          if(NOT target_layer IN_LIST allow_${layer})
            list(APPEND violations "${rel}: layer ${layer} includes ${inc} (layer ${target_layer})")
          endif()
        endif()
        if(layer IN_LIST runtime_layers)
          foreach(bad IN LISTS runtime_forbidden)
            if(inc STREQUAL bad OR inc MATCHES "^${bad}")
              list(APPEND violations "${rel}: the runtime (${layer}) includes <${inc}>")
            endif()
          endforeach()
        endif()
      endforeach()
    endforeach()
  endforeach()
endforeach()

if(FACTS)
  include("${FACTS}")
  # Link closures of the runtime targets.
  foreach(t IN LISTS ANC_RUNTIME_TARGETS)
    foreach(lib IN LISTS ANC_LINKS_${t})
      if(lib MATCHES "Eigen" OR lib MATCHES "Threads" OR lib MATCHES "pthread")
        list(APPEND violations "target ${t} links ${lib}")
      endif()
    endforeach()
  endforeach()
  # Each source file belongs to one target.
  set(seen "")
  foreach(t IN LISTS ANC_ALL_TARGETS)
    foreach(src IN LISTS ANC_SOURCES_${t})
      string(MAKE_C_IDENTIFIER "${src}" key)
      if(DEFINED owner_${key})
        list(APPEND violations "${src} is compiled by ${owner_${key}} and ${t}")
      else()
        set(owner_${key} ${t})
      endif()
    endforeach()
  endforeach()
  list(LENGTH ANC_ALL_TARGETS ntargets)
  message(STATUS "check_layers: ${ntargets} targets, runtime targets: ${ANC_RUNTIME_TARGETS}")
endif()

list(LENGTH violations n)
if(n GREATER 0)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "check_layers: ${n} violation(s):\n  ${text}")
endif()
message(STATUS "check_layers: no violation in ${SOURCE_DIR}")
