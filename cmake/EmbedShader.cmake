# Writes a GLSL file into a C++ source as a raw string literal (docs/style.md §12: shaders are embedded
# at build time, never read from a path at run time). Run as a script:
#   cmake -DINPUT=x.comp -DOUTPUT=x.cpp -DHEADER=gpu/shader_sources.hpp -DSYMBOL=kName -P EmbedShader.cmake
foreach(var INPUT OUTPUT HEADER SYMBOL)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "EmbedShader.cmake: ${var} is not set")
  endif()
endforeach()

file(READ "${INPUT}" source)
set(delimiter "glsl")
string(FIND "${source}" ")${delimiter}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "EmbedShader.cmake: ${INPUT} contains the raw-string delimiter )${delimiter}\"")
endif()

get_filename_component(name "${INPUT}" NAME)
set(content "// Generated from ${name} by cmake/EmbedShader.cmake: edit the shader, not this file.\n")
string(APPEND content "#include \"${HEADER}\"\n\n")
string(APPEND content "namespace terrascope::gpu::shaders {\n\n")
string(APPEND content "const std::string_view ${SYMBOL} = R\"${delimiter}(${source})${delimiter}\";\n\n")
string(APPEND content "}  // namespace terrascope::gpu::shaders\n")

# Rewrite only on a change, so an unrelated re-run does not rebuild the library.
if(EXISTS "${OUTPUT}")
  file(READ "${OUTPUT}" previous)
  if(previous STREQUAL content)
    return()
  endif()
endif()
file(WRITE "${OUTPUT}" "${content}")
