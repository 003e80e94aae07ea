# Spectra of recorded beam motion and the closed-form frequencies they are compared with.
pkg_check_modules(FFTW REQUIRED IMPORTED_TARGET fftw3)
add_library(gleb_spectrum spectrum.cpp)
gleb_target_defaults(gleb_spectrum)
target_link_libraries(gleb_spectrum PUBLIC gleb_common PRIVATE PkgConfig::FFTW)

# The equivalent composite beam (paper §5.3, docs/ecb.md): closed forms, frequency, E1 inversion.
add_library(gleb_analysis_ecb ecb.cpp)
gleb_target_defaults(gleb_analysis_ecb)
target_link_libraries(gleb_analysis_ecb PUBLIC Eigen3::Eigen)
# Damped-sine fit of free vibration (frequency, decay rate, with standard errors).
add_library(gleb_damped_sine damped_sine.cpp ringing.cpp)
gleb_target_defaults(gleb_damped_sine)
target_link_libraries(gleb_damped_sine PUBLIC gleb_spectrum PRIVATE Eigen3::Eigen)
# Lock-in amplitude and phase at a drive frequency, and the steady-state detector (forced
# vibration).
add_library(gleb_lockin lockin.cpp)
gleb_target_defaults(gleb_lockin)
target_link_libraries(gleb_lockin PRIVATE Eigen3::Eigen)
