# renderer/data: particle data, loaders and generators. No GL: tools and tests use it without
# a context (MegaMol's moldyn vs moldyn_gl split).
add_library(glyphcast_data STATIC
  data/CellGrid.h
  data/CellGrid.cpp
  data/Compressed.h
  data/Compressed.cpp
  data/DataError.h
  data/Dcd.h
  data/Dcd.cpp
  data/Elements.h
  data/Elements.cpp
  data/FileSeries.h
  data/FrameAssembly.h
  data/FrameAssembly.cpp
  data/FileSeries.cpp
  data/LammpsDump.h
  data/LammpsDump.cpp
  data/MappedFile.h
  data/MappedFile.cpp
  data/Mmpld.h
  data/Mmpld.cpp
  data/ParallelText.h
  data/ParallelText.cpp
  data/ParticleSet.h
  data/ParticleSet.cpp
  data/PreparedFrame.h
  data/PreparedFrame.cpp
  data/ParticleSource.h
  data/ParticleSource.cpp
  data/Quantize.h
  data/Quantize.cpp
  data/Synthetic.h
  data/Synthetic.cpp
  data/TextFormats.h
  data/TextFormats.cpp
  data/TextScan.h
)
target_link_libraries(glyphcast_data PUBLIC glyphcast_protocol glm::glm PRIVATE ZLIB::ZLIB PkgConfig::ZSTD)
if(GLYPHCAST_HAVE_H5MD)
  target_sources(glyphcast_data PRIVATE data/H5md.h data/H5md.cpp)
  target_link_libraries(glyphcast_data PRIVATE PkgConfig::HDF5)
  target_compile_definitions(glyphcast_data PRIVATE GLYPHCAST_HAVE_H5MD)
endif()
if(GLYPHCAST_HAVE_NETCDF)
  target_sources(glyphcast_data PRIVATE data/AmberNetcdf.h data/AmberNetcdf.cpp)
  target_link_libraries(glyphcast_data PRIVATE PkgConfig::NETCDF)
  target_compile_definitions(glyphcast_data PRIVATE GLYPHCAST_HAVE_NETCDF)
endif()
glyphcast_warnings(glyphcast_data)

# Shaders are embedded into the binary at build time; editing one rebuilds.
set(GLYPHCAST_SHADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/ballot.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/cell_box.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/cell_test.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/colour_maps.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/cull.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/cull_blocks.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/depth_take.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/depth_tiles.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/empty.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fill.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fullscreen.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/glyph.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/glyph.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/hzb.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/hzb_build.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/occluders.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/owner_bits.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/owner_blocks.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/owners.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/particle_walk.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/recolour.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/recull.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/shade.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/splat_resolve.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/ao.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/outline.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/outline.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/splats.comp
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

# renderer/view: GL-free view math (frustum classes of cell boxes, view parameters, the shading
# model, images), usable and tested without a context.
add_library(glyphcast_view STATIC
  view/CellCulling.h
  view/CellCulling.cpp
  view/ColourMaps.h
  view/ColourMaps.cpp
  view/GBufferLayers.h
  view/Image.h
  view/ShadingModel.h
  view/ViewParams.h
  view/ViewParams.cpp
)
target_include_directories(glyphcast_view PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(glyphcast_view PUBLIC glyphcast_data glyphcast_protocol glm::glm)
glyphcast_warnings(glyphcast_view)

# renderer/cpu: the CPU renderer (docs/RENDERING.md, "The CPU renderer"): a tree over the grid's
# blocks and a tiled ray caster that writes the G-buffer the GL shading pass reads. No GL.
# Its inner loops are 8-lane vectors: AVX2 and FMA where the build machine runs them (a
# glyphcast build runs where it was built: deploy/build.sh), plain arrays elsewhere.
add_library(glyphcast_cpu STATIC
  cpu/CastLook.h
  cpu/CastLook.cpp
  cpu/Parallel.h
  cpu/RayCaster.h
  cpu/RayCaster.cpp
  cpu/Shading.h
  cpu/Shading.cpp
  cpu/Simd.h
  cpu/SphereTree.h
  cpu/SphereTree.cpp
  cpu/TileOrder.h
)
target_link_libraries(glyphcast_cpu PUBLIC glyphcast_view glyphcast_data glm::glm Threads::Threads)
glyphcast_warnings(glyphcast_cpu)
set(GLYPHCAST_CPU_AVX2 AUTO CACHE STRING "Build the CPU renderer's loops for AVX2 + FMA (AUTO: where this machine runs them; ON; OFF)")
if(GLYPHCAST_CPU_AVX2 STREQUAL "AUTO")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma")
  check_cxx_source_runs("
    #include <immintrin.h>
    int main() {
      if (!__builtin_cpu_supports(\"avx2\") || !__builtin_cpu_supports(\"fma\")) return 1;
      volatile float x = 2.0f;
      __m256 v = _mm256_fmadd_ps(_mm256_set1_ps(x), _mm256_set1_ps(x), _mm256_set1_ps(x));
      return _mm256_cvtss_f32(v) == 6.0f ? 0 : 1;
    }" GLYPHCAST_HOST_RUNS_AVX2)
  unset(CMAKE_REQUIRED_FLAGS)
  set(cpu_avx2 ${GLYPHCAST_HOST_RUNS_AVX2})
else()
  set(cpu_avx2 ${GLYPHCAST_CPU_AVX2})
endif()
if(cpu_avx2)
  set_source_files_properties(cpu/RayCaster.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
endif()
message(STATUS "glyphcast: CPU renderer loops for AVX2 + FMA: ${cpu_avx2}")

# renderer/gl: the GL renderer itself (EGL context, passes).
add_library(glyphcast_renderer STATIC
  gl/CellTests.h
  gl/CellTests.cpp
  gl/DeferredShading.h
  gl/DeferredShading.cpp
  gl/DepthPyramid.h
  gl/DepthPyramid.cpp
  gl/DepthTiles.h
  gl/DepthTiles.cpp
  gl/Device.h
  gl/Dispatch.h
  gl/EglContext.h
  gl/EglContext.cpp
  gl/FrameRenderer.h
  gl/FrameRenderer.cpp
  gl/FrameParts.h
  gl/FrameParts.cpp
  gl/FrameRendererCpu.cpp
  gl/GBuffer.h
  gl/GBuffer.cpp
  gl/GlError.h
  gl/GlObjects.h
  gl/GlyphCulling.h
  gl/GlyphCulling.cpp
  gl/GlyphDraw.h
  gl/GlyphDraw.cpp
  gl/GlyphList.h
  gl/GlyphList.cpp
  gl/GpuParticles.h
  gl/GpuParticles.cpp
  gl/HoleFill.h
  gl/HoleFill.cpp
  gl/OccluderUpdate.h
  gl/OccluderUpdate.cpp
  gl/ScalarColumn.h
  gl/ScalarColumn.cpp
  gl/ParticleWalk.h
  gl/ParticleWalk.cpp
  gl/Residency.h
  gl/Scene.h
  gl/Scene.cpp
  gl/ShaderProgram.h
  gl/ShaderProgram.cpp
  gl/ViewUniforms.h
  gl/ViewUniforms.cpp
  ${embedded}
)
target_link_libraries(glyphcast_renderer PUBLIC glyphcast_cpu glyphcast_view glyphcast_data glyphcast_protocol PkgConfig::EPOXY glm::glm)
glyphcast_warnings(glyphcast_renderer)

# renderer/reference: a double-precision CPU ray caster with the same camera and shading, the
# yardstick for the GL images, and image error metrics (PSNR, SSIM). No GL.
add_library(glyphcast_reference STATIC
  reference/CpuRaycaster.h
  reference/CpuRaycaster.cpp
  reference/RaySphere.h
  reference/ImageMetrics.h
  reference/ImageMetrics.cpp
)
target_link_libraries(glyphcast_reference PUBLIC glyphcast_view glyphcast_data glyphcast_protocol glm::glm)
glyphcast_warnings(glyphcast_reference)

# renderer/dist: rendering on MPI ranks, composited by IceT (docs/DISTRIBUTED.md). Its GL- and
# MPI-free parts (the split of space, the region a rank keeps, the depth IceT sees) always build,
# and are tested without MPI; the rest only with GLYPHCAST_MPI.
add_library(glyphcast_dist_parts STATIC
  dist/DepthMap.h
  dist/Launch.h
  dist/Partition.h
  dist/Partition.cpp
  dist/RegionSource.h
  dist/RegionSource.cpp
  dist/Shares.h
  dist/Shares.cpp
)
target_link_libraries(glyphcast_dist_parts PUBLIC glyphcast_data)
glyphcast_warnings(glyphcast_dist_parts)
if(GLYPHCAST_HAVE_MPI)
  add_library(glyphcast_dist STATIC
    dist/Compositor.h
    dist/Compositor.cpp
    dist/OccluderShare.h
    dist/OccluderShare.cpp
    dist/Ranks.h
    dist/Ranks.cpp
    dist/RankRenderer.h
    dist/RankRenderer.cpp
  )
  target_include_directories(glyphcast_dist SYSTEM PRIVATE ${ICET_INCLUDE_DIR} ${ICET_CONFIG_DIR})
  target_link_libraries(glyphcast_dist PUBLIC glyphcast_dist_parts glyphcast_renderer MPI::MPI_CXX PRIVATE ${ICET_MPI_LIBRARY} ${ICET_CORE_LIBRARY})
  target_compile_definitions(glyphcast_dist PUBLIC GLYPHCAST_HAVE_MPI)
  glyphcast_warnings(glyphcast_dist)
endif()
