# A part naming another part's target by hand, past the table.
terrascope_add_part(export SOURCES terrain_exports.cpp)
target_link_libraries(terrascope_export PRIVATE terrascope_store)
