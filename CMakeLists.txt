cmake_minimum_required(VERSION 3.20)
project(evp VERSION 0.1.0 LANGUAGES C CXX)

# EVP: monocular visual positioning for drones over LCM. See README.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EVP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EVP_BUILD_TESTS "Build the tests" ON)
# A semicolon list restricting which modules are configured (development aid: e.g.
# -DEVP_ONLY="common;transport;slam"). Empty means every module.
set(EVP_ONLY "" CACHE STRING "Only configure these modules (empty = all)")

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(EvpDependencies)
include(EvpHelpers)

if(EVP_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(lcmtypes)
add_subdirectory(tests/support)

# Modules in dependency order. Each modules/X has its library, its programs, and tests/X its tests.
set(EVP_MODULES common transport render camera camera_sim record slam eval flight procman gui)
foreach(m ${EVP_MODULES})
  if(EVP_ONLY AND NOT m IN_LIST EVP_ONLY)
    continue()
  endif()
  if(EXISTS ${CMAKE_SOURCE_DIR}/modules/${m}/CMakeLists.txt)
    add_subdirectory(modules/${m})
  endif()
  if(EVP_BUILD_TESTS AND EXISTS ${CMAKE_SOURCE_DIR}/tests/${m}/CMakeLists.txt)
    add_subdirectory(tests/${m})
  endif()
endforeach()

# The whole system together (needs every module).
if(EVP_BUILD_TESTS AND NOT EVP_ONLY)
  add_subdirectory(tests/system)
endif()

if(EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt AND NOT EVP_ONLY)
  add_subdirectory(bench)
endif()

# The mission script procman runs (procman/*.pmd: command "mission") beside the programs, so that
# build/bin on PATH is all a deputy needs.
configure_file(${CMAKE_SOURCE_DIR}/scripts/evp-fly-mission ${CMAKE_BINARY_DIR}/bin/evp-fly-mission COPYONLY)
