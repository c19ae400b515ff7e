# SPDX-License-Identifier: Apache-2.0
# Install rules, the CMake package (find_package(anc)), the pkg-config files,
# the version header and the Debian package (CPack). Included at the end of
# the top-level CMakeLists.txt, once every target exists.
#
# Components, each one export set and one targets file, loaded in this order
# (a component loads the ones it needs):
#   dsp     anc::dsp, anc::platform   header-only, freestanding
#   engine  anc::engine               needs dsp
#   sim     anc::sim                  needs engine
#   io      anc::io                   needs engine
#   audio   anc::audio                needs dsp
#   net     anc::net                  needs io
#   anc     anc::anc (umbrella)       needs sim, io
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(anc_package_dir ${CMAKE_CURRENT_LIST_DIR})
set(ANC_INSTALL_CMAKEDIR "" CACHE STRING
  "Where the CMake package (ancConfig.cmake) is installed, relative to the prefix (empty: <libdir>/cmake/anc)")
# Empty, or a value this file set automatically before (for another prefix's
# libdir): <libdir>/cmake/anc for the libdir of the prefix configured now.
if(NOT ANC_INSTALL_CMAKEDIR OR ANC_INSTALL_CMAKEDIR MATCHES "^lib(/[a-z0-9_]+-linux-[a-z0-9_]+)?/cmake/anc$")
  set(ANC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/anc)
endif()

# anc/version.hpp: the project version for every layer (freestanding: macros
# and constexpr only).
configure_file(${anc_package_dir}/version.hpp.in ${PROJECT_BINARY_DIR}/generated/include/anc/version.hpp @ONLY)
target_include_directories(anc_dsp INTERFACE $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated/include>)
install(FILES ${PROJECT_BINARY_DIR}/generated/include/anc/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/anc COMPONENT dev)

# The git revision, rewritten at every build (only when it changed, so only
# anc_cli's revision.cpp recompiles).
if(TARGET anc_cli)
  set(anc_revision_cpp ${PROJECT_BINARY_DIR}/generated/anc_revision.cpp)
  add_custom_target(anc_revision
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${anc_revision_cpp}
      -P ${anc_package_dir}/revision.cmake
    BYPRODUCTS ${anc_revision_cpp}
    COMMENT "Git revision for anc --version" VERBATIM)
  target_sources(anc_cli PRIVATE ${anc_revision_cpp})
  add_dependencies(anc_cli anc_revision)
endif()

# Shared libraries carry a SONAME from the version: libanc_engine.so.0.2 (an
# ABI may change with every minor release before 1.0).
set(anc_soversion ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

# anc_export(TARGET NAME COMPONENT INCLUDE_DIR): installs TARGET as anc::NAME
# in COMPONENT's export set, with the headers under INCLUDE_DIR. The layers'
# CMakeLists use build-tree paths and the internal warning flags
# (anc::options); here the paths become install paths and the flags stay in
# the build.
set(anc_components "")
function(anc_export target name component include_dir)
  get_target_property(type ${target} TYPE)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_LINK_LIBRARIES)
    get_target_property(values ${target} ${prop})
    if(NOT values)
      continue()
    endif()
    set(out "")
    foreach(v IN LISTS values)
      if(v MATCHES "^${PROJECT_SOURCE_DIR}/" OR v MATCHES "^${PROJECT_BINARY_DIR}/")
        list(APPEND out "$<BUILD_INTERFACE:${v}>")
      elseif(v MATCHES "^\\$<LINK_ONLY:(anc::options|anc_options)>$")
        list(APPEND out "$<LINK_ONLY:$<BUILD_INTERFACE:anc::options>>")
      else()
        list(APPEND out "${v}")
      endif()
    endforeach()
    set_property(TARGET ${target} PROPERTY ${prop} "${out}")
  endforeach()
  target_include_directories(${target} INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    set_target_properties(${target} PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${anc_soversion})
  endif()
  install(TARGETS ${target} EXPORT anc-${component}-targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT lib NAMELINK_COMPONENT dev
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT lib)
  if(include_dir)
    install(DIRECTORY ${include_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev
      FILES_MATCHING PATTERN "*.hpp")
  endif()
  if(NOT component IN_LIST anc_components)
    set(anc_components ${anc_components} ${component} PARENT_SCOPE)
  endif()
endfunction()

# anc_package_dependency(COMPONENT PUBLIC|PRIVATE [FIND args...] [CODE cmake]
#                        [PKGCONFIG module] [LIBS flags]):
# what a consumer of COMPONENT needs. PUBLIC: always (a public header or
# target needs it); PRIVATE: only when the libraries are static (their link
# line carries it). FIND becomes find_dependency(args) in ancConfig.cmake,
# CODE is written there as is; PKGCONFIG and LIBS go to the .pc file.
# Adding a dependency to a component is one such line.
function(anc_package_dependency component kind)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "CODE;PKGCONFIG;LIBS" "FIND")
  if(kind STREQUAL "PRIVATE" AND BUILD_SHARED_LIBS)
    set(code "")
  elseif(arg_FIND)
    list(JOIN arg_FIND " " find)
    set(code "find_dependency(${find})")
  else()
    set(code "${arg_CODE}")
  endif()
  if(code)
    set(anc_find_${component} "${anc_find_${component}}  ${code}\n" PARENT_SCOPE)
  endif()
  if(kind STREQUAL "PUBLIC" OR NOT BUILD_SHARED_LIBS)  # a static library's link line needs them all
    set(req anc_pc_requires_${component})
    set(libs anc_pc_libs_${component})
  else()
    set(req anc_pc_requires_private_${component})
    set(libs anc_pc_libs_private_${component})
  endif()
  if(arg_PKGCONFIG)
    set(${req} "${${req}} ${arg_PKGCONFIG}" PARENT_SCOPE)
  endif()
  if(arg_LIBS)
    set(${libs} "${${libs}} ${arg_LIBS}" PARENT_SCOPE)
  endif()
endfunction()

anc_export(anc_dsp dsp dsp ${PROJECT_SOURCE_DIR}/dsp/include)
anc_export(anc_platform platform dsp ${PROJECT_SOURCE_DIR}/platform/include)
anc_export(anc_engine engine engine ${PROJECT_SOURCE_DIR}/engine/include)
# Highway, where the engine's kernels link it: public when anc::engine hands
# it on to its users, else only for the static library's link line.
get_target_property(anc_engine_links anc_engine INTERFACE_LINK_LIBRARIES)
if("hwy::hwy" IN_LIST anc_engine_links)
  anc_package_dependency(engine PUBLIC FIND hwy PKGCONFIG libhwy)
elseif("$<LINK_ONLY:hwy::hwy>" IN_LIST anc_engine_links)
  anc_package_dependency(engine PRIVATE FIND hwy PKGCONFIG libhwy)
endif()
if(TARGET anc_sim)
  anc_export(anc_sim sim sim ${PROJECT_SOURCE_DIR}/engine/sim/include)
  anc_package_dependency(sim PRIVATE FIND Eigen3 3.3 NO_MODULE PKGCONFIG eigen3)
  anc_package_dependency(sim PRIVATE FIND Threads LIBS -pthread)
endif()
if(TARGET anc_io)
  anc_export(anc_io io io ${PROJECT_SOURCE_DIR}/io/include)
  anc_package_dependency(io PUBLIC FIND tomlplusplus PKGCONFIG tomlplusplus)
  anc_package_dependency(io PUBLIC FIND Threads LIBS -pthread)
  anc_package_dependency(io PRIVATE FIND nlohmann_json 3 PKGCONFIG nlohmann_json)
  anc_package_dependency(io PRIVATE FIND PkgConfig)
  anc_package_dependency(io PRIVATE CODE "pkg_check_modules(SNDFILE REQUIRED QUIET IMPORTED_TARGET sndfile)"
    PKGCONFIG sndfile)
endif()
if(TARGET anc_audio)
  anc_export(anc_audio audio audio ${PROJECT_SOURCE_DIR}/io/audio/include)
  anc_package_dependency(audio PRIVATE FIND PkgConfig)
  anc_package_dependency(audio PRIVATE CODE "pkg_check_modules(PORTAUDIO REQUIRED QUIET IMPORTED_TARGET portaudio-2.0)"
    PKGCONFIG portaudio-2.0)
  anc_package_dependency(audio PRIVATE CODE "pkg_check_modules(JACK REQUIRED QUIET IMPORTED_TARGET jack)"
    PKGCONFIG jack)
endif()
if(TARGET anc_net)
  anc_export(anc_net net net ${PROJECT_SOURCE_DIR}/io/net/include)
  anc_package_dependency(net PUBLIC FIND Threads LIBS -pthread)
  anc_package_dependency(net PRIVATE FIND PkgConfig)
  anc_package_dependency(net PRIVATE CODE "pkg_check_modules(ZMQ REQUIRED QUIET IMPORTED_TARGET libzmq)"
    PKGCONFIG libzmq)
endif()
if(TARGET anc_umbrella AND TARGET anc_sim AND TARGET anc_io)
  anc_export(anc_umbrella anc anc ${PROJECT_SOURCE_DIR}/engine/umbrella/include)
endif()

# The package: one targets file per component, a config that loads the
# requested ones (all installed ones by default) with their dependencies.
set(anc_component_needs_engine dsp)
set(anc_component_needs_sim engine)
set(anc_component_needs_io engine)
set(anc_component_needs_audio dsp)
set(anc_component_needs_net io)
set(anc_component_needs_anc sim io)
set(ANC_PACKAGE_COMPONENTS "")
foreach(c IN LISTS anc_components)
  install(EXPORT anc-${c}-targets NAMESPACE anc:: DESTINATION ${ANC_INSTALL_CMAKEDIR} COMPONENT dev)
  string(APPEND ANC_PACKAGE_COMPONENTS
    "set(_anc_needs_${c} \"${anc_component_needs_${c}}\")\n"
    "macro(_anc_load_${c})\n${anc_find_${c}}endmacro()\n")
endforeach()
set(ANC_PACKAGE_COMPONENT_LIST "${anc_components}")
configure_package_config_file(${anc_package_dir}/ancConfig.cmake.in ${PROJECT_BINARY_DIR}/ancConfig.cmake
  INSTALL_DESTINATION ${ANC_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ancConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ancConfig.cmake ${PROJECT_BINARY_DIR}/ancConfigVersion.cmake
  DESTINATION ${ANC_INSTALL_CMAKEDIR} COMPONENT dev)

# pkg-config: anc-dsp, anc-engine, anc-sim, anc-io, anc-audio; paths relative
# to the .pc file, so that the package works wherever the prefix lands.
set(anc_pc_desc_dsp "anc signal-processing kernels and real-time primitives (header-only, freestanding)")
set(anc_pc_desc_engine "anc real-time engine: diffusion multi-rate LMS and FxDMLMS, float/double and Q15")
set(anc_pc_desc_sim "anc simulator: virtual room, scenarios, the paper's experiments")
set(anc_pc_desc_io "anc files: TOML configuration, sound files, offline pipeline")
set(anc_pc_desc_audio "anc audio devices: PortAudio stream and JACK client")
set(anc_pc_desc_net "anc networked nodes: the wire format and the ZeroMQ transport")
set(anc_pc_requires_engine "anc-dsp ${anc_pc_requires_engine}")
set(anc_pc_requires_sim "anc-engine ${anc_pc_requires_sim}")
set(anc_pc_requires_io "anc-engine ${anc_pc_requires_io}")
set(anc_pc_requires_audio "anc-dsp ${anc_pc_requires_audio}")
set(anc_pc_requires_net "anc-io ${anc_pc_requires_net}")
file(RELATIVE_PATH anc_pc_prefix_rel /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" anc_pc_prefix_rel "${anc_pc_prefix_rel}")
foreach(c IN LISTS anc_components)
  if(c STREQUAL "anc")
    continue()
  endif()
  set(ANC_PC_NAME anc-${c})
  set(ANC_PC_PREFIX "\${pcfiledir}/${anc_pc_prefix_rel}")
  set(ANC_PC_DESCRIPTION "${anc_pc_desc_${c}}")
  set(ANC_PC_REQUIRES "${anc_pc_requires_${c}}")
  set(ANC_PC_REQUIRES_PRIVATE "${anc_pc_requires_private_${c}}")
  if(c STREQUAL "dsp")
    set(ANC_PC_LIBS "")
  else()
    set(ANC_PC_LIBS "-L\${libdir} -lanc_${c}${anc_pc_libs_${c}}")
  endif()
  set(ANC_PC_LIBS_PRIVATE "${anc_pc_libs_private_${c}}")
  configure_file(${anc_package_dir}/anc.pc.in ${PROJECT_BINARY_DIR}/pkgconfig/anc-${c}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/pkgconfig/anc-${c}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)
endforeach()

# The tool and the documents.
if(TARGET anc)
  install(TARGETS anc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT bin)
  if(BUILD_SHARED_LIBS AND NOT CMAKE_INSTALL_RPATH)
    # Finds its libraries in any prefix (not needed, but harmless, in /usr).
    set_target_properties(anc PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  endif()
endif()
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT doc)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT doc)

# The man page of `anc`, from its own --help and --version (Debian's
# help2man), and the bash completion.
find_program(ANC_HELP2MAN help2man)
if(TARGET anc AND ANC_HELP2MAN)
  set(anc_man ${PROJECT_BINARY_DIR}/man/anc.1)
  add_custom_command(OUTPUT ${anc_man}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
    COMMAND ${ANC_HELP2MAN} --no-info --no-discard-stderr --section=1
      --name "active noise control over acoustic sensor networks (diffusion multi-rate LMS)"
      --include ${anc_package_dir}/anc.h2m --output ${anc_man} $<TARGET_FILE:anc>
    DEPENDS anc ${anc_package_dir}/anc.h2m
    COMMENT "Man page anc.1 (help2man)" VERBATIM)
  # Installed compressed, as Debian's policy wants it (gzip -9n: no name or
  # time stamp, so the same page gives the same bytes).
  add_custom_command(OUTPUT ${anc_man}.gz
    COMMAND gzip -9n -c ${anc_man} > ${anc_man}.gz
    DEPENDS ${anc_man} COMMENT "anc.1.gz" VERBATIM)
  add_custom_target(anc_man ALL DEPENDS ${anc_man} ${anc_man}.gz)
  install(FILES ${anc_man}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT bin)
elseif(TARGET anc)
  message(STATUS "anc: help2man not found, no man page (Debian: apt install help2man)")
endif()
if(TARGET anc)
  set(anc_completion ${PROJECT_BINARY_DIR}/completion/anc)
  add_custom_command(OUTPUT ${anc_completion}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/completion
    COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:anc>;--bash-completion" -DOUT=${anc_completion}
      -P ${anc_package_dir}/capture.cmake
    DEPENDS anc COMMENT "Bash completion of anc" VERBATIM)
  add_custom_target(anc_completion ALL DEPENDS ${anc_completion})
  install(FILES ${anc_completion} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions COMPONENT bin)
endif()

# The Debian package: cpack -G DEB in the build tree (tools/package/check
# deb). One package with the tool, the libraries, the headers, the CMake and
# pkg-config files and the documents; Depends from dpkg-shlibdeps.
set(CPACK_PACKAGE_NAME anc)
set(CPACK_PACKAGE_VENDOR "anc maintainers")
set(CPACK_PACKAGE_CONTACT "anc maintainers <maintainers@users.noreply.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Active noise control over acoustic sensor networks (diffusion multi-rate LMS)")
set(CPACK_PACKAGE_DESCRIPTION "Real-time engine, offline and live tools for diffusion multi-rate LMS and \
FxDMLMS active noise control: float, double and Q15 kernels, a virtual room, \
the anc command-line tool, C++ libraries with CMake and pkg-config files.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEB_COMPONENT_INSTALL OFF)
# The Python module needs an interpreter and NumPy, which no shared-library
# dependency names: recommended (apt installs them by default).
if(TARGET anc_python)
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-numpy")
endif()
# The package's paths are the install rules' paths for the prefix the build
# was configured with: only a build configured for /usr has Debian's
# (multiarch lib/<triplet>, lib/python3/dist-packages). cpack -G DEB refuses
# any other (tools/package/check reconfigures its build for the package).
set(ANC_CONFIGURED_PREFIX ${CMAKE_INSTALL_PREFIX})
configure_file(${anc_package_dir}/cpack_project.cmake.in ${PROJECT_BINARY_DIR}/anc_cpack_project.cmake @ONLY)
set(CPACK_PROJECT_CONFIG_FILE ${PROJECT_BINARY_DIR}/anc_cpack_project.cmake)
include(CPack)
