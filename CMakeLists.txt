cmake_minimum_required(VERSION 3.25)
# C is enabled because VTK's MPI module target needs it (docs/toolchain.md).
project(terrascope VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(TERRASCOPE_BUILD_TESTS "Build the unit tests" ON)
option(TERRASCOPE_BUILD_BENCHMARKS "Build the Google Benchmark programs (needs PCL, OctoMap)" ON)
option(TERRASCOPE_BUILD_UI "Build the Qt6 user interface" ON)
option(TERRASCOPE_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
# The parts the fuzz targets reach, built a second time with AddressSanitizer and UBSan (no
# recovery), so that the test suite replays every fuzz corpus and its mutations under them
# (tests/fuzz/). Off where the whole build is sanitized already or fuzzes with libFuzzer.
option(TERRASCOPE_SANITIZED_PARSERS "Also build the parsing parts with ASan + UBSan for the fuzz replays" ON)
if(TERRASCOPE_BUILD_FUZZERS OR CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(TERRASCOPE_SANITIZED_PARSERS OFF)
endif()

include(GNUInstallDirs)
include(TerrascopeWarnings)
include(TerrascopeCcache)
include(TerrascopeParts)

# Qt6 must be found before anything (PCL) that could pull Qt5 in (docs/toolchain.md).
if(TERRASCOPE_BUILD_UI)
  find_package(Qt6 6.2 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets)
endif()
set(CMAKE_DISABLE_FIND_PACKAGE_Qt5 ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(embree 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
find_package(SQLite3 REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(gpu)
if(TERRASCOPE_BUILD_UI)
  add_subdirectory(ui)
endif()
add_subdirectory(app)

if(TERRASCOPE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installation and the Debian package: `cpack -G DEB` in a build folder. dpkg-shlibdeps works
# out the library packages the binaries need, so apt pulls them on a fresh Debian 12.
install(FILES resources/terrascope.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
install(FILES resources/terrascope.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
set(CPACK_PACKAGE_NAME terrascope)
set(CPACK_PACKAGE_VENDOR "Terrascope developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Live photo-textured 3D terrain for mobile robot operators")
set(CPACK_PACKAGE_CONTACT "Terrascope developers <terrascope@localhost>")
set(CPACK_PACKAGE_INSTALL_DIRECTORY terrascope)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Loaded at run time, not linked: Mesa's GL drivers (llvmpipe where there is no GPU).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libgl1-mesa-dri, libegl1")
include(CPack)
