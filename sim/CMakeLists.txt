# sim/: the simulated world, robot and sensors (terrascope-sim, the tests, the embedded default).
# Only app/, ui/ and tests/ may link it (cmake/TerrascopeParts.cmake).
terrascope_add_part(sim
  SOURCES
    materials.cpp
    nav_sim.cpp
    route.cpp
    sim_camera.cpp
    sim_lidar.cpp
    sim_rig.cpp
    sim_robot.cpp
    sim_source.cpp
    vehicle.cpp
    world.cpp
    world_layout.cpp
    drives.hpp
  PRIVATE embree opencv_imgcodecs)
