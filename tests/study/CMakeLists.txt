# The paper study's pipeline on four shortened runs (gleb_study paper --quick), then its report
# checked, then the study again: nothing is rerun. And the paper scenes match their generator.
add_test(NAME StudyQuick.RunsReportsAndResumes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_study_quick.py
                 ${CMAKE_BINARY_DIR}/tools/gleb_study ${CMAKE_CURRENT_BINARY_DIR}/quick)
set_tests_properties(StudyQuick.RunsReportsAndResumes PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
add_test(NAME PaperScenes.MatchTheirGenerator
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scenes/paper/generate.py --check)
add_test(NAME PaperScenes.AllPassTheSceneCheck
         COMMAND bash -c "for s in ${CMAKE_SOURCE_DIR}/scenes/paper/*.toml; do $<TARGET_FILE:coordinator> --scene $s --check > /dev/null || { echo \"refused: $s\"; exit 1; }; done")
set_tests_properties(PaperScenes.MatchTheirGenerator PROPERTIES LABELS unit TIMEOUT 60
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
# Runs the coordinator binary, which the sanitizer build (unit and verification tests) lacks.
set_tests_properties(PaperScenes.AllPassTheSceneCheck PROPERTIES LABELS integration TIMEOUT 60)
# The quick study's two 159-disk runs on a real single-node Slurm (issue 17): munged, slurmctld
# and slurmd started by the test as root in a scratch directory, inside a private network
# namespace; --dry-run, submission, collection into the report, nothing resubmitted, a task
# stopped by scancel resumed from its checkpoint by the resubmission. Skipped (exit 77) when not
# root or Debian's slurmctld, slurmd, slurm-client and munge are not installed.
add_test(NAME StudySlurm.QuickStudySubmittedRunAndReported
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm_quick.py
                 ${CMAKE_BINARY_DIR}/tools/gleb_study ${CMAKE_CURRENT_BINARY_DIR}/slurm)
set_tests_properties(StudySlurm.QuickStudySubmittedRunAndReported PROPERTIES
                     LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77
                     ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
# The forced-vibration study's pipeline (gleb_study forced --quick, issue 16): two short sweeps
# of the 159-disk layer's supports, their report and figures, no rerun.
add_test(NAME StudyForcedQuick.SweepsReportsAndSkips
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_forced_quick.py
                 ${CMAKE_BINARY_DIR}/tools/gleb_study ${CMAKE_CURRENT_BINARY_DIR}/forced_quick)
set_tests_properties(StudyForcedQuick.SweepsReportsAndSkips PROPERTIES LABELS integration
                     TIMEOUT 300 ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
# The particle-size study (issue 16): its packings hold the 159-disk layer's height and mass to
# 1 % as the DEM builds them (each scene of scenes/size/ run for one window), and its pipeline
# (gleb_study size --quick: three short runs, their report and figures, no rerun).
add_test(NAME SizePackings.HoldTheHeightAndMassOfThe159DiskLayer
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_size_packings.py
                 $<TARGET_FILE:gleb_inprocess> ${CMAKE_SOURCE_DIR}/scenes
                 ${CMAKE_CURRENT_BINARY_DIR}/size_packings)
set_tests_properties(SizePackings.HoldTheHeightAndMassOfThe159DiskLayer PROPERTIES
                     LABELS integration TIMEOUT 300 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
add_test(NAME StudySizeQuick.RunsReportsAndSkips
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_size_quick.py
                 ${CMAKE_BINARY_DIR}/tools/gleb_study ${CMAKE_CURRENT_BINARY_DIR}/size_quick)
set_tests_properties(StudySizeQuick.RunsReportsAndSkips PROPERTIES LABELS integration
                     TIMEOUT 300 ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
