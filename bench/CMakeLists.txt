# Benchmarks print figures; they are not tests. bench/exchange.sh measures the bus.
add_executable(dem_bench dem_bench.cpp)
gleb_target_defaults(dem_bench)
target_link_libraries(dem_bench PRIVATE gleb_dem)
target_compile_definitions(dem_bench PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_executable(fem_bench fem_bench.cpp)
gleb_target_defaults(fem_bench)
target_link_libraries(fem_bench PRIVATE gleb_inprocess_lib gleb_reference gleb_common)
target_compile_definitions(fem_bench PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
