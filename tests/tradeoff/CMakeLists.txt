# The speed/accuracy trade tool (tools/tradeoff*), its damped-sine fit and the scene overrides.
gleb_add_test(NAME damped_sine_test SOURCES damped_sine_test.cpp LIBS gleb_damped_sine
              LABELS verification)
gleb_add_test(NAME ringing_test SOURCES ringing_test.cpp LIBS gleb_damped_sine LABELS unit)
gleb_add_test(NAME tradeoff_core_test SOURCES tradeoff_core_test.cpp scene_override_test.cpp
              LIBS gleb_tradeoff_core gleb_common LABELS unit)
gleb_add_test(NAME tradeoff_tool_test SOURCES tradeoff_tool_test.cpp LIBS gleb_common
              LABELS integration TIMEOUT 300)
target_compile_definitions(tradeoff_tool_test PRIVATE
                           GLEB_TRADEOFF="$<TARGET_FILE:gleb_tradeoff>"
                           GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(tradeoff_tool_test gleb_tradeoff)
