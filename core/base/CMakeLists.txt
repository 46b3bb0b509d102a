# core/base: Errors, bounded queues, text and time parsing, the worker pool, process memory.
terrascope_add_part(base
  SOURCES
    allocator_tuning.cpp
    error.cpp
    file_sync.cpp
    image_header.cpp
    output_paths.cpp
    process_memory.cpp
    text_parse.cpp
    timestamp.cpp
    worker_pool.cpp
    bounded_queue.hpp
    hash_mix.hpp
    median.hpp
    wire_bytes.hpp
  PUBLIC Threads::Threads)
