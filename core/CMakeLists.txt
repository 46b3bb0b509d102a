# core/: the parts of the terrain engine, each a static library linked only to the parts
# cmake/TerrascopeParts.cmake lets it use. Free of Qt, VTK and GL (checked by test layers.tree).
find_package(TinyGLTF REQUIRED)        # Debian's tinygltf: a shared library built with its stb image support
find_package(tomlplusplus REQUIRED)    # robot profiles

foreach(part ${TERRASCOPE_PARTS})
  add_subdirectory(${part})
endforeach()

# Every part at once, for the programs and the tests that use most of them.
add_library(terrascope_core INTERFACE)
add_library(terrascope::core ALIAS terrascope_core)
foreach(part ${TERRASCOPE_PARTS})
  target_link_libraries(terrascope_core INTERFACE terrascope_${part})
endforeach()
