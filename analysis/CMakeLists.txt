# Spectra of recorded beam motion and the closed-form frequencies they are compared with.
pkg_check_modules(FFTW REQUIRED IMPORTED_TARGET fftw3)
add_library(gleb_spectrum spectrum.cpp)
gleb_target_defaults(gleb_spectrum)
target_link_libraries(gleb_spectrum PUBLIC gleb_common PRIVATE PkgConfig::FFTW)
