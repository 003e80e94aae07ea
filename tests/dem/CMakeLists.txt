gleb_add_test(NAME dem_verification_test SOURCES dem_test.cpp LIBS gleb_dem LABELS verification
              TIMEOUT 300)
target_compile_definitions(dem_verification_test PRIVATE GLEB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
