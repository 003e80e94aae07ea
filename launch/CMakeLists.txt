# The in-process launcher is the one program (besides tests) that links several nodes.
add_library(gleb_inprocess_lib inprocess_lib.cpp)
gleb_target_defaults(gleb_inprocess_lib)
target_link_libraries(gleb_inprocess_lib PUBLIC gleb_coordinator gleb_dem_node gleb_fem_node
                      gleb_logger)
add_executable(gleb_inprocess inprocess.cpp)
gleb_target_defaults(gleb_inprocess)
target_link_libraries(gleb_inprocess PRIVATE gleb_inprocess_lib CLI11::CLI11)
# The multi-host launch plan from a hosts file (launch/run_scene.sh --hosts, docs/multihost.md).
add_executable(gleb_hosts hosts.cpp)
gleb_target_defaults(gleb_hosts)
target_link_libraries(gleb_hosts PRIVATE tomlplusplus::tomlplusplus CLI11::CLI11)
# coupling.scheme = "implicit": the DEM and FEM libraries iterated per window in one process
# (launch/implicit.hpp); not a node on the bus.
add_library(gleb_implicit_lib implicit.cpp)
gleb_target_defaults(gleb_implicit_lib)
target_link_libraries(gleb_implicit_lib PUBLIC gleb_dem gleb_dem_node gleb_fem_node gleb_common)
add_executable(gleb_implicit implicit_main.cpp)
gleb_target_defaults(gleb_implicit)
target_link_libraries(gleb_implicit PRIVATE gleb_implicit_lib CLI11::CLI11)
