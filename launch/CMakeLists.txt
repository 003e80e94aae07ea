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
