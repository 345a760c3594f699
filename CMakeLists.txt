# SPDX-License-Identifier: GPL-2.0-only
# tbbm: Timoshenko beam bond model plugin for LAMMPS.
#
# Builds ONE loadable module, tbbmplugin.so, from src_lammps/*.cpp.
#
# Default: build against the headers shipped in the PyPI wheel
# `lammps[mpi]` that the current Python sees (this is what `pip install .`
# does). The wheel's own CMake package config is broken (its prefix resolves
# one folder too high), so it is NOT used: we ask Python where the `lammps`
# package lives and use <pkg>/include/lammps plus the folder holding mpi.h.
#
# Other LAMMPS installs (clusters, KOKKOS/GPU builds):
#   cmake -S . -B build -DLAMMPS_SOURCE_DIR=/path/to/lammps        (source tree)
#   cmake -S . -B build -DLAMMPS_INCLUDE_DIR=/prefix/include/lammps \
#                       -DMPI_INCLUDE_DIR=/path/to/folder/with/mpi.h
#   optional: -DTBBM_LAMMPS_VERSION="22 Jul 2025"  (else read from version.h)
#
# The module is not linked against liblammps or libmpi: the host process
# (lmp or liblammps loaded by Python) provides those symbols at load time.

cmake_minimum_required(VERSION 3.18)

# one version number, kept in pyproject.toml
if(DEFINED SKBUILD_PROJECT_VERSION)
  set(_tbbm_version "${SKBUILD_PROJECT_VERSION}")
else()
  file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml" _tbbm_vline
       REGEX "^version[ \t]*=[ \t]*\"[0-9.]+\"")
  string(REGEX REPLACE ".*\"([0-9.]+)\".*" "\\1" _tbbm_version "${_tbbm_vline}")
  if(NOT _tbbm_version)
    set(_tbbm_version "0.0.0")
  endif()
endif()

project(tbbm VERSION ${_tbbm_version} LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(LAMMPS_SOURCE_DIR "" CACHE PATH
    "LAMMPS source tree (its top folder or its src/) to build against instead of the Python wheel")
set(LAMMPS_INCLUDE_DIR "" CACHE PATH
    "Folder with the LAMMPS headers (lammps.h, pair.h, ...) to build against instead of the Python wheel")
set(MPI_INCLUDE_DIR "" CACHE PATH
    "Folder containing mpi.h (default: the mpich wheel's, or find_package(MPI) for -DLAMMPS_*_DIR builds)")
set(TBBM_LAMMPS_VERSION "" CACHE STRING
    "LAMMPS version string the plugin is compiled for, e.g. \"22 Jul 2025\" (default: detected)")
option(TBBM_EXPORT_ONLY_INIT "Export only lammpsplugin_init from the module (Linux)" ON)

# ---------------------------------------------------------------------------
# LAMMPS headers, mpi.h and the LAMMPS version
# ---------------------------------------------------------------------------
set(_lmp_inc "")
set(_mpi_inc "${MPI_INCLUDE_DIR}")
set(_lmp_version "${TBBM_LAMMPS_VERSION}")

function(_tbbm_version_from_header dir outvar)
  set(${outvar} "" PARENT_SCOPE)
  if(EXISTS "${dir}/version.h")
    file(STRINGS "${dir}/version.h" _line REGEX "^#define[ \t]+LAMMPS_VERSION[ \t]")
    if(_line)
      string(REGEX REPLACE ".*LAMMPS_VERSION[ \t]+\"([^\"]+)\".*" "\\1" _v "${_line}")
      set(${outvar} "${_v}" PARENT_SCOPE)
    endif()
  endif()
endfunction()

if(LAMMPS_SOURCE_DIR OR LAMMPS_INCLUDE_DIR)
  # --- user-supplied LAMMPS ---
  if(LAMMPS_SOURCE_DIR)
    if(EXISTS "${LAMMPS_SOURCE_DIR}/src/lammps.h")
      set(_lmp_inc "${LAMMPS_SOURCE_DIR}/src")
    elseif(EXISTS "${LAMMPS_SOURCE_DIR}/lammps.h")
      set(_lmp_inc "${LAMMPS_SOURCE_DIR}")
    else()
      message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR}: no lammps.h in it or in its src/")
    endif()
  else()
    if(NOT EXISTS "${LAMMPS_INCLUDE_DIR}/lammps.h")
      message(FATAL_ERROR "LAMMPS_INCLUDE_DIR=${LAMMPS_INCLUDE_DIR}: no lammps.h there")
    endif()
    set(_lmp_inc "${LAMMPS_INCLUDE_DIR}")
  endif()
  if(NOT _lmp_version)
    _tbbm_version_from_header("${_lmp_inc}" _lmp_version)
  endif()
  if(NOT _mpi_inc)
    find_package(MPI COMPONENTS CXX QUIET)
    if(MPI_CXX_FOUND AND MPI_CXX_INCLUDE_DIRS)
      list(GET MPI_CXX_INCLUDE_DIRS 0 _mpi_inc)
      foreach(_d IN LISTS MPI_CXX_INCLUDE_DIRS)
        if(EXISTS "${_d}/mpi.h")
          set(_mpi_inc "${_d}")
          break()
        endif()
      endforeach()
    elseif(EXISTS "${_lmp_inc}/STUBS/mpi.h")
      # serial LAMMPS build using its MPI stubs
      set(_mpi_inc "${_lmp_inc}/STUBS")
    endif()
  endif()
else()
  # --- the PyPI wheel seen by Python ---
  find_package(Python COMPONENTS Interpreter REQUIRED)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/find_lammps_wheel.py"
    OUTPUT_VARIABLE _probe
    ERROR_VARIABLE _probe_err
    RESULT_VARIABLE _probe_rc
    OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _probe_rc EQUAL 0)
    message(FATAL_ERROR
      "Could not locate the LAMMPS Python wheel with ${Python_EXECUTABLE}:\n${_probe_err}\n"
      "Install it (pip install \"lammps[mpi]==2025.7.22.4.0\") or pass -DLAMMPS_INCLUDE_DIR=...")
  endif()
  # output: lines "key=value"
  string(REPLACE "\n" ";" _probe_lines "${_probe}")
  foreach(_l IN LISTS _probe_lines)
    if(_l MATCHES "^([a-z_]+)=(.*)$")
      set(_probe_${CMAKE_MATCH_1} "${CMAKE_MATCH_2}")
    endif()
  endforeach()
  set(_lmp_inc "${_probe_include}")
  if(NOT EXISTS "${_lmp_inc}/lammps.h")
    message(FATAL_ERROR "LAMMPS wheel at ${_probe_pkg} has no include/lammps/lammps.h")
  endif()
  if(NOT _mpi_inc)
    set(_mpi_inc "${_probe_mpi_include}")
  endif()
  if(NOT _lmp_version)
    # lammps.__version__ = 20250722 -> "22 Jul 2025" (LAMMPS_VERSION style, day without 0)
    set(_vid "${_probe_version}")
    if(NOT _vid MATCHES "^[0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9]$")
      message(FATAL_ERROR "Unexpected lammps.__version__ '${_vid}'")
    endif()
    string(SUBSTRING "${_vid}" 0 4 _y)
    string(SUBSTRING "${_vid}" 4 2 _m)
    string(SUBSTRING "${_vid}" 6 2 _d)
    math(EXPR _m "${_m} - 1")
    math(EXPR _d "${_d}")   # drops a leading zero
    set(_months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
    list(GET _months ${_m} _mname)
    set(_lmp_version "${_d} ${_mname} ${_y}")
  endif()
  message(STATUS "tbbm: LAMMPS wheel ${_probe_dist_version} at ${_probe_pkg}")
endif()

if(NOT _mpi_inc OR NOT EXISTS "${_mpi_inc}/mpi.h")
  message(FATAL_ERROR
    "mpi.h not found (looked in '${_mpi_inc}'). Pass -DMPI_INCLUDE_DIR=<folder with mpi.h>; "
    "it must belong to the MPI library that your LAMMPS uses.")
endif()
if(NOT _lmp_version)
  message(WARNING "LAMMPS version unknown (no version.h); pass -DTBBM_LAMMPS_VERSION=\"D Mon YYYY\"")
  set(_lmp_version "unknown")
endif()

message(STATUS "tbbm: LAMMPS headers: ${_lmp_inc}")
message(STATUS "tbbm: mpi.h from:     ${_mpi_inc}")
message(STATUS "tbbm: compiled for LAMMPS version \"${_lmp_version}\"")

add_library(tbbm_lammps_headers INTERFACE)
target_include_directories(tbbm_lammps_headers SYSTEM INTERFACE "${_lmp_inc}" "${_mpi_inc}")
target_compile_definitions(tbbm_lammps_headers INTERFACE LAMMPS_SMALLBIG)

# ---------------------------------------------------------------------------
# the plugin module
# ---------------------------------------------------------------------------
file(GLOB TBBM_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src_lammps/*.cpp")
if(NOT TBBM_SOURCES)
  message(FATAL_ERROR "No C++ sources found in ${CMAKE_CURRENT_SOURCE_DIR}/src_lammps/*.cpp")
endif()

add_library(tbbmplugin MODULE ${TBBM_SOURCES})
target_link_libraries(tbbmplugin PRIVATE tbbm_lammps_headers)
target_include_directories(tbbmplugin PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src_lammps")
target_compile_features(tbbmplugin PRIVATE cxx_std_17)
target_compile_definitions(tbbmplugin PRIVATE
  "TBBM_LAMMPS_VERSION=\"${_lmp_version}\""
  "TBBM_VERSION=\"${PROJECT_VERSION}\"")
# Speed: the batched beam kernel is written for SIMD.  -march=native suits a
# plugin built where it runs (pip install .); turn it off to build for other CPUs.
# Either way the kernel comes for every x86-64 level (tbbm_kernel_targets.cpp, built
# for the baseline: each of its functions raises its own target) and the plugin picks
# the best one the CPU runs when it starts.
option(TBBM_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
set(_kernel_src "${CMAKE_CURRENT_SOURCE_DIR}/src_lammps/tbbm_kernel_targets.cpp")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(tbbmplugin PRIVATE -O3 -fno-math-errno)
  if(TBBM_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
    # the kernels' file stays at the baseline (options given per file come last)
    set_source_files_properties("${_kernel_src}" PROPERTIES COMPILE_OPTIONS "-march=x86-64;-mtune=generic")
  endif()
  if(TBBM_NATIVE)
    target_compile_options(tbbmplugin PRIVATE -march=native)
    # GCC does not emit vector gathers for Intel CPUs by default (they are slow where the
    # Downfall microcode mitigation is on).  The beam kernel gathers the positions and
    # spins of its bonds' atoms: with gathers the whole step is ~7 % faster on a CPU the
    # kernel reports as not affected, so they are allowed there only.
    set(_gds "/sys/devices/system/cpu/vulnerabilities/gather_data_sampling")
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND EXISTS "${_gds}")
      file(READ "${_gds}" _gds_state)
      include(CheckCXXCompilerFlag)
      check_cxx_compiler_flag("-mtune-ctrl=use_gather" TBBM_HAVE_USE_GATHER)
      if(_gds_state MATCHES "^Not affected" AND TBBM_HAVE_USE_GATHER)
        target_compile_options(tbbmplugin PRIVATE -mtune-ctrl=use_gather)
      endif()
    endif()
  endif()
endif()

set_target_properties(tbbmplugin PROPERTIES
  PREFIX ""
  SUFFIX ".so"
  CXX_EXTENSIONS OFF
  POSITION_INDEPENDENT_CODE ON)

if(APPLE)
  # symbols come from the host process (lmp / liblammps)
  target_link_options(tbbmplugin PRIVATE "LINKER:-undefined,dynamic_lookup")
elseif(UNIX AND TBBM_EXPORT_ONLY_INIT)
  # Keep every symbol but lammpsplugin_init local, so our classes/functions
  # can never be interposed by (or clash with) same-named ones in liblammps.
  target_link_options(tbbmplugin PRIVATE
    "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/cmake/tbbmplugin.map")
  set_property(TARGET tbbmplugin APPEND PROPERTY LINK_DEPENDS
    "${CMAKE_CURRENT_SOURCE_DIR}/cmake/tbbmplugin.map")
endif()

# ---------------------------------------------------------------------------
# install
#   pip / scikit-build-core: <site-packages>/tbbm/plugins/tbbmplugin.so
#   plain `cmake --install build --prefix P`: P/lib/tbbm/plugins/tbbmplugin.so
# ---------------------------------------------------------------------------
if(SKBUILD)
  set(_plugin_dest "tbbm/plugins")
else()
  include(GNUInstallDirs)
  set(_plugin_dest "${CMAKE_INSTALL_LIBDIR}/tbbm/plugins")
endif()
set(TBBM_PLUGIN_INSTALL_DIR "${_plugin_dest}" CACHE STRING
    "Install folder of tbbmplugin.so, relative to the install prefix")
install(TARGETS tbbmplugin LIBRARY DESTINATION "${TBBM_PLUGIN_INSTALL_DIR}")
