# protocol: value types shared by server and clients. No GL, no networking.
add_library(glyphcast_protocol STATIC
  Box3.h
  Clip.h
  Clip.cpp
  TypeLook.h
  TypeLook.cpp
  Camera.h
  Camera.cpp
  CameraJson.h
  CameraJson.cpp
  CameraPath.h
  CameraPath.cpp
  Errors.h
  Errors.cpp
  FrameHeader.h
  FrameHeader.cpp
  Messages.h
  Messages.cpp
  RenderOptions.h
  RenderOptions.cpp
  JsonValues.h
  JsonValues.cpp
)
target_include_directories(glyphcast_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glyphcast_protocol PUBLIC glm::glm PRIVATE Boost::json)
glyphcast_warnings(glyphcast_protocol)
