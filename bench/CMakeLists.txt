# Benchmarks print figures; they are not tests. bench/exchange.sh measures the bus.
add_executable(dem_bench dem_bench.cpp)
gleb_target_defaults(dem_bench)
target_link_libraries(dem_bench PRIVATE gleb_dem)
target_compile_definitions(dem_bench PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
