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

add_subdirectory(protocol)
add_subdirectory(renderer)
add_subdirectory(server)

if(GLYPHCAST_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
