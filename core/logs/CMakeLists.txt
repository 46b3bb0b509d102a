# core/logs: Recorded logs on disk: pcap captures (read and write), Velodyne pcap playback, KITTI raw drives (read and write).
terrascope_add_part(logs
  SOURCES
    kitti_calibration.cpp
    kitti_oxts.cpp
    kitti_raw_reader.cpp
    kitti_raw_writer.cpp
    pcap_reader.cpp
    pcap_writer.cpp
    replay_timing.cpp
    velodyne_pcap_source.cpp
  PRIVATE opencv_imgcodecs PkgConfig::PCAP)
