# core/store: The map file (SQLite): its blob codecs, the writer and readers, paging nodes in and out, the terrain at time t.
terrascope_add_part(store
  SOURCES
    map_grid.cpp
    map_store.cpp
    map_store_read.cpp
    map_store_verify.cpp
    map_store_write.cpp
    store_codec.cpp
    terrain_at_time.cpp
    terrain_pager.cpp
  PRIVATE opencv_imgcodecs SQLite::SQLite3 PkgConfig::ZSTD)
