gleb_add_test(NAME spectrum_test SOURCES spectrum_test.cpp LIBS gleb_spectrum LABELS verification)
gleb_add_test(NAME analyze_test SOURCES analyze_test.cpp LIBS gleb_common LABELS verification)
target_compile_definitions(analyze_test PRIVATE GLEB_ANALYZE="$<TARGET_FILE:gleb_analyze>")
add_dependencies(analyze_test gleb_analyze)
