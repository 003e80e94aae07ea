# Independent modal-superposition reference for the beam + midspan point-mass problem.
add_library(gleb_reference point_mass_modal.cpp)
target_include_directories(gleb_reference PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gleb_reference PUBLIC Eigen3::Eigen)
target_compile_options(gleb_reference PRIVATE -Wall -Wextra -Wpedantic -Werror)

gleb_add_test(NAME reference_point_mass_test SOURCES point_mass_modal_test.cpp
              LIBS gleb_reference LABELS verification)
