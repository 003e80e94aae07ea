add_library(gleb_common bus.cpp scene.cpp packing.cpp node_util.cpp node_loop.cpp coupling_scheme.cpp
            h5.cpp wire.cpp stop_signal.cpp checkpoint.cpp)
gleb_target_defaults(gleb_common)
target_include_directories(gleb_common SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(gleb_common PRIVATE OpenSSL::Crypto)
target_link_libraries(gleb_common PUBLIC gleb_lcmtypes tomlplusplus::tomlplusplus Threads::Threads
                      ${HDF5_C_LIBRARIES})
