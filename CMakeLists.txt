cmake_minimum_required(VERSION 3.20)
project(gleb VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(GLEB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GLEB_BUILD_TESTS "Build the tests" ON)
option(GLEB_BUILD_BENCH "Build the benchmarks" ON)
option(GLEB_FUZZ "Build only the libFuzzer targets (fuzz/; clang; scripts/fuzz.sh)" OFF)

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
# gleb_export writes ParaView files with Debian's VTK (libvtk9-dev): only these modules.
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
find_package(Threads REQUIRED)
# HMAC-SHA256 of the bus's messages (common/bus.cpp): Debian's libssl-dev.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_program(LCM_GEN lcm-gen REQUIRED)

# Warnings as errors on our code only (generated and third-party headers are SYSTEM).
set(GLEB_WARNINGS -Wall -Wextra -Wpedantic -Werror)
if(GLEB_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GLEB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- LCM messages: generated at build time, never committed -------------------------------
file(GLOB GLEB_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/lcmtypes/*.lcm)
set(GLEB_LCM_OUT ${CMAKE_BINARY_DIR}/lcmgen)
set(GLEB_LCM_HEADERS)
foreach(f ${GLEB_LCM_FILES})
  get_filename_component(n ${f} NAME_WE)
  list(APPEND GLEB_LCM_HEADERS ${GLEB_LCM_OUT}/gleb/${n}.hpp)
endforeach()
add_custom_command(
  OUTPUT ${GLEB_LCM_HEADERS}
  COMMAND ${LCM_GEN} -x --cpp-hpath ${GLEB_LCM_OUT} ${GLEB_LCM_FILES}
  DEPENDS ${GLEB_LCM_FILES}
  COMMENT "lcm-gen: C++ message code")
add_custom_target(gleb_lcmgen DEPENDS ${GLEB_LCM_HEADERS})
# The .lcm text itself, built into common/wire.cpp (the layouts checked before any decode).
set(GLEB_LCM_SCHEMA "")
foreach(f ${GLEB_LCM_FILES})
  file(READ ${f} _lcm_text)
  string(APPEND GLEB_LCM_SCHEMA "${_lcm_text}\n")
endforeach()
file(CONFIGURE OUTPUT ${GLEB_LCM_OUT}/gleb/lcm_schema.inc
     CONTENT "R\"gleb_lcm(@GLEB_LCM_SCHEMA@)gleb_lcm\"\n" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${GLEB_LCM_FILES})
add_library(gleb_lcmtypes INTERFACE)
add_dependencies(gleb_lcmtypes gleb_lcmgen)
target_include_directories(gleb_lcmtypes SYSTEM INTERFACE ${GLEB_LCM_OUT})
target_link_libraries(gleb_lcmtypes INTERFACE PkgConfig::LCM)

function(gleb_target_defaults t)
  target_compile_options(${t} PRIVATE ${GLEB_WARNINGS})
  target_include_directories(${t} PUBLIC ${CMAKE_SOURCE_DIR})
endfunction()

add_subdirectory(common)
if(GLEB_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(fem_node)
add_subdirectory(dem_node)
add_subdirectory(coordinator)
add_subdirectory(logger_node)
add_subdirectory(analysis)
add_subdirectory(tools)
add_subdirectory(launch)

if(GLEB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(GLEB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
