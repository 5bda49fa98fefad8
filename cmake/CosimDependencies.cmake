# Finds the project's Debian-packaged dependencies; each failure names the package to install.

macro(cosim_require found_var what package)
  if(NOT ${found_var})
    message(FATAL_ERROR "${what} not found: install the Debian package '${package}' "
                        "(apt-get install ${package}), or run ./tools/install-deps")
  endif()
endmacro()

find_package(PkgConfig QUIET)

# ZeroMQ (libzmq3-dev) and its C++ binding (cppzmq-dev).
find_path(ZMQ_INCLUDE_DIR zmq.h)
find_library(ZMQ_LIBRARY zmq)
cosim_require(ZMQ_LIBRARY "ZeroMQ (libzmq)" libzmq3-dev)
find_path(CPPZMQ_INCLUDE_DIR zmq.hpp)
cosim_require(CPPZMQ_INCLUDE_DIR "cppzmq (zmq.hpp)" cppzmq-dev)
if(NOT TARGET cosim_zmq)
  add_library(cosim_zmq INTERFACE)
  target_include_directories(cosim_zmq INTERFACE ${ZMQ_INCLUDE_DIR} ${CPPZMQ_INCLUDE_DIR})
  target_link_libraries(cosim_zmq INTERFACE ${ZMQ_LIBRARY})
endif()

# FlatBuffers library (libflatbuffers-dev) and schema compiler flatc (flatbuffers-compiler).
find_path(FLATBUFFERS_INCLUDE_DIR flatbuffers/flatbuffers.h)
cosim_require(FLATBUFFERS_INCLUDE_DIR "FlatBuffers headers" libflatbuffers-dev)
find_program(FLATC_EXECUTABLE flatc)
cosim_require(FLATC_EXECUTABLE "FlatBuffers compiler flatc" flatbuffers-compiler)

# Eigen (libeigen3-dev).
find_package(Eigen3 3.3 QUIET NO_MODULE)
cosim_require(Eigen3_FOUND "Eigen 3" libeigen3-dev)

# GoogleTest (libgtest-dev).
find_package(GTest QUIET)
cosim_require(GTest_FOUND "GoogleTest" libgtest-dev)

# Scene files: toml++ (libtomlplusplus-dev), header-only, gives line numbers for errors.
find_package(tomlplusplus QUIET)
if(NOT tomlplusplus_FOUND)
  find_path(TOMLPP_INCLUDE_DIR toml++/toml.h)
  cosim_require(TOMLPP_INCLUDE_DIR "toml++" libtomlplusplus-dev)
  add_library(tomlplusplus::tomlplusplus INTERFACE IMPORTED)
  target_include_directories(tomlplusplus::tomlplusplus INTERFACE ${TOMLPP_INCLUDE_DIR})
endif()

# Command lines: CLI11 (libcli11-dev), header-only.
find_package(CLI11 QUIET)
if(NOT CLI11_FOUND)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp)
  cosim_require(CLI11_INCLUDE_DIR "CLI11" libcli11-dev)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
endif()

# Logging: spdlog (libspdlog-dev) over fmt (libfmt-dev).
find_package(fmt QUIET)
cosim_require(fmt_FOUND "fmt" libfmt-dev)
find_package(spdlog QUIET)
cosim_require(spdlog_FOUND "spdlog" libspdlog-dev)

# JSON output (summary.json): nlohmann-json (nlohmann-json3-dev), header-only.
find_package(nlohmann_json 3 QUIET)
cosim_require(nlohmann_json_FOUND "nlohmann-json" nlohmann-json3-dev)

# OpenMP: the CPU backend of the host/device layer (part of GCC; libgomp).
find_package(OpenMP QUIET)
cosim_require(OpenMP_CXX_FOUND "OpenMP for C++" libgomp1)
