# gleb_export read back with VTK's own readers (issue 14, item 8).
gleb_add_test(NAME export_test SOURCES export_test.cpp
              LIBS gleb_inprocess_lib gleb_common VTK::CommonCore VTK::CommonDataModel VTK::IOXML
              LABELS integration TIMEOUT 300)
vtk_module_autoinit(TARGETS export_test MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
target_compile_definitions(export_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_EXPORT="$<TARGET_FILE:gleb_export>")
add_dependencies(export_test gleb_export)
