# renderer/data: particle data, loaders and generators. No GL: tools and tests use it without
# a context (MegaMol's moldyn vs moldyn_gl split).
add_library(glyphcast_data STATIC
  data/CellGrid.h
  data/CellGrid.cpp
  data/DataError.h
  data/Elements.h
  data/Elements.cpp
  data/LammpsDump.h
  data/LammpsDump.cpp
  data/MappedFile.h
  data/MappedFile.cpp
  data/Mmpld.h
  data/Mmpld.cpp
  data/ParticleSet.h
  data/ParticleSet.cpp
  data/ParticleSource.h
  data/ParticleSource.cpp
  data/Synthetic.h
  data/Synthetic.cpp
  data/TextFormats.h
  data/TextFormats.cpp
  data/TextScan.h
)
target_link_libraries(glyphcast_data PUBLIC glyphcast_protocol glm::glm)
glyphcast_warnings(glyphcast_data)

# Shaders are embedded into the binary at build time; editing one rebuilds.
set(GLYPHCAST_SHADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/sphere.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/sphere.frag
)
set(GLYPHCAST_SHADERS ${GLYPHCAST_SHADERS} PARENT_SCOPE)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedShaders.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded} -DNAMESPACE=glyphcast::gl -DFUNCTION=embeddedShaderTable
          "-DINPUTS=${GLYPHCAST_SHADERS}" -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${GLYPHCAST_SHADERS} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding shaders"
  VERBATIM)

# renderer: GL-free view math, and the GL renderer itself (EGL context, passes).
add_library(glyphcast_renderer STATIC
  CellCulling.h
  CellCulling.cpp
  Image.h
  ShadingModel.h
  ViewParams.h
  ViewParams.cpp
  gl/EglContext.h
  gl/EglContext.cpp
  gl/GlError.h
  gl/GlObjects.h
  gl/GlyphPass.h
  gl/GlyphPass.cpp
  gl/GpuParticles.h
  gl/GpuParticles.cpp
  gl/RenderTarget.h
  gl/RenderTarget.cpp
  gl/ShaderProgram.h
  gl/ShaderProgram.cpp
  gl/SphereRenderer.h
  gl/SphereRenderer.cpp
  ${embedded}
)
target_link_libraries(glyphcast_renderer PUBLIC glyphcast_data glyphcast_protocol PkgConfig::EPOXY glm::glm)
glyphcast_warnings(glyphcast_renderer)

# renderer/reference: a double-precision CPU ray caster with the same camera and shading, the
# yardstick for the GL images. No GL.
add_library(glyphcast_reference STATIC
  reference/CpuRaycaster.h
  reference/CpuRaycaster.cpp
  reference/RaySphere.h
)
target_link_libraries(glyphcast_reference PUBLIC glyphcast_data glyphcast_protocol glm::glm)
glyphcast_warnings(glyphcast_reference)
