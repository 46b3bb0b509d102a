# core/sensors: What sources hand the pipeline (SensorBatch, BatchSource) and the Velodyne family: packets, beam models, decoding, NMEA and position packets.
terrascope_add_part(sensors
  SOURCES
    camera_image_decode.cpp
    nmea.cpp
    rmc_navigation.cpp
    velodyne_decoder.cpp
    velodyne_packet.cpp
    batch_source.hpp
    lidar_model.hpp
    sensor_batch.hpp
  PUBLIC opencv_core
  PRIVATE opencv_imgcodecs)
