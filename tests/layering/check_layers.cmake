# SPDX-License-Identifier: Apache-2.0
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
set(layers dsp platform engine sim io audio net umbrella)
set(dirs_dsp dsp)
set(dirs_platform platform)
set(dirs_engine engine)
set(dirs_sim engine/sim)
set(dirs_io io)
set(dirs_audio io/audio)
set(dirs_net io/net)
set(dirs_umbrella engine/umbrella)
set(allow_dsp dsp)
set(allow_platform dsp platform)
set(allow_engine dsp platform engine)
set(allow_sim dsp platform engine sim)
set(allow_io dsp platform engine io)
set(allow_audio dsp platform audio)
set(allow_net dsp platform engine io net)
set(allow_umbrella dsp platform engine sim io)
set(excluded engine/sim engine/umbrella io/audio io/net)
# The runtime may not use these in its own sources: Eigen (any spelling of
# its path) and every threads header of the standard library and POSIX.
set(runtime_layers dsp platform engine)
set(runtime_forbidden_regex "(^|/)(Eigen|unsupported/Eigen)/")
set(runtime_forbidden thread mutex condition_variable future shared_mutex semaphore stop_token latch barrier
  execution pthread.h threads.h)

set(violations "")
set(scanned 0)

foreach(layer IN LISTS layers)
  foreach(dir IN LISTS dirs_${layer})
    file(GLOB_RECURSE files LIST_DIRECTORIES false
      "${SOURCE_DIR}/${dir}/*.hpp" "${SOURCE_DIR}/${dir}/*.h" "${SOURCE_DIR}/${dir}/*.hh" "${SOURCE_DIR}/${dir}/*.cpp"
      "${SOURCE_DIR}/${dir}/*.cc" "${SOURCE_DIR}/${dir}/*.cxx" "${SOURCE_DIR}/${dir}/*.inc" "${SOURCE_DIR}/${dir}/*.ipp")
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
      math(EXPR scanned "${scanned} + 1")
      file(STRINGS "${f}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
      foreach(line IN LISTS includes)
        string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*[<\"]([^>\"]+)[>\"].*$" "\\1" inc "${line}")
        if(inc STREQUAL "anc/anc.hpp")
          list(APPEND violations "${rel}: a library layer includes the umbrella anc/anc.hpp")
        endif()
        if(inc MATCHES "(^|/)anc/([a-z_]+)/")  # also through a relative path
          set(target_layer "${CMAKE_MATCH_2}")
          if(NOT target_layer IN_LIST allow_${layer})
            list(APPEND violations "${rel}: layer ${layer} includes ${inc} (layer ${target_layer})")
          endif()
        endif()
        if(layer IN_LIST runtime_layers)
          if(inc IN_LIST runtime_forbidden OR inc MATCHES "${runtime_forbidden_regex}")
            list(APPEND violations "${rel}: the runtime (${layer}) includes <${inc}>")
          endif()
        endif()
      endforeach()
    endforeach()
  endforeach()
endforeach()

if(scanned EQUAL 0)
  message(FATAL_ERROR "check_layers: no source file under ${SOURCE_DIR}: nothing checked")
endif()

if(FACTS)
  include("${FACTS}")
  list(LENGTH ANC_ALL_TARGETS ntargets)
  if(ntargets EQUAL 0 OR NOT ANC_RUNTIME_TARGETS)
    message(FATAL_ERROR "check_layers: ${FACTS} lists no targets: nothing checked")
  endif()
  foreach(t IN LISTS ANC_RUNTIME_TARGETS)
    # Libraries anywhere in the link closure (generator expressions included)
    # and -pthread in its link or compile options.
    foreach(lib IN LISTS ANC_LINKS_${t})
      if(lib MATCHES "Eigen|Threads|pthread")
        list(APPEND violations "target ${t} links ${lib}")
      endif()
    endforeach()
    foreach(opt IN LISTS ANC_OPTIONS_${t})
      if(opt MATCHES "pthread")
        list(APPEND violations "target ${t} has the option ${opt}")
      endif()
    endforeach()
    # No project target above the runtime in its closure.
    foreach(dep IN LISTS ANC_PROJECT_LINKS_${t})
      if(NOT dep IN_LIST ANC_RUNTIME_ALLOWED_${t})
        list(APPEND violations "target ${t} links the higher target ${dep}")
      endif()
    endforeach()
  endforeach()
  # Each source file belongs to one target.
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
  message(STATUS "check_layers: ${ntargets} targets, runtime targets: ${ANC_RUNTIME_TARGETS}")
endif()

list(LENGTH violations n)
if(n GREATER 0)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "check_layers: ${n} violation(s):\n  ${text}")
endif()
message(STATUS "check_layers: no violation in ${scanned} files under ${SOURCE_DIR}")
