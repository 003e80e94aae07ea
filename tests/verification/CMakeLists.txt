# Multi-rate windows of the compliant coupling scheme (docs/coupling.md): n = 1 bitwise the
# single-rate scheme, the coupling error's order in the window against the independent point-mass
# solution, the stiff disk's stability limit, and the many-contact solve on the Table-1 layers.
gleb_add_test(NAME multirate_compliant_test SOURCES multirate_compliant_test.cpp
              LIBS gleb_inprocess_lib gleb_dem gleb_reference gleb_common LABELS verification
              TIMEOUT 300)
target_compile_definitions(multirate_compliant_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# coupling.scheme = "implicit" (launch/implicit.hpp): the accelerations on closed-form linear
# fixed points, converged windows against serial-compliant at one DEM step, the named failure.
gleb_add_test(NAME implicit_coupling_test SOURCES implicit_coupling_test.cpp
              LIBS gleb_implicit_lib gleb_inprocess_lib gleb_common LABELS verification
              TIMEOUT 300)
target_compile_definitions(implicit_coupling_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
