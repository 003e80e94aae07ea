add_executable(gleb_summary summary.cpp)
gleb_target_defaults(gleb_summary)
target_link_libraries(gleb_summary PRIVATE gleb_common CLI11::CLI11)
