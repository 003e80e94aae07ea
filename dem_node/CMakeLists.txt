find_package(OpenMP REQUIRED)
add_library(gleb_dem beam_surface.cpp block_scheduler.cpp compliant_contact_solver.cpp dem.cpp
            integrator_stability.cpp
            integrator.cpp dem_checkpoint.cpp material.cpp neighbor.cpp pair_kernel.cpp placement.cpp slot_layout.cpp)
gleb_target_defaults(gleb_dem)
target_link_libraries(gleb_dem PUBLIC Eigen3::Eigen gleb_common OpenMP::OpenMP_CXX)
# The contact loop: -O3, sqrt without the errno branch, and selects that may evaluate both arms
# (no trapping math: we never read FP exception flags). Results are unchanged by either.
target_compile_options(gleb_dem PRIVATE $<$<CONFIG:Release>:-O3> -fno-math-errno -fno-trapping-math)
add_library(gleb_dem_node node.cpp energy_guard.cpp)
gleb_target_defaults(gleb_dem_node)
target_link_libraries(gleb_dem_node PUBLIC gleb_dem gleb_common)
add_executable(dem_node main.cpp)
gleb_target_defaults(dem_node)
target_link_libraries(dem_node PRIVATE gleb_dem_node CLI11::CLI11)
# The pair loop is built for several ISAs (pair_kernel.cpp); without FMA contraction they give
# bitwise the same numbers.
set_source_files_properties(pair_kernel.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(beam_surface.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(integrator.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
