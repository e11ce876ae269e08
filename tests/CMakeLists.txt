find_package(GTest REQUIRED)
include(GoogleTest)

# Test helpers: temp dirs, image comparison with actual/expected/diff images on failure.
add_library(glyphcast_test_support STATIC support/TestSupport.h support/TestSupport.cpp support/GlSuite.h support/ServiceViewer.h)
target_link_libraries(glyphcast_test_support PUBLIC glyphcast_encode GTest::gtest)
glyphcast_warnings(glyphcast_test_support)

function(glyphcast_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE glyphcast_test_support GTest::gtest_main)
  glyphcast_warnings(${name})
  # Discovery runs at test time so a build without a working EGL still configures. Its
  # timeout is generous: a first start from a cold disk once took 47 s to load data_tests'
  # libraries (HDF5, netCDF) where the default allows 5.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120
                       PROPERTIES ENVIRONMENT "GLYPHCAST_TEST_OUTPUT=${CMAKE_BINARY_DIR}/test-output")
endfunction()

# GL-free: protocol and data.
glyphcast_test(protocol_tests protocol/CameraTest.cpp protocol/CameraPathTest.cpp protocol/MessagesTest.cpp)
target_link_libraries(protocol_tests PRIVATE glyphcast_protocol)

glyphcast_test(data_tests
  renderer/CellGridTest.cpp
  renderer/CompressedTest.cpp
  renderer/DcdTest.cpp
  renderer/LammpsTest.cpp
  renderer/LoaderTestUtil.h
  renderer/MmpldTest.cpp
  renderer/PartitionTest.cpp
  renderer/QuantizeTest.cpp
  renderer/RayCasterTest.cpp
  renderer/RaySphereTest.cpp
  renderer/SharesTest.cpp
  renderer/ImageMetricsTest.cpp
  renderer/SyntheticTest.cpp
  renderer/TextFormatsTest.cpp
)
target_link_libraries(data_tests PRIVATE glyphcast_data glyphcast_dist_parts glyphcast_reference glyphcast_view glyphcast_cpu ZLIB::ZLIB PkgConfig::ZSTD)
# Debian's lammps (deploy/install-deps.sh --profile formats) writes the real compressed dumps
# the loaders are checked against; without it those tests are not built.
find_program(GLYPHCAST_LAMMPS lmp)
if(GLYPHCAST_LAMMPS)
  target_compile_definitions(data_tests PRIVATE GLYPHCAST_LAMMPS_EXE="${GLYPHCAST_LAMMPS}")
endif()
# H5MD and NetCDF test files are written by Debian's python3-h5py and python3-netcdf4 (the same
# profile); Debian's own python, not one earlier on PATH that lacks them.
set(GLYPHCAST_SYSTEM_PYTHON /usr/bin/python3)
function(glyphcast_python_has module result)
  set(${result} OFF PARENT_SCOPE)
  if(EXISTS ${GLYPHCAST_SYSTEM_PYTHON})
    execute_process(COMMAND ${GLYPHCAST_SYSTEM_PYTHON} -c "import ${module}" RESULT_VARIABLE missing OUTPUT_QUIET ERROR_QUIET)
    if(missing EQUAL 0)
      set(${result} ON PARENT_SCOPE)
    endif()
  endif()
endfunction()
target_compile_definitions(data_tests PRIVATE GLYPHCAST_PYTHON="${GLYPHCAST_SYSTEM_PYTHON}"
                                              GLYPHCAST_TRAJECTORY_WRITER="${CMAKE_CURRENT_SOURCE_DIR}/renderer/write_trajectories.py")
foreach(loader IN ITEMS "H5MD;h5py;H5md;libhdf5" "NETCDF;netCDF4;AmberNetcdf;libnetcdf")
  list(GET loader 0 format)
  list(GET loader 1 module)
  list(GET loader 2 test)
  list(GET loader 3 library)
  glyphcast_python_has(${module} have_module)
  if(GLYPHCAST_HAVE_${format} AND have_module)
    target_sources(data_tests PRIVATE renderer/${test}Test.cpp)
  else()
    message(STATUS "glyphcast: ${format} loader tests need ${library} and python3-${module} (deploy/install-deps.sh --profile formats)")
  endif()
endforeach()

# GL: need an EGL context (llvmpipe is enough).
glyphcast_test(gl_tests renderer/CullingGLTest.cpp renderer/CpuEngineGLTest.cpp renderer/HardCasesGLTest.cpp renderer/SphereGLTest.cpp renderer/ColourGLTest.cpp
                      renderer/ClipGLTest.cpp renderer/AoGLTest.cpp renderer/LookGLTest.cpp)
target_link_libraries(gl_tests PRIVATE glyphcast_renderer glyphcast_reference Boost::json)
# The same image suites on the CPU renderer (GLYPHCAST_TEST_RENDERER=cpu, tests/support/GlSuite.h):
# ctest's "cpu." tests, label cpu. Both engines must draw the same pictures.
# CullingGL compares the GL path's culling modes with each other (CpuEngineGL compares the engines).
gtest_discover_tests(gl_tests TEST_PREFIX "cpu." TEST_LIST gl_tests_cpu DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120 TEST_FILTER "-CullingGL.*:CpuEngineGL.*"
                     PROPERTIES ENVIRONMENT "GLYPHCAST_TEST_OUTPUT=${CMAKE_BINARY_DIR}/test-output/cpu"
                                ENVIRONMENT_MODIFICATION "GLYPHCAST_TEST_RENDERER=set:cpu" LABELS cpu)

# The load-test and soak clients the server tests drive it with: built here, or another build's
# (GLYPHCAST_CLIENT_TOOLS_DIR, server/CMakeLists.txt).
if(GLYPHCAST_CLIENT_TOOLS_DIR)
  set(glyphcast_loadtest_exe "${GLYPHCAST_CLIENT_TOOLS_DIR}/glyphcast-loadtest")
  set(glyphcast_soak_exe "${GLYPHCAST_CLIENT_TOOLS_DIR}/glyphcast-soak")
  set(glyphcast_client_targets)
else()
  set(glyphcast_loadtest_exe "$<TARGET_FILE:glyphcast-loadtest>")
  set(glyphcast_soak_exe "$<TARGET_FILE:glyphcast-soak>")
  set(glyphcast_client_targets glyphcast-loadtest glyphcast-soak)
endif()

# Rendering on MPI ranks (docs/DISTRIBUTED.md): glyphcast-render under mpirun against one
# process. Only where the MPI build is on (deploy/install-deps.sh --profile mpi).
if(GLYPHCAST_HAVE_MPI AND GLYPHCAST_MPIEXEC)
  glyphcast_test(dist_tests dist/RanksTest.cpp)
  target_compile_definitions(dist_tests PRIVATE GLYPHCAST_RENDER_EXE="$<TARGET_FILE:glyphcast-render>" GLYPHCAST_MPIEXEC="${GLYPHCAST_MPIEXEC}"
                                                GLYPHCAST_SERVER_EXE="$<TARGET_FILE:glyphcast-server>" GLYPHCAST_LOADTEST_EXE="${glyphcast_loadtest_exe}"
                                                GLYPHCAST_PYTHON="${GLYPHCAST_SYSTEM_PYTHON}" GLYPHCAST_WS_PICK="${CMAKE_CURRENT_SOURCE_DIR}/dist/ws_pick.py"
                                                GLYPHCAST_BENCH_EXE="$<TARGET_FILE:glyphcast-bench>")
  target_link_libraries(dist_tests PRIVATE Boost::json)
  add_dependencies(dist_tests glyphcast-render glyphcast-server glyphcast-bench ${glyphcast_client_targets})
endif()

glyphcast_test(cli_tests server/RenderCliTest.cpp server/CommandLineTest.cpp)
target_link_libraries(cli_tests PRIVATE glyphcast_data glyphcast_cli Boost::json)
target_compile_definitions(cli_tests PRIVATE GLYPHCAST_RENDER_EXE="$<TARGET_FILE:glyphcast-render>"
                                             GLYPHCAST_BENCH_EXE="$<TARGET_FILE:glyphcast-bench>")
add_dependencies(cli_tests glyphcast-render glyphcast-bench)

# Every shader file through glslang, as MegaMol's CI does, when glslangValidator is installed.
find_program(GLSLANG_VALIDATOR glslangValidator)
if(GLSLANG_VALIDATOR)
  add_test(NAME shaders.glslang
           COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/renderer/shaders
                   -DWORK_DIR=${CMAKE_BINARY_DIR}/glslang -P ${PROJECT_SOURCE_DIR}/tests/CheckShaders.cmake)
endif()

# Benchmarks: built with the tests, never run by ctest (speed targets are measured, not asserted).
find_package(benchmark REQUIRED)
add_executable(glyphcast-bench-data benchmarks/DataBench.cpp)
target_link_libraries(glyphcast-bench-data PRIVATE glyphcast_data benchmark::benchmark ZLIB::ZLIB PkgConfig::ZSTD)
glyphcast_warnings(glyphcast-bench-data)

# libFuzzer targets for every parser of outside input, in the sanitizer build with clang (the
# libraries they call are instrumented too). Seeds in fuzz/corpus/<target>; tests/fuzz/run.sh
# runs each for a while; tests/sanitize.sh builds, tests and fuzzes.
if(GLYPHCAST_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  function(glyphcast_fuzz name source)
    add_executable(${name} ${source})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE ${ARGN})
  endfunction()
  glyphcast_fuzz(fuzz-client-message fuzz/ClientMessageFuzz.cpp glyphcast_protocol)
  glyphcast_fuzz(fuzz-camera-path fuzz/CameraPathFuzz.cpp glyphcast_protocol)
  glyphcast_fuzz(fuzz-loaders fuzz/LoaderFuzz.cpp glyphcast_data)
  glyphcast_fuzz(fuzz-follow fuzz/FollowFuzz.cpp glyphcast_data)
  glyphcast_fuzz(fuzz-api-requests fuzz/ApiRequestFuzz.cpp glyphcast_service)
  glyphcast_fuzz(fuzz-http-text fuzz/HttpTextFuzz.cpp glyphcast_net)
  glyphcast_fuzz(fuzz-tar fuzz/TarFuzz.cpp glyphcast_service)
elseif(GLYPHCAST_SANITIZE)
  message(WARNING "the libFuzzer targets need clang; this sanitizer build has none")
endif()

# The render service's GL-free parts (settings, statistics, frame messages), on their own.
glyphcast_test(service_tests service/ServicePartsTest.cpp service/ApiRequestsTest.cpp service/TarTest.cpp server/MovieWriterTest.cpp
               server/VideoEncoderTest.cpp service/BookmarksTest.cpp service/StreamBudgetTest.cpp)
target_link_libraries(service_tests PRIVATE glyphcast_service glyphcast_encode glyphcast_reference LibArchive::LibArchive)

# The service's GL parts without the network: the timestep cache and movie jobs (llvmpipe).
glyphcast_test(service_gl_tests service/ServiceGLTest.cpp service/TimestepCacheTest.cpp service/PlaybackTest.cpp service/PickTest.cpp
               service/VideoTest.cpp service/FidelityTest.cpp)
target_link_libraries(service_gl_tests PRIVATE glyphcast_service glyphcast_encode glyphcast_reference)

# The Slurm script keeps the token out of the job's output (a stub srun stands in for the server).
add_test(NAME deploy.SlurmKeepsTheTokenPrivate
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/slurm_token_test.sh ${PROJECT_SOURCE_DIR}/deploy/slurm/glyphcast.sbatch)

# The multi-node script for MPI ranks, dry (bash -n, then stub srun and scontrol).
add_test(NAME deploy.SlurmRanksStartsEveryRankAndTunnelsToTheFirstNode
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/slurm_ranks_test.sh ${PROJECT_SOURCE_DIR}/deploy/slurm/glyphcast-ranks.sbatch)

# The systemd unit's jobs folder is writable under its ProtectSystem=strict.
add_test(NAME deploy.SystemdJobsFolderIsWritable
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/systemd_unit_test.sh ${PROJECT_SOURCE_DIR}/deploy/systemd/glyphcast.service)

# The network layer's Beast-free parts (request text, access checks, static files).
glyphcast_test(net_tests server/NetPartsTest.cpp)
target_link_libraries(net_tests PRIVATE glyphcast_net)

# The server in-process, driven by Beast clients (one more Beast translation unit).
glyphcast_test(server_tests server/ServerTest.cpp)
target_link_libraries(server_tests PRIVATE glyphcast_net glyphcast_service glyphcast_encode)
target_compile_definitions(server_tests PRIVATE GLYPHCAST_RENDER_EXE="$<TARGET_FILE:glyphcast-render>"
                                                GLYPHCAST_LOADTEST_EXE="${glyphcast_loadtest_exe}"
                                                GLYPHCAST_SOAK_EXE="${glyphcast_soak_exe}"
                                                GLYPHCAST_WEB_ROOT="${PROJECT_SOURCE_DIR}/web_client"
                                                $<$<BOOL:${GLYPHCAST_SANITIZE}>:GLYPHCAST_SANITIZE>)  # one test cannot run under UBSan
add_dependencies(server_tests glyphcast-render ${glyphcast_client_targets})

# The page in headless Chromium (playwright-core from npm, Debian's chromium), when both are
# installed: deploy/test.sh installs them.
find_program(NODE_EXECUTABLE node)
find_program(CHROMIUM_EXECUTABLE chromium)
if(NODE_EXECUTABLE AND CHROMIUM_EXECUTABLE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/node_modules/playwright-core)
  set(browser_tests page timeline colour pick clip shade bookmarks video)
  if(GLYPHCAST_HAVE_MP4)
    list(APPEND browser_tests movie)  # the MP4 the page's movie job makes
  endif()
  foreach(name IN LISTS browser_tests)
    add_test(NAME browser.${name}
             COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/${name}.test.mjs $<TARGET_FILE:glyphcast-server> ${CMAKE_BINARY_DIR}/test-output)
    set_tests_properties(browser.${name} PROPERTIES ENVIRONMENT "CHROMIUM=${CHROMIUM_EXECUTABLE}" TIMEOUT 300)
  endforeach()
else()
  message(STATUS "browser test off: needs node, chromium and tests/browser/node_modules (npm ci in tests/browser)")
endif()
