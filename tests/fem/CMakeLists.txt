gleb_add_test(NAME fem_beam_test SOURCES beam_test.cpp LIBS gleb_fem LABELS verification)
gleb_add_test(NAME fem_integrator_test SOURCES integrator_test.cpp LIBS gleb_fem
              LABELS verification)
gleb_add_test(NAME fem_boundary_test SOURCES boundary_test.cpp LIBS gleb_fem LABELS verification)
gleb_add_test(NAME fem_timoshenko_test SOURCES timoshenko_test.cpp LIBS gleb_fem
              LABELS verification)
gleb_add_test(NAME fem_integrator_accuracy_test SOURCES integrator_accuracy_test.cpp
              LIBS gleb_fem LABELS verification)
