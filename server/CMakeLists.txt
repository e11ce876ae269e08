# server/encode: image files and (later) frame encoders. No networking here.
add_library(glyphcast_encode STATIC
  encode/ImageFile.h
  encode/ImageFile.cpp
)
target_include_directories(glyphcast_encode PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glyphcast_encode PUBLIC glyphcast_renderer PRIVATE PkgConfig::OIIO)
glyphcast_warnings(glyphcast_encode)

add_executable(glyphcast-render tools/RenderMain.cpp)
target_link_libraries(glyphcast-render PRIVATE glyphcast_encode glyphcast_renderer glyphcast_protocol)
glyphcast_warnings(glyphcast-render)

add_executable(glyphcast-bench tools/BenchMain.cpp)
target_link_libraries(glyphcast-bench PRIVATE glyphcast_renderer glyphcast_protocol)
glyphcast_warnings(glyphcast-bench)
