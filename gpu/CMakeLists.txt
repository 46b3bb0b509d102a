pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)

# Each shader becomes a generated .cpp holding its source (cmake/EmbedShader.cmake), so editing
# the .comp rebuilds the library and nothing is read from disk at run time.
function(terrascope_embed_shader target shader symbol)
  get_filename_component(stem ${shader} NAME_WE)
  set(input ${PROJECT_SOURCE_DIR}/resources/shaders/${shader})
  set(output ${CMAKE_CURRENT_BINARY_DIR}/shaders/${stem}_comp.cpp)
  set(script ${PROJECT_SOURCE_DIR}/cmake/EmbedShader.cmake)
  add_custom_command(OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${output} -DHEADER=gpu/shader_sources.hpp
            -DSYMBOL=${symbol} -P ${script}
    DEPENDS ${input} ${script}
    COMMENT "Embedding shader ${shader}"
    VERBATIM)
  target_sources(${target} PRIVATE ${output})
endfunction()

terrascope_add_part(gpu SOURCES headless_gl_context.cpp gl_texture_painter.cpp texture_backend.cpp PRIVATE PkgConfig::EPOXY)
terrascope_embed_shader(terrascope_gpu paint_node_texture.comp kPaintNodeTexture)
