# fem_node protocol conformance suite (README.md): a scripted coordinator and a DEM stand-in
# replaying recorded contact loads drive every built-in implementation (or GLEB_FEM_NODE).
add_library(gleb_conformance_harness harness.cpp)
gleb_target_defaults(gleb_conformance_harness)
target_link_libraries(gleb_conformance_harness PUBLIC gleb_fem_node gleb_inprocess_lib gleb_common)
target_compile_definitions(gleb_conformance_harness PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

gleb_add_test(NAME fem_conformance_test SOURCES fem_conformance_test.cpp
              LIBS gleb_conformance_harness gleb_reference gleb_fem_node gleb_inprocess_lib
                   gleb_common
              LABELS integration TIMEOUT 300)
# Process mode (GLEB_FEM_NODE=.../fem_node) tests the node program; build it alongside.
add_dependencies(fem_conformance_test fem_node)
