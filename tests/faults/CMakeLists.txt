gleb_add_test(NAME checkpoint_test SOURCES checkpoint_test.cpp LIBS gleb_dem gleb_common
              LABELS unit)
target_compile_definitions(checkpoint_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gleb_add_test(NAME restart_test SOURCES restart_test.cpp LIBS gleb_common LABELS integration
              TIMEOUT 300)
target_include_directories(restart_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(restart_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(restart_test coordinator fem_node dem_node logger_node gleb_summary gleb_inprocess)
gleb_add_test(NAME faults_test SOURCES faults_test.cpp LIBS gleb_common LABELS integration
              TIMEOUT 300)
target_include_directories(faults_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(faults_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(faults_test coordinator fem_node dem_node logger_node gleb_summary gleb_test_forger)
target_compile_definitions(faults_test PRIVATE GLEB_FORGER="$<TARGET_FILE:gleb_test_forger>")
gleb_add_test(NAME memory_estimate_test SOURCES memory_estimate_test.cpp LIBS gleb_common
              CLI11::CLI11 LABELS integration)
target_compile_definitions(memory_estimate_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(memory_estimate_test gleb_inprocess)
