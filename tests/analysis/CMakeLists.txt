gleb_add_test(NAME spectrum_test SOURCES spectrum_test.cpp LIBS gleb_spectrum LABELS verification)
gleb_add_test(NAME analyze_test SOURCES analyze_test.cpp LIBS gleb_common LABELS verification)
target_compile_definitions(analyze_test PRIVATE GLEB_ANALYZE="$<TARGET_FILE:gleb_analyze>")
add_dependencies(analyze_test gleb_analyze)
# The equivalent composite beam: closed forms and their limits; the two-layer FE check.
gleb_add_test(NAME ecb_test SOURCES ecb_test.cpp LIBS gleb_analysis_ecb LABELS verification)
gleb_add_test(NAME ecb_fe_test SOURCES ecb_fe_test.cpp ecb_fe.cpp LIBS gleb_analysis_ecb gleb_fem
              LABELS verification)
# Lock-in and the steady-state detector: a driven damped oscillator, the bare beam's FEM.
gleb_add_test(NAME lockin_test SOURCES lockin_test.cpp LIBS gleb_lockin gleb_fem
              LABELS verification)
