# tools/plot_run.py: Debian's /usr/bin/python3 with python3-numpy, -h5py and -matplotlib.
set(_plots_env "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
add_test(NAME plots_chain_rule COMMAND /usr/bin/python3 -m unittest -v test_chains
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME plots_plot_run COMMAND /usr/bin/python3 -m unittest -v test_plot_run
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(plots_chain_rule plots_plot_run PROPERTIES LABELS integration
                     ENVIRONMENT "${_plots_env}" TIMEOUT 300)
# A real short run, then its plots (the run writes out/layer_159_chains.h5 in the build tree).
add_test(NAME plots_real_run
         COMMAND bash -c "$<TARGET_FILE:gleb_inprocess> --quiet --overwrite ${CMAKE_SOURCE_DIR}/scenes/layer_159_chains.toml && /usr/bin/python3 -m unittest -v test_real_run"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(plots_real_run PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "${_plots_env};PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}")
