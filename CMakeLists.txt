# Top-level build of the SPH-FEM metal-cutting co-simulation: one build for CPU and (optional) CUDA.
cmake_minimum_required(VERSION 3.25)

set(COSIM_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO (when nvcc is found), ON, OFF")
set_property(CACHE COSIM_CUDA PROPERTY STRINGS AUTO ON OFF)

# Find nvcc under /usr/local/cuda when it is not on PATH.
if(NOT COSIM_CUDA STREQUAL "OFF" AND NOT DEFINED CMAKE_CUDA_COMPILER
   AND NOT DEFINED ENV{CUDACXX} AND EXISTS /usr/local/cuda/bin/nvcc)
  set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
endif()
if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
  set(CMAKE_CUDA_ARCHITECTURES 90) # H100 (sm_90); override with -DCMAKE_CUDA_ARCHITECTURES=...
endif()

project(cosim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CUDA_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

set(COSIM_HAVE_CUDA OFF)
if(NOT COSIM_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    enable_language(CUDA)
    # CMake 3.25 does not know nvcc 13's C++20 flag; tell it.
    set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
    set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
    set(CMAKE_CUDA_STANDARD 20)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    find_package(CUDAToolkit REQUIRED)
    set(COSIM_HAVE_CUDA ON)
    message(STATUS "cosim: CUDA backend ON (nvcc ${CMAKE_CUDA_COMPILER_VERSION}, "
                   "architectures ${CMAKE_CUDA_ARCHITECTURES})")
  elseif(COSIM_CUDA STREQUAL "ON")
    message(FATAL_ERROR "COSIM_CUDA=ON but nvcc was not found: install the CUDA Toolkit "
                        "(nvcc under /usr/local/cuda/bin) or configure with -DCOSIM_CUDA=OFF")
  endif()
endif()
if(NOT COSIM_HAVE_CUDA)
  message(STATUS "cosim: CUDA backend OFF: building CPU-only (no nvcc found or COSIM_CUDA=OFF)")
endif()

option(COSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(COSIM_SANITIZE)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize=address,undefined>
                      $<$<COMPILE_LANGUAGE:CXX>:-fno-omit-frame-pointer>
                      $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize-recover=undefined>)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(CosimDependencies)
include(CosimKernels)

enable_testing()
add_subdirectory(core)
# The project's parts, each in its own folder; a folder joins the build once it has a CMakeLists.
foreach(part io schemas coupling fem_solver fem_fenicsx sph_solver bench tests launch)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
