#!/usr/bin/env bash
# Installs the Debian 12 packages that glyphcast's build, tests and tools need.
# Idempotent: safe to run again; run as root (or with sudo) on a fresh Debian 12 machine.
#   install-deps.sh                    what the build, the tests and the tools need
#   install-deps.sh --profile sanitize also clang with its sanitizer and libFuzzer runtimes and
#                                      llvm-symbolizer (tests/sanitize.sh)
#   install-deps.sh --profile formats  also libhdf5 and libnetcdf (H5MD and AMBER NetCDF
#                                      trajectories, found by CMake when present), and what the
#                                      loader tests write real files with: Debian's lammps,
#                                      python3-h5py, python3-netcdf4 (deploy/test.sh)
#   install-deps.sh --profile mpi      also Open MPI and IceT (Debian's paraview and paraview-dev:
#                                      ~150 packages, 0.9 GB) for rendering on MPI ranks
#                                      (docs/DISTRIBUTED.md); never python3-paraview, which
#                                      conflicts with libboost1.81-dev
# Profiles add up: --profile formats --profile mpi installs both.
set -euo pipefail

profiles=()
while [ $# -gt 0 ]; do
  case "$1" in
    --profile) profiles+=("${2:?--profile needs a name: sanitize, formats or mpi}"); shift 2 ;;
    *) echo "usage: install-deps.sh [--profile sanitize|formats|mpi]..." >&2; exit 2 ;;
  esac
done

packages=(
  # toolchain
  cmake ninja-build g++ pkg-config ccache git ca-certificates
  # headless OpenGL 4.5 through EGL (Mesa llvmpipe without a GPU)
  libegl-dev libgl-dev libopengl-dev libepoxy-dev libegl-mesa0 libgl1-mesa-dri
  # math, images, compression
  libglm-dev libopenimageio-dev libturbojpeg0-dev
  # movie archives (tar) and MP4 movies (H.264: OpenImageIO already pulls in their runtime);
  # gzip and zstd dumps
  libarchive-dev libavformat-dev libavcodec-dev libswscale-dev libavutil-dev zlib1g-dev libzstd-dev
  # the video stream's colour conversion (SIMD RGBA to YUV)
  libyuv-dev
  # networking, JSON and command lines (Boost 1.81, not the 1.74 default)
  libboost1.81-dev libboost-json1.81-dev libboost-program-options1.81-dev
  # tests and benchmarks
  libgtest-dev libbenchmark-dev
  # shader validation (glslangValidator)
  glslang-tools
  # the browser test: Debian's chromium, driven by playwright-core from npm
  chromium
)
# Node and npm from Debian unless a node with npm is already there (a NodeSource nodejs
# bundles npm, and Debian's npm package would conflict with it).
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

for profile in "${profiles[@]}"; do
case "$profile" in
  # ASan, UBSan and libFuzzer come with clang's runtime package; llvm brings llvm-symbolizer for
  # the reports' stack traces.
  sanitize) packages+=(clang libclang-rt-14-dev llvm) ;;
  # libhdf5 and libnetcdf are heavy (~60 MB with their dependencies): the server reads H5MD and
  # NetCDF only where they are installed. python3-h5py/-netcdf4 and lammps write the test files.
  formats) packages+=(libhdf5-dev libnetcdf-dev python3-h5py python3-netcdf4 lammps) ;;
  # IceT's headers come with paraview-dev (include/paraview-5.11/vtkicet), its libraries with
  # paraview (libvtkIceTCore/MPI-pv5.11); CMake finds them and builds the MPI tools and tests.
  mpi) packages+=(libopenmpi-dev openmpi-bin paraview paraview-dev) ;;
  *) echo "install-deps: unknown profile $profile (known: sanitize, formats, mpi)" >&2; exit 2 ;;
esac
done

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present (${profiles[*]:-base})"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
