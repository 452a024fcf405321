cmake_minimum_required(VERSION 3.20)
project(sphcast LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Two ways to LAMMPS' headers. By default the PyPI wheel (pip install "lammps[mpi]"): its
# CMake config points at a wrong prefix, so Python says where the headers and the MPICH
# wheel's mpi.h are. With -DSPHCAST_LAMMPS_DIR=... a site's LAMMPS (a source tree, or its
# installed headers) and the site's MPI (FindMPI: the mpicxx on PATH or -DMPI_CXX_COMPILER);
# the plugin is then loaded by that LAMMPS (docs/cluster.md).
set(SPHCAST_LAMMPS_DIR "" CACHE PATH
    "A site LAMMPS: its source tree, its src/ folder or its installed include/lammps (empty: the PyPI wheel)")
set(SPHCAST_LAMMPS_SIZES "smallbig" CACHE STRING
    "The integer sizes the site LAMMPS was built with (smallbig, bigbig or smallsmall; the wheel's: smallbig)")
set_property(CACHE SPHCAST_LAMMPS_SIZES PROPERTY STRINGS smallbig bigbig smallsmall)
if(NOT SPHCAST_LAMMPS_SIZES MATCHES "^(smallbig|bigbig|smallsmall)$")
  message(FATAL_ERROR "sphcast: SPHCAST_LAMMPS_SIZES=${SPHCAST_LAMMPS_SIZES}: write smallbig, bigbig or smallsmall")
endif()
string(TOUPPER "LAMMPS_${SPHCAST_LAMMPS_SIZES}" SPHCAST_LAMMPS_SIZES_DEF)

if(SPHCAST_LAMMPS_DIR)
  set(LAMMPS_INCLUDE_DIR "")
  foreach(_d "${SPHCAST_LAMMPS_DIR}/src" "${SPHCAST_LAMMPS_DIR}" "${SPHCAST_LAMMPS_DIR}/include/lammps")
    if(NOT LAMMPS_INCLUDE_DIR AND EXISTS "${_d}/pair.h" AND EXISTS "${_d}/lammps.h")
      set(LAMMPS_INCLUDE_DIR "${_d}")
    endif()
  endforeach()
  if(NOT LAMMPS_INCLUDE_DIR)
    message(FATAL_ERROR "sphcast: SPHCAST_LAMMPS_DIR=${SPHCAST_LAMMPS_DIR} holds no LAMMPS headers "
                        "(pair.h and lammps.h in it, in its src/ or in its include/lammps)")
  endif()
  set(LAMMPS_SITE_VERSION "of unknown version (no version.h)")
  if(EXISTS "${LAMMPS_INCLUDE_DIR}/version.h")
    file(STRINGS "${LAMMPS_INCLUDE_DIR}/version.h" _sphcast_v REGEX "LAMMPS_VERSION")
    string(REGEX REPLACE ".*\"(.*)\".*" "\\1" LAMMPS_SITE_VERSION "${_sphcast_v}")
  endif()
  if(NOT LAMMPS_SITE_VERSION MATCHES "Jul 2025")
    message(WARNING "sphcast: written for LAMMPS 22 Jul 2025 (and its updates); ${LAMMPS_INCLUDE_DIR} "
                    "is ${LAMMPS_SITE_VERSION}: the plugin interface may differ")
  endif()
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(MPI_INCLUDE_DIR "${MPI_CXX_INCLUDE_DIRS}")
  message(STATUS "sphcast: site LAMMPS ${LAMMPS_SITE_VERSION} headers ${LAMMPS_INCLUDE_DIR} (${SPHCAST_LAMMPS_SIZES})")
  message(STATUS "sphcast: MPI headers ${MPI_INCLUDE_DIR}")
  find_package(Python3 COMPONENTS Interpreter)    # only for the cmeel-eigen fallback
else()
set(SPHCAST_LAMMPS_SIZES_DEF LAMMPS_SMALLBIG)    # the wheel's
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# The LAMMPS wheel's CMake config points at a wrong prefix: ask Python where things are.
# Under pip's build isolation the wheels sit in the build environment, so the same
# interpreter that runs the build finds them.
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c [=[
import os, importlib.metadata as md, lammps
inc = os.path.join(os.path.dirname(lammps.__file__), "include", "lammps")
mpi = ""
for f in md.files("mpich") or []:
    if str(f).endswith("include/mpi.h"):
        mpi = os.path.dirname(str(f.locate())); break
print(inc + ";" + mpi + ";" + md.version("lammps"))
]=]
  OUTPUT_VARIABLE _sphcast_found OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _sphcast_rc)
if(NOT _sphcast_rc EQUAL 0)
  message(FATAL_ERROR "sphcast: cannot import the lammps Python package (pip install 'lammps[mpi]')")
endif()
list(GET _sphcast_found 0 LAMMPS_INCLUDE_DIR)
list(GET _sphcast_found 1 MPI_INCLUDE_DIR)
list(GET _sphcast_found 2 LAMMPS_WHEEL_VERSION)
if(NOT EXISTS "${LAMMPS_INCLUDE_DIR}/pair.h")
  message(FATAL_ERROR "sphcast: LAMMPS headers not found in ${LAMMPS_INCLUDE_DIR}")
endif()
if(NOT EXISTS "${MPI_INCLUDE_DIR}/mpi.h")
  message(FATAL_ERROR "sphcast: mpi.h of the mpich wheel not found (pip install mpich)")
endif()
if(NOT LAMMPS_WHEEL_VERSION MATCHES "^2025\\.7\\.22")
  message(FATAL_ERROR "sphcast: built for the LAMMPS 2025.7.22 series, found ${LAMMPS_WHEEL_VERSION}")
endif()
message(STATUS "sphcast: LAMMPS ${LAMMPS_WHEEL_VERSION} headers ${LAMMPS_INCLUDE_DIR}")
message(STATUS "sphcast: MPI headers ${MPI_INCLUDE_DIR}")
endif()

# Eigen: the system's Eigen3 when found, else the cmeel-eigen wheel.
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT TARGET Eigen3::Eigen)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c [=[
import os, importlib.metadata as md
for f in md.files("cmeel-eigen") or []:
    if str(f).endswith("eigen3/Eigen/Core"):
        print(os.path.dirname(os.path.dirname(str(f.locate())))); break
]=]
    OUTPUT_VARIABLE EIGEN3_INCLUDE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT EXISTS "${EIGEN3_INCLUDE_DIR}/Eigen/Core")
    message(FATAL_ERROR "sphcast: Eigen3 not found (apt install libeigen3-dev or pip install cmeel-eigen)")
  endif()
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${EIGEN3_INCLUDE_DIR}")
endif()

# The plugin: undefined LAMMPS and MPI symbols resolve against the loading process
# (lmp or the lammps Python module), so the plugin links to neither.
file(GLOB SPHCAST_SOURCES CONFIGURE_DEPENDS plugin/*.cpp)
list(FILTER SPHCAST_SOURCES EXCLUDE REGEX "sphcast_capi\\.cpp$")
add_library(sphcastplugin MODULE ${SPHCAST_SOURCES})
target_include_directories(sphcastplugin PRIVATE plugin "${LAMMPS_INCLUDE_DIR}" "${MPI_INCLUDE_DIR}")
target_compile_definitions(sphcastplugin PRIVATE ${SPHCAST_LAMMPS_SIZES_DEF} LMP_PLUGIN)
target_link_libraries(sphcastplugin PRIVATE Eigen3::Eigen)
# -fno-math-errno and -fno-trapping-math let the pair terms vectorise (sqrt, selects) without
# changing a value; -ffp-contract=off keeps a*b+c unfused, so every ISA gives the same bits.
target_compile_options(sphcastplugin PRIVATE -O3 -fno-math-errno -fno-trapping-math -ffp-contract=off -Wall -Wextra -Wno-unused-parameter)
# -march=native: for a build from source on the machine that runs it (not for wheels, which
# travel); on AVX-512VL CPUs it also enables the intrinsics pass of the pair loop.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native SPHCAST_HAVE_MARCH_NATIVE)
if(SPHCAST_HAVE_MARCH_NATIVE AND NOT DEFINED SKBUILD_PLATLIB_DIR)
  set(_sphcast_native_default ON)
else()
  set(_sphcast_native_default OFF)
endif()
option(SPHCAST_NATIVE "Compile the plugin for this machine's CPU (-march=native)" ${_sphcast_native_default})
if(SPHCAST_NATIVE)
  target_compile_options(sphcastplugin PRIVATE -march=native)
endif()
message(STATUS "sphcast: SPHCAST_NATIVE=${SPHCAST_NATIVE}")
# Only the base policies in the pair loop (cubic, laminar, Molteni, Adami walls, no shifting,
# no corrections): the reference build of docs/performance.md's zero-cost check
option(SPHCAST_BASE_ONLY "Compile pair sphcast with the base policies only (benchmark reference)" OFF)
if(SPHCAST_BASE_ONLY)
  target_compile_definitions(sphcastplugin PRIVATE SPHCAST_BASE_ONLY)
endif()
set_target_properties(sphcastplugin PROPERTIES PREFIX "")

# Header-only physics (kernels, EOS, terms) behind a C ABI, for tests through ctypes.
add_library(sphcast_physics SHARED plugin/sphcast_capi.cpp)
target_include_directories(sphcast_physics PRIVATE plugin)
target_compile_options(sphcast_physics PRIVATE -O2 -Wall -Wextra)

if(DEFINED SKBUILD_PLATLIB_DIR)
  install(TARGETS sphcastplugin sphcast_physics LIBRARY DESTINATION sphcast/lib)
else()
  install(TARGETS sphcastplugin sphcast_physics LIBRARY DESTINATION lib)
endif()

# The shipped decks travel with the Python package, so tools find them from any folder.
if(DEFINED SKBUILD_PLATLIB_DIR)
  install(DIRECTORY inputs/ DESTINATION sphcast/inputs)
endif()
