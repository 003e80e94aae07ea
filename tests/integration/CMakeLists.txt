gleb_add_test(NAME cosim_test SOURCES cosim_test.cpp
              LIBS gleb_inprocess_lib gleb_reference gleb_common LABELS integration TIMEOUT 600)
target_compile_definitions(cosim_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_BUILD_DIR="${CMAKE_BINARY_DIR}")
# The multi-process runs need the node programs.
add_dependencies(cosim_test coordinator fem_node dem_node logger_node gleb_summary gleb_inprocess)
gleb_add_test(NAME implementations_test SOURCES implementations_test.cpp
              LIBS gleb_inprocess_lib gleb_reference gleb_common LABELS integration TIMEOUT 600)
target_compile_definitions(implementations_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gleb_add_test(NAME layer_test SOURCES layer_test.cpp LIBS gleb_inprocess_lib gleb_common
              LABELS integration TIMEOUT 900)
target_compile_definitions(layer_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gleb_add_test(NAME replay_test SOURCES replay_test.cpp LIBS gleb_inprocess_lib gleb_logger gleb_common
              LABELS integration TIMEOUT 300)
target_compile_definitions(replay_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(replay_test logger_node gleb_fem_replay)
gleb_add_test(NAME output_test SOURCES output_test.cpp LIBS gleb_inprocess_lib gleb_logger gleb_common
              LABELS integration TIMEOUT 300)
target_compile_definitions(output_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The DEM alone (no [beam]) through the launcher, multi-process and in one process.
gleb_add_test(NAME dem_alone_test SOURCES dem_alone_test.cpp LIBS gleb_inprocess_lib gleb_common
              LABELS integration TIMEOUT 300)
target_compile_definitions(dem_alone_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(dem_alone_test coordinator dem_node logger_node gleb_summary gleb_analyze
                 gleb_inprocess)
# An adversary on a run's bus (replays, altered and untagged messages), for tests/faults.
add_executable(gleb_test_forger forger.cpp)
gleb_target_defaults(gleb_test_forger)
target_link_libraries(gleb_test_forger PRIVATE PkgConfig::LCM OpenSSL::Crypto)
# (used by tests/faults/faults_test)
# A stepped-sine sweep end to end against the FEM's frequency response (issue 16).
gleb_add_test(NAME sweep_test SOURCES sweep_test.cpp LIBS gleb_inprocess_lib gleb_fem gleb_reference gleb_common
              LABELS integration TIMEOUT 300)
target_compile_definitions(sweep_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_SWEEP="$<TARGET_FILE:gleb_sweep>")
add_dependencies(sweep_test gleb_sweep)
