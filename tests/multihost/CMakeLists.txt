# Multi-host runs on test hosts made of network namespaces (needs root; skipped, saying why,
# without): tests/multihost/net.sh, fake_ssh.sh, launch/run_scene.sh --hosts.
gleb_add_test(NAME multihost_test SOURCES multihost_test.cpp LIBS gleb_common LABELS integration
              TIMEOUT 300)
target_include_directories(multihost_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(multihost_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           GLEB_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(multihost_test coordinator fem_node dem_node logger_node gleb_summary gleb_hosts)
