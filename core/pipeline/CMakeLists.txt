# core/pipeline: the threaded pipeline and its stages, the source registry, the registration run
# and the summaries, log playback pacing.
terrascope_add_part(pipeline
  SOURCES
    build_summary.cpp
    map_export.cpp
    playback_pacer.cpp
    registration_run.cpp
    run_summary.cpp
    source_registry.cpp
    source_stage.cpp
    store_stage.cpp
    terrain_pipeline.cpp
    terrain_stage.cpp
    texture_stage.cpp
    batch_report.hpp
    stage_queues.hpp
  PRIVATE nlohmann_json::nlohmann_json)
