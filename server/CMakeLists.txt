# server/encode: image files, frame and video encoders, movies. No networking here.
add_library(glyphcast_encode STATIC
  encode/FrameEncoder.h
  encode/FrameEncoder.cpp
  encode/ImageFile.h
  encode/ImageFile.cpp
  encode/MovieWriter.h
  encode/MovieWriter.cpp
  encode/VideoEncoder.h
  encode/VideoEncoder.cpp
  encode/Libav.h
)
target_include_directories(glyphcast_encode PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glyphcast_encode PUBLIC glyphcast_view PRIVATE PkgConfig::OIIO PkgConfig::TURBOJPEG)
if(GLYPHCAST_HAVE_MP4)
  target_compile_definitions(glyphcast_encode PRIVATE GLYPHCAST_HAVE_MP4)
  target_link_libraries(glyphcast_encode PRIVATE PkgConfig::LIBAV)
endif()
if(GLYPHCAST_HAVE_LIBYUV)
  target_compile_definitions(glyphcast_encode PRIVATE GLYPHCAST_HAVE_LIBYUV)
  target_include_directories(glyphcast_encode PRIVATE ${LIBYUV_INCLUDE_DIR})
  target_link_libraries(glyphcast_encode PRIVATE ${LIBYUV_LIBRARY})
endif()
glyphcast_warnings(glyphcast_encode)

# server/service: the render thread that serves every session, and movie jobs (GL, no networking).
add_library(glyphcast_service STATIC
  service/RenderService.h
  service/RenderService.cpp
  service/RenderServiceStills.cpp
  service/RenderState.h
  service/Scheduler.h
  service/Scheduler.cpp
  service/SessionSettings.h
  service/SessionSettings.cpp
  service/TimestepCache.h
  service/TimestepCache.cpp
  service/RendererPool.h
  service/RendererPool.cpp
  service/FrameMessage.h
  service/FrameMessage.cpp
  service/ServiceStats.h
  service/ServiceStats.cpp
  service/StreamBudget.h
  service/StreamBudget.cpp
  service/Jobs.h
  service/Jobs.cpp
  service/JobInternals.h
  service/JobWorker.cpp
  service/ApiRequests.h
  service/ApiRequests.cpp
  service/Tar.h
  service/Tar.cpp
  service/Bookmarks.h
  service/Bookmarks.cpp
)
target_include_directories(glyphcast_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glyphcast_service PUBLIC glyphcast_protocol glyphcast_renderer glyphcast_encode PRIVATE Boost::json LibArchive::LibArchive)
glyphcast_warnings(glyphcast_service)

# Every tool's command line (tools/CommandLine.h).
add_library(glyphcast_cli STATIC tools/CommandLine.h tools/CommandLine.cpp)
target_include_directories(glyphcast_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glyphcast_cli PUBLIC Boost::program_options)
glyphcast_warnings(glyphcast_cli)

add_executable(glyphcast-render tools/RenderMain.cpp tools/RenderPath.h tools/RenderPath.cpp tools/Median.h tools/HugePages.h tools/FrameStatsReport.h
                                tools/PeakMemory.h)
target_link_libraries(glyphcast-render PRIVATE glyphcast_encode glyphcast_renderer glyphcast_protocol glyphcast_cli Boost::json)
glyphcast_warnings(glyphcast-render)
if(GLYPHCAST_HAVE_MPI)
  target_link_libraries(glyphcast-render PRIVATE glyphcast_dist)
endif()

add_executable(glyphcast-bench tools/BenchMain.cpp tools/Bench.h tools/Accuracy.h tools/AccuracyBench.cpp tools/AccuracyAcross.cpp tools/MemoryBench.cpp tools/TrajectoryWriter.cpp tools/TimestepBench.cpp
               tools/InteractBench.cpp tools/Median.h)
target_link_libraries(glyphcast-bench PRIVATE glyphcast_service glyphcast_renderer glyphcast_reference glyphcast_encode glyphcast_protocol glyphcast_cli)
glyphcast_warnings(glyphcast-bench)

# server/net: Boost.Beast HTTP + WebSocket. Beast is compiled once (BeastSrc.cpp) and used in
# three translation units only (HttpServer, HttpSession, WsSession: each costs ~30 s and 1.6 GB
# to compile); the routes, static files, access checks and request text are Beast-free.
find_package(Threads REQUIRED)
add_library(glyphcast_net STATIC
  net/BeastSrc.cpp
  net/HttpServer.h
  net/HttpServer.cpp
  net/ServerImpl.h
  net/HttpSession.cpp
  net/WsSession.cpp
  net/HttpText.h
  net/HttpText.cpp
  net/Access.h
  net/Access.cpp
  net/Reply.h
  net/Reply.cpp
  net/ApiRoutes.h
  net/ApiRoutes.cpp
  net/StaticFiles.h
  net/StaticFiles.cpp
)
target_include_directories(glyphcast_net PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(glyphcast_net PUBLIC BOOST_BEAST_SEPARATE_COMPILATION BOOST_ASIO_SEPARATE_COMPILATION BOOST_ASIO_NO_DEPRECATED)
target_link_libraries(glyphcast_net PUBLIC glyphcast_service Boost::headers Boost::json Threads::Threads)
glyphcast_warnings(glyphcast_net)

add_executable(glyphcast-server ServerMain.cpp tools/ServerBanner.h)
target_link_libraries(glyphcast-server PRIVATE glyphcast_net glyphcast_service glyphcast_cli)
target_compile_definitions(glyphcast-server PRIVATE GLYPHCAST_WEB_ROOT="${PROJECT_SOURCE_DIR}/web_client")
glyphcast_warnings(glyphcast-server)
# On MPI ranks (docs/DISTRIBUTED.md): rank 0 serves and draws through the other ranks.
if(GLYPHCAST_HAVE_MPI)
  add_library(glyphcast_ranks STATIC ranks/RankServer.h ranks/RankServer.cpp ranks/ShareLoads.h ranks/ShareLoads.cpp)
  target_link_libraries(glyphcast_ranks PUBLIC glyphcast_service glyphcast_dist PRIVATE Boost::json)
  glyphcast_warnings(glyphcast_ranks)
  target_link_libraries(glyphcast-server PRIVATE glyphcast_ranks)
endif()

# The load-test tool: Beast WebSocket clients (its own translation unit, like the server's).
add_executable(glyphcast-loadtest tools/LoadTestMain.cpp tools/LoadClient.h tools/LoadClient.cpp tools/WsUrl.h)
target_link_libraries(glyphcast-loadtest PRIVATE glyphcast_net glyphcast_protocol glyphcast_cli)
glyphcast_warnings(glyphcast-loadtest)

# The fault soak: clients that view, switch, misbehave and vanish (SoakClient: its Beast clients).
add_executable(glyphcast-soak tools/SoakMain.cpp tools/Soak.h tools/SoakClient.cpp tools/WsUrl.h)
target_link_libraries(glyphcast-soak PRIVATE glyphcast_net glyphcast_protocol glyphcast_cli)
glyphcast_warnings(glyphcast-soak)

# The tests may take these two clients from another build instead (tests/sanitize.sh: the g++
# one): they drive the server under test, which is what the sanitizers watch there, and under
# ASan they are the two slowest translation units to compile (~55 s each on CI's machine).
set(GLYPHCAST_CLIENT_TOOLS_DIR "" CACHE PATH "tests take glyphcast-loadtest and glyphcast-soak from this folder, not building them")
if(GLYPHCAST_CLIENT_TOOLS_DIR)
  set_target_properties(glyphcast-loadtest glyphcast-soak PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
