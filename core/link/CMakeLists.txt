# core/link: The robot link: sockets, streams, robot profiles, drive commands, link health and faults, recordings, the live source.
terrascope_add_part(link
  SOURCES
    command_sender.cpp
    datagram_seal.cpp
    drive_command.cpp
    link_faults.cpp
    link_health.cpp
    camera_jpeg.cpp
    link_epoch.cpp
    link_key.cpp
    link_mac.cpp
    link_recording.cpp
    live_batch_assembler.cpp
    live_source.cpp
    nav_datagram.cpp
    robot_link.cpp
    robot_profile.cpp
    replay_window.cpp
    robot_stream.cpp
    stream_session.cpp
    socket_address.cpp
    tcp_socket.cpp
    udp_socket.cpp
  PRIVATE opencv_imgcodecs OpenSSL::Crypto tomlplusplus::tomlplusplus)
