cmake_minimum_required(VERSION 3.25)
project(glyphcast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(GLYPHCAST_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(GLYPHCAST_TESTS "Build the tests" ON)
option(GLYPHCAST_SANITIZE "Build everything under ASan and UBSan; with clang also the libFuzzer targets (tests/sanitize.sh)" OFF)
if(GLYPHCAST_SANITIZE)
  # The project's own libraries are instrumented, not only the tests and the fuzz harnesses;
  # with clang they also carry libFuzzer's coverage hooks (the fuzz executables add
  # -fsanitize=fuzzer for libFuzzer's main). One build serves the sanitizer tests and the fuzzers.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()
option(GLYPHCAST_TSAN "Build everything under ThreadSanitizer (tests/tsan.sh; not with GLYPHCAST_SANITIZE)" OFF)
if(GLYPHCAST_TSAN)
  if(GLYPHCAST_SANITIZE)
    message(FATAL_ERROR "GLYPHCAST_TSAN and GLYPHCAST_SANITIZE exclude each other: ThreadSanitizer runs alone")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GlyphcastWarnings)

# Debian 12: OpenImageIO's CMake config is broken; pkg-config works for it,
# libepoxy and TurboJPEG.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
find_package(glm CONFIG REQUIRED)
find_package(Boost 1.81 REQUIRED CONFIG COMPONENTS json program_options)
find_package(Threads REQUIRED)
find_package(LibArchive 3 REQUIRED)  # movie archives (server/service/Tar)
find_package(ZLIB REQUIRED)          # gzip-compressed dumps (renderer/data/Compressed)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# Optional trajectory formats: AUTO reads each where its library is found (the "formats"
# profile of deploy/install-deps.sh installs them), ON requires it, OFF leaves it out.
set(GLYPHCAST_H5MD AUTO CACHE STRING "Read H5MD trajectories through libhdf5 (AUTO, ON, OFF)")
set(GLYPHCAST_NETCDF AUTO CACHE STRING "Read AMBER NetCDF trajectories through libnetcdf (AUTO, ON, OFF)")
foreach(format IN ITEMS H5MD NETCDF)
  set(package ${format})
  set(module netcdf)
  if(format STREQUAL "H5MD")
    set(package HDF5)
    set(module hdf5)
  endif()
  set(GLYPHCAST_HAVE_${format} OFF)
  if(NOT GLYPHCAST_${format} STREQUAL "OFF")
    pkg_check_modules(${package} IMPORTED_TARGET ${module})
    if(${package}_FOUND)
      set(GLYPHCAST_HAVE_${format} ON)
    elseif(GLYPHCAST_${format} STREQUAL "ON")
      message(FATAL_ERROR "GLYPHCAST_${format}=ON but ${module} was not found (deploy/install-deps.sh --profile formats)")
    endif()
  endif()
  message(STATUS "glyphcast: ${format} trajectories ${GLYPHCAST_HAVE_${format}}")
endforeach()

# MP4 movies (H.264 through libx264) for movie jobs: AUTO where libavformat, libavcodec and
# libswscale are found (deploy/install-deps.sh installs them; OpenImageIO pulls in their runtime).
set(GLYPHCAST_MP4 AUTO CACHE STRING "Write MP4 movies through libavformat/libavcodec (AUTO, ON, OFF)")
set(GLYPHCAST_HAVE_MP4 OFF)
if(NOT GLYPHCAST_MP4 STREQUAL "OFF")
  pkg_check_modules(LIBAV IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
  if(LIBAV_FOUND)
    set(GLYPHCAST_HAVE_MP4 ON)
  elseif(GLYPHCAST_MP4 STREQUAL "ON")
    message(FATAL_ERROR "GLYPHCAST_MP4=ON but libavformat/libavcodec/libswscale were not found (deploy/install-deps.sh)")
  endif()
endif()
message(STATUS "glyphcast: MP4 movies ${GLYPHCAST_HAVE_MP4}")
# libyuv's SIMD RGBA to full-range YUV 4:2:0 for the video stream (~0.5 ms at 1024 x 768
# against ~4 for a plain loop and swscale): used where found, a portable loop elsewhere.
find_path(LIBYUV_INCLUDE_DIR libyuv.h)
find_library(LIBYUV_LIBRARY yuv)
set(GLYPHCAST_HAVE_LIBYUV OFF)
if(LIBYUV_INCLUDE_DIR AND LIBYUV_LIBRARY)
  set(GLYPHCAST_HAVE_LIBYUV ON)
endif()
message(STATUS "glyphcast: libyuv ${GLYPHCAST_HAVE_LIBYUV}")

# Distributed rendering on MPI ranks with IceT's sort-last compositing (docs/DISTRIBUTED.md):
# AUTO where MPI and IceT are found (deploy/install-deps.sh --profile mpi: Debian's openmpi,
# paraview and paraview-dev, whose IceT headers sit under include/paraview-*/vtkicet), ON
# requires them, OFF leaves them out. The single-node build needs neither.
set(GLYPHCAST_MPI AUTO CACHE STRING "Render on MPI ranks with IceT compositing (AUTO, ON, OFF)")
set(GLYPHCAST_HAVE_MPI OFF)
if(NOT GLYPHCAST_MPI STREQUAL "OFF")
  # The C API from C++ (not MPI-2's removed C++ bindings).
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI QUIET COMPONENTS CXX)
  file(GLOB icet_hints /usr/include/paraview-*/vtkicet/src/include)
  find_path(ICET_INCLUDE_DIR IceT.h HINTS ${icet_hints})
  find_path(ICET_CONFIG_DIR IceTConfig.h HINTS ${icet_hints})
  find_library(ICET_CORE_LIBRARY NAMES IceTCore vtkIceTCore-pv5.11 vtkIceTCore-pv5.12 vtkIceTCore-pv5.10)
  find_library(ICET_MPI_LIBRARY NAMES IceTMPI vtkIceTMPI-pv5.11 vtkIceTMPI-pv5.12 vtkIceTMPI-pv5.10)
  if(MPI_CXX_FOUND AND ICET_INCLUDE_DIR AND ICET_CONFIG_DIR AND ICET_CORE_LIBRARY AND ICET_MPI_LIBRARY)
    set(GLYPHCAST_HAVE_MPI ON)
    find_program(GLYPHCAST_MPIEXEC NAMES mpirun mpiexec)
  elseif(GLYPHCAST_MPI STREQUAL "ON")
    message(FATAL_ERROR "GLYPHCAST_MPI=ON but MPI or IceT was not found (deploy/install-deps.sh --profile mpi)")
  endif()
endif()
message(STATUS "glyphcast: MPI ranks with IceT ${GLYPHCAST_HAVE_MPI}")

add_subdirectory(protocol)
add_subdirectory(renderer)
add_subdirectory(server)

if(GLYPHCAST_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
