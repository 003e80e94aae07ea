gleb_add_test(NAME inspect_test SOURCES inspect_test.cpp LIBS gleb_common LABELS unit)
target_compile_definitions(inspect_test PRIVATE GLEB_INSPECT="$<TARGET_FILE:gleb_inspect>")
add_dependencies(inspect_test gleb_inspect)
