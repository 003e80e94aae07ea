gleb_add_test(NAME scene_test SOURCES scene_test.cpp LIBS gleb_common LABELS unit)
gleb_add_test(NAME contact_test SOURCES contact_test.cpp LIBS gleb_dem LABELS verification)
gleb_add_test(NAME bus_test SOURCES bus_test.cpp LIBS gleb_common LABELS unit)
target_compile_definitions(scene_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_definitions(contact_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gleb_add_test(NAME h5_test SOURCES h5_test.cpp LIBS gleb_common LABELS unit)
# The node skeleton's protocol (common/node_loop), seen from the dem_node and the coordinator.
gleb_add_test(NAME dem_node_protocol_test SOURCES dem_node_protocol_test.cpp LIBS gleb_dem_node
              LABELS unit)
target_compile_definitions(dem_node_protocol_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gleb_add_test(NAME coordinator_protocol_test SOURCES coordinator_protocol_test.cpp
              LIBS gleb_coordinator LABELS unit)
target_compile_definitions(coordinator_protocol_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gleb_add_test(NAME energy_guard_test SOURCES energy_guard_test.cpp LIBS gleb_dem_node LABELS unit)
gleb_add_test(NAME beam_dofs_test SOURCES beam_dofs_test.cpp LIBS gleb_common LABELS unit)
gleb_add_test(NAME output_scene_test SOURCES output_scene_test.cpp LIBS gleb_common LABELS unit)
target_compile_definitions(output_scene_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# DEM-only scenes (no [beam]): what they need, validated.
gleb_add_test(NAME dem_alone_scene_test SOURCES dem_alone_scene_test.cpp LIBS gleb_common
              LABELS unit)
target_compile_definitions(dem_alone_scene_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gleb_add_test(NAME wire_test SOURCES wire_test.cpp LIBS gleb_common LABELS unit)
gleb_add_test(NAME scene_fuzz_test SOURCES scene_fuzz_test.cpp LIBS gleb_common LABELS unit)
target_compile_definitions(scene_fuzz_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
