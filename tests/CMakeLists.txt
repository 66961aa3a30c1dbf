include(GoogleTest)

# Unit tests: one binary, every tests/unit/**/*.cpp (a file per unit, in the folders of
# src/), each test a CTest entry labelled "unit".
file(GLOB_RECURSE UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(unit_tests ${UNIT_TEST_SOURCES})
target_link_libraries(unit_tests PRIVATE greenmps_core GTest::gtest GTest::gtest_main)
target_compile_definitions(unit_tests PRIVATE GREENMPS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The unit tests run two at a time (or beside a one-thread run) with OpenMP's default team of
# one thread per core: spinning threads that share a core crawl (a 0.2 s test took 125 s), so
# waiting threads sleep instead. Their speed is not what they test.
gtest_discover_tests(unit_tests PROPERTIES LABELS unit ENVIRONMENT OMP_WAIT_POLICY=PASSIVE
                     DISCOVERY_TIMEOUT 60)

find_program(SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SYSTEM_PYTHON)
  find_program(SYSTEM_PYTHON NAMES python3)
endif()
set(GREENMPS_PYTHON ${SYSTEM_PYTHON} PARENT_SCOPE)

# The VTU writer read back by an independent reader (VTK's, through Debian's python3-vtk9).
add_executable(write_sample_vtu tools/write_sample_vtu.cpp)
target_link_libraries(write_sample_vtu PRIVATE greenmps_core)
set(_vtu ${CMAKE_CURRENT_BINARY_DIR}/sample_vtu)
add_test(NAME vtu_write_sample
         COMMAND write_sample_vtu ${_vtu}.vtu ${_vtu}_expected.csv ${_vtu}.pvd)
add_test(NAME vtu_reader_check
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/check_vtu.py
                 ${_vtu}.vtu ${_vtu}_expected.csv --time 0.125)
add_test(NAME vtu_pvd_check
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/check_vtu.py --pvd ${_vtu}.pvd)
set_tests_properties(vtu_write_sample PROPERTIES FIXTURES_SETUP sample_vtu LABELS unit)
set_tests_properties(vtu_reader_check vtu_pvd_check PROPERTIES FIXTURES_REQUIRED sample_vtu LABELS unit)

# tools/plot_geometry.py on the initial state of the hydrostatic case (Debian python3 + vtk9/matplotlib).
add_test(NAME plot_geometry
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/test_plot_geometry.py
                 $<TARGET_FILE:greenmps> ${CMAKE_CURRENT_BINARY_DIR}/plot_geometry_run)
set_tests_properties(plot_geometry PROPERTIES LABELS unit TIMEOUT 120)

# The layers depend one way (scripts/check-layers.py, ARCHITECTURE.md): the tree as it is, and
# the check itself on trees with each kind of violation.
add_test(NAME layers
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_SOURCE_DIR}/scripts/check-layers.py ${CMAKE_SOURCE_DIR})
add_test(NAME check_layers_refuses
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/test_check_layers.py)
set_tests_properties(layers check_layers_refuses PROPERTIES LABELS unit)

# --- Validation: shipped cases run for real and are compared with references -------------
set(VAL ${CMAKE_CURRENT_BINARY_DIR}/validation)
set(VAL_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/validation)

# greenmps bench refuses a --json it cannot write, before it computes anything.
add_test(NAME bench_refuses_unwritable_json
         COMMAND greenmps bench --resolution 16 --steps 1
                 --json ${CMAKE_BINARY_DIR}/no-such-folder/bench.json)
set_tests_properties(bench_refuses_unwritable_json PROPERTIES LABELS reliability
                     PASS_REGULAR_EXPRESSION "cannot write --json .*no-such-folder")
# ... and a --case without [green_water], whose resolution it cannot set, naming the fix.
add_test(NAME bench_refuses_case_without_green_water
         COMMAND greenmps bench --case ${CMAKE_SOURCE_DIR}/cases/hydrostatic.toml --steps 1
                 --json ${CMAKE_CURRENT_BINARY_DIR}/bench-hydrostatic.json)
set_tests_properties(bench_refuses_case_without_green_water PROPERTIES LABELS reliability
                     PASS_REGULAR_EXPRESSION "has no \\[green_water\\] table.*cases/green-water")

# Every shipped case validates and builds its particles.
file(GLOB SHIPPED_CASES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cases/*.toml
     ${CMAKE_SOURCE_DIR}/cases/green-water/*.toml ${CMAKE_SOURCE_DIR}/cases/mechanism/*.toml)
foreach(case ${SHIPPED_CASES})
  get_filename_component(name ${case} NAME_WE)
  add_test(NAME check_case_${name}
           COMMAND greenmps check ${case} --out ${VAL}/check/${name})
  set_tests_properties(check_case_${name} PROPERTIES LABELS validation
                       PASS_REGULAR_EXPRESSION "particles: total=[0-9]+ fluid=[0-9]+ wall=[0-9]+ dummy=[0-9]+")
endforeach()

# The command line: without a command, the help; a mistyped command is named, with the
# nearest one.
add_test(NAME cli_no_command COMMAND greenmps)
set_tests_properties(cli_no_command PROPERTIES LABELS reliability
                     PASS_REGULAR_EXPRESSION "Usage: greenmps .*Subcommands:.*run.*check.*study.*report")
add_test(NAME cli_unknown_command COMMAND greenmps chek cases/hydrostatic.toml)
set_tests_properties(cli_unknown_command PROPERTIES LABELS reliability
                     PASS_REGULAR_EXPRESSION "^greenmps: unknown command \"chek\" \\(did you mean \"check\"\\?\\); the commands: run, check, bench, study, report")

# A usage error (a value out of range, flags that exclude each other) exits 2, as a bad case
# file does, not with CLI11's own codes (105, 108).
add_test(NAME cli_usage_error_exits_2
         COMMAND sh -c "\"$0\" run x.toml --threads 0; a=$?; \"$0\" run x.toml --resume --overwrite; \
b=$?; test $a -eq 2 && test $b -eq 2" $<TARGET_FILE:greenmps>)
set_tests_properties(cli_usage_error_exits_2 PROPERTIES LABELS reliability)

# check names the elements --set addresses, and --set reaches a generated probe by name.
add_test(NAME check_set_generated_probe
         COMMAND greenmps check ${CMAKE_SOURCE_DIR}/cases/green-water/c4-none.toml
                 --set probe.pressure_c0.radius=3 --out ${VAL}/check/set-generated-probe)
set_tests_properties(check_set_generated_probe PROPERTIES LABELS validation
                     PASS_REGULAR_EXPRESSION "probes \\(5\\): wall_a0, deck_b0, pressure_c0, wave_wp0, volume_r0")
# check says how long a case settles before t = 0, in steps (those left undamped too), and
# counts them in its estimate (30 000 settling + 10 000 run steps of 4 389 particles =
# 1.76e+08 particle-steps).
add_test(NAME check_settle
         COMMAND greenmps check ${CMAKE_SOURCE_DIR}/cases/hydrostatic.toml --set settle.time=6
                 --set settle.free_time=2 --out ${VAL}/check/settle)
set_tests_properties(check_settle PROPERTIES LABELS validation
                     PASS_REGULAR_EXPRESSION "settle: 6 s before t = 0 \\(30000 steps of dt, velocities damped, tau = 0.2 s; the last 10000 undamped\\).*1.76e\\+08 particle-steps")
# check lists the [method] keys that differ from the defaults, and says when none does.
add_test(NAME check_method_defaults
         COMMAND greenmps check ${CMAKE_SOURCE_DIR}/cases/hydrostatic.toml --out ${VAL}/check/method-defaults)
set_tests_properties(check_method_defaults PROPERTIES LABELS validation
                     PASS_REGULAR_EXPRESSION "\nmethod: the defaults \\(docs/case-format.md\\)\n")
add_test(NAME check_method_changes
         COMMAND greenmps check ${CMAKE_SOURCE_DIR}/cases/hydrostatic.toml --set method.surface_band=0.01
                 --set method.collision=none --out ${VAL}/check/method-changes)
set_tests_properties(check_method_changes PROPERTIES LABELS validation
                     PASS_REGULAR_EXPRESSION "\nmethod: differs from the defaults \\(docs/case-format.md\\): surface_band = 0.01, collision = \"none\"\n")
add_test(NAME check_set_unknown_generated_probe
         COMMAND greenmps check ${CMAKE_SOURCE_DIR}/cases/green-water/c4-none.toml
                 --set probe.c0.radius=3 --out ${VAL}/check/set-unknown-generated-probe)
set_tests_properties(check_set_unknown_generated_probe PROPERTIES LABELS validation
                     PASS_REGULAR_EXPRESSION "^--set probe.c0.radius=3:0: cannot set probe.c0.radius: there is no probe named .c0. .probes: .wall_a0.")

# Hydrostatics (SPEC §4, §6): pressure at a point, wall and floor forces after 0.5 s, and the
# largest fluid speed below 1 % of sqrt(gH) without growing (the case's hexagonal rows, settled
# 6 s before t = 0: docs/validation.md).
add_test(NAME run_hydrostatic
         COMMAND greenmps run ${CMAKE_SOURCE_DIR}/cases/hydrostatic.toml --out ${VAL}/hydrostatic --threads 2
                 --overwrite)
add_test(NAME validate_hydrostatic
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/hydrostatic.py ${VAL}/hydrostatic
                 --table ${VAL}/hydrostatic.md --plot ${VAL}/hydrostatic.png)
# Runs with --threads 2 reserve both cores: OpenMP threads sharing a core spin and crawl.
set_tests_properties(run_hydrostatic PROPERTIES FIXTURES_SETUP hydrostatic LABELS validation TIMEOUT 900 PROCESSORS 2)
set_tests_properties(validate_hydrostatic PROPERTIES FIXTURES_REQUIRED hydrostatic LABELS validation)
# Its growth check on synthetic series: a stationary motion with the runs' correlation is
# rarely called growing, a rise and an instability are found.
add_test(NAME speed_trend
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/test_speed_trend.py)
set_tests_properties(speed_trend PROPERTIES LABELS unit)

# Dry-bed dam break against Martin & Moyce (1952): the front within 0.3 in Z for T <= 2.5
# (measured 0.292, docs/validation.md) and the invariants, asserted.
add_test(NAME run_dam_break
         COMMAND greenmps run ${CMAKE_SOURCE_DIR}/cases/dam-break.toml --out ${VAL}/dam-break --threads 2
                 --overwrite)
add_test(NAME validate_dam_break
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/dam_break.py ${VAL}/dam-break
                 --table ${VAL}/dam-break.md --plot ${VAL}/dam-break.png)
set_tests_properties(run_dam_break PROPERTIES FIXTURES_SETUP dam_break LABELS validation TIMEOUT 900 PROCESSORS 2)
set_tests_properties(validate_dam_break PROPERTIES FIXTURES_REQUIRED dam_break LABELS validation)
# log.txt's largest speed and the fastest particle's position against every snapshot of that
# run, read by VTK's reader (python/check_log_fastest.py).
add_test(NAME log_fastest_dam_break
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/check_log_fastest.py
                 ${VAL}/dam-break --min-snapshots 10)
set_tests_properties(log_fastest_dam_break PROPERTIES FIXTURES_REQUIRED dam_break LABELS validation)

# The mechanism of C1's deficit (issue 43, docs/history/c1-mechanism.md): a standing wave, the
# first sloshing mode at C1's depth, against linear wave theory. The corrected pressure
# gradient keeps its period within 3 % and 0.9 of its amplitude per period (measured -1.0 %,
# 0.97); the default "sum" damps it (0.41 kept per period, -17 %: not asserted, recorded).
add_test(NAME run_standing_wave_corrected
         COMMAND greenmps run ${CMAKE_SOURCE_DIR}/cases/mechanism/standing-wave.toml
                 --out ${VAL}/standing-wave-corrected --threads 2 --overwrite
                 --set "method.pressure_gradient=\"corrected\"" --set time.snapshot_interval=0)
add_test(NAME validate_standing_wave_corrected
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/standing_wave.py ${VAL}/standing-wave-corrected)
set_tests_properties(run_standing_wave_corrected PROPERTIES FIXTURES_SETUP standing_wave
                     LABELS validation TIMEOUT 600 PROCESSORS 2)
set_tests_properties(validate_standing_wave_corrected PROPERTIES FIXTURES_REQUIRED standing_wave
                     LABELS validation)

# Same case, 1 and 2 threads: byte-identical series (the hydrostatic case with a short
# settling before t = 0, damped then free, and the surface test's band; the dam break with
# the higher-order PPE Laplacian).
add_test(NAME determinism_hydrostatic
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/determinism.py $<TARGET_FILE:greenmps>
                 ${CMAKE_SOURCE_DIR}/cases/hydrostatic.toml ${VAL}/determinism-hydrostatic
                 --set time.end=0.05 --set time.snapshot_interval=0 --set settle.time=0.02
                 --set settle.free_time=0.01 --set method.surface_band=0.01)
add_test(NAME determinism_dam_break
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/determinism.py $<TARGET_FILE:greenmps>
                 ${CMAKE_SOURCE_DIR}/cases/dam-break.toml ${VAL}/determinism-dam-break
                 --set time.end=0.08 --set time.snapshot_interval=0
                 --set "method.ppe_laplacian=\"higher-order\"")
set_tests_properties(determinism_hydrostatic determinism_dam_break PROPERTIES LABELS validation TIMEOUT 600 PROCESSORS 2)

# The golden record (tests/validation/golden.json): the SHA-256 of every series and snapshot of
# the dam break to 0.3 s, the hydrostatic case to 0.6 s and C4 at h1/l0 = 16 to 0.6 s, so that
# a change meant to change no result is shown to change none. Skipped (77) on a compiler or CPU
# other than the record's; `golden.py GREENMPS DIR --regenerate` rewrites it, only in a commit
# that means to change the results and says why.
add_test(NAME golden_record
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/golden.py $<TARGET_FILE:greenmps> ${VAL}/golden)
set_tests_properties(golden_record PROPERTIES LABELS validation TIMEOUT 900 PROCESSORS 2
                     SKIP_RETURN_CODE 77)

# [settle] against its closed form: a blob translating without gravity keeps its mean velocity
# u0 exp(-N dt/tau) and displacement to rounding (the forces between particles cancel in pairs),
# and with the last M steps free (settle.free_time) u0 exp(-(N - M) dt/tau); with
# courant_action = "adapt" the settling keeps the fixed step and the run adapts from its first
# step after t = 0.
add_test(NAME settle_translation
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/settle.py $<TARGET_FILE:greenmps>
                 ${VAL}/settle-translation)
set_tests_properties(settle_translation PROPERTIES LABELS validation TIMEOUT 120)

# --- Reliability (docs/reliability.md) ------------------------------------------------------
set(REL ${CMAKE_CURRENT_BINARY_DIR}/reliability)
set(REL_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/reliability)
# Every malformed or hostile case in tests/bad-cases/ (and a few generated ones) is refused by
# `check` with one FILE:LINE: line and exit 2, within 10 s each. Labelled unit: the sanitizer
# build runs it too.
add_test(NAME bad_cases
         COMMAND ${SYSTEM_PYTHON} -B ${REL_SCRIPTS}/bad_cases.py $<TARGET_FILE:greenmps>
                 ${CMAKE_CURRENT_SOURCE_DIR}/bad-cases ${REL}/bad-cases)
set_tests_properties(bad_cases PROPERTIES LABELS "unit;reliability" TIMEOUT 300)
# Checkpoint + SIGTERM / kill -9 + --resume: series, snapshots and final state byte-identical
# to an uninterrupted run. Hydrostatic inside its gravity ramp (the solver's own time; the
# ramp begins with a short settling before t = 0 and goes on after it), and the dam break
# with Courant-adapted dt (the last speed).
add_test(NAME resume_hydrostatic
         COMMAND ${SYSTEM_PYTHON} -B ${REL_SCRIPTS}/resume.py $<TARGET_FILE:greenmps>
                 ${CMAKE_SOURCE_DIR}/cases/hydrostatic.toml ${REL}/resume-hydrostatic
                 --set time.end=0.16 --set time.checkpoint_interval=0.04
                 --set time.snapshot_interval=0.02 --set settle.time=0.03
                 --set settle.free_time=0.01 --set method.surface_band=0.01)
add_test(NAME resume_dam_break_adapt
         COMMAND ${SYSTEM_PYTHON} -B ${REL_SCRIPTS}/resume.py $<TARGET_FILE:greenmps>
                 ${CMAKE_SOURCE_DIR}/cases/dam-break.toml ${REL}/resume-dam-break
                 --set time.end=0.07 --set time.checkpoint_interval=0.02
                 --set time.snapshot_interval=0.01 --set time.courant_action=adapt
                 --set time.courant_max=0.02)
set_tests_properties(resume_hydrostatic resume_dam_break_adapt PROPERTIES
                     LABELS reliability TIMEOUT 300)
# Guarded runs: PPE failures, overflow, particles leaving, Courant warning, SIGINT; each
# with its diagnostic, status, kept series and failure snapshot.
add_test(NAME guards_dam_break
         COMMAND ${SYSTEM_PYTHON} -B ${REL_SCRIPTS}/guards.py $<TARGET_FILE:greenmps>
                 ${CMAKE_SOURCE_DIR}/cases/dam-break.toml ${REL}/guards)
set_tests_properties(guards_dam_break PROPERTIES LABELS reliability TIMEOUT 300)
# A probe the water never reaches (a pressure point and a volume box in the air): the run
# warns of each, with its line, on stderr and in log.txt; the probe in the water is not named.
add_test(NAME run_silent_probes
         COMMAND greenmps run ${REL_SCRIPTS}/silent-probes.toml --threads 1 --overwrite
                 --out ${REL}/silent-probes)
set_tests_properties(run_silent_probes PROPERTIES LABELS reliability
                     PASS_REGULAR_EXPRESSION "greenmps: warning: [^\n]*silent-probes.toml:32: probe \"air\" read 0 in all 6 samples to t = 0.01 s: no particle within its radius 2.1 l0 of the point \\(0.05, 0.08\\) carried a pressure[^\n]*\ngreenmps: warning: [^\n]*silent-probes.toml:37: probe \"dry\" read 0 in all 6 samples"
                     FAIL_REGULAR_EXPRESSION "probe \"bottom\" read 0")
# The run folder: a second run into it is refused (--overwrite replaces it), a folder in use
# by a live run is refused, a refused resume leaves every file as it was.
add_test(NAME run_folder_dam_break
         COMMAND ${SYSTEM_PYTHON} -B ${REL_SCRIPTS}/folder.py $<TARGET_FILE:greenmps>
                 ${CMAKE_SOURCE_DIR}/cases/dam-break.toml ${REL}/folder)
set_tests_properties(run_folder_dam_break PROPERTIES LABELS reliability TIMEOUT 300)
# A disk that fills up during a run (an LD_PRELOAD shim makes every write fail with ENOSPC
# past a byte budget): the run stops as failed naming the file, keeps its checkpoints whole,
# and the advice it prints (--resume, or --overwrite) gives the uninterrupted run's files.
# Not under the sanitizers, whose runtime must come first in the preload list.
if(NOT GREENMPS_SANITIZE)
  enable_language(C)
  add_library(disk_full_shim MODULE tools/disk_full.c)
  target_compile_definitions(disk_full_shim PRIVATE _GNU_SOURCE)  # RTLD_NEXT
  target_link_libraries(disk_full_shim PRIVATE ${CMAKE_DL_LIBS})
  add_test(NAME disk_full_dam_break
           COMMAND ${SYSTEM_PYTHON} -B ${REL_SCRIPTS}/disk_full.py $<TARGET_FILE:greenmps>
                   $<TARGET_FILE:disk_full_shim> ${CMAKE_SOURCE_DIR}/cases/dam-break.toml
                   ${REL}/disk-full)
  set_tests_properties(disk_full_dam_break PROPERTIES LABELS reliability TIMEOUT 300)
endif()

# Green water, C1 and C4 without protection at the shipped resolution (h1/l0 = 32), 2.0 s:
# both ship water onto the deck, C4's deck load is several times C1's (paper: ~10x), the
# embarked volume starts at zero and is never negative.
foreach(event c1 c4)
  add_test(NAME run_${event}_none
           COMMAND greenmps run ${CMAKE_SOURCE_DIR}/cases/green-water/${event}-none.toml
                   --out ${VAL}/${event}-none --threads 2 --set time.snapshot_interval=0.1
                   --overwrite)
  set_tests_properties(run_${event}_none PROPERTIES FIXTURES_SETUP green_water LABELS validation
                       TIMEOUT 1500 PROCESSORS 2)
endforeach()
add_test(NAME validate_green_water
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/green_water.py ${VAL}/c1-none ${VAL}/c4-none
                 --table ${VAL}/green-water.md --plot ${VAL}/green-water.png)
set_tests_properties(validate_green_water PROPERTIES FIXTURES_REQUIRED green_water LABELS validation)

# A protection against its unprotected reference: the solid vertical plate of lb = 0.075 m
# nearly removes the C1 impulse on the protected wall (paper: 100 %; asserted >= 90 %).
add_test(NAME run_c1_solid_vertical_075
         COMMAND greenmps run ${CMAKE_SOURCE_DIR}/cases/green-water/c1-solid-vertical-075.toml
                 --out ${VAL}/c1-solid-vertical-075 --threads 2 --set time.end=1.3
                 --set time.snapshot_interval=0.1 --overwrite)
set_tests_properties(run_c1_solid_vertical_075 PROPERTIES FIXTURES_SETUP protection_c1
                     LABELS validation TIMEOUT 1500 PROCESSORS 2)
add_test(NAME validate_protection_c1
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/protection.py ${VAL}/c1-none
                 ${VAL}/c1-solid-vertical-075 --min-reduction 90 --table ${VAL}/protection-c1.md)
set_tests_properties(validate_protection_c1 PROPERTIES FIXTURES_REQUIRED "green_water;protection_c1"
                     LABELS validation)

# Still water at h0 = h1 in the green-water geometry, 1 s: the structure's wetted front face
# carries rho g h1^2/2 within 5 %, the dry a0, deck and protection carry nothing.
add_test(NAME run_green_water_still
         COMMAND greenmps run ${CMAKE_SOURCE_DIR}/cases/green-water-still.toml
                 --out ${VAL}/green-water-still --threads 2 --overwrite)
set_tests_properties(run_green_water_still PROPERTIES FIXTURES_SETUP green_water_still
                     LABELS validation TIMEOUT 900 PROCESSORS 2)
add_test(NAME validate_green_water_still
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/still_water.py ${VAL}/green-water-still
                 --table ${VAL}/green-water-still.md)
set_tests_properties(validate_green_water_still PROPERTIES FIXTURES_REQUIRED green_water_still
                     LABELS validation)

# --- Study and report (SPEC §7 study/report; docs/guide.md) -------------------------------
# The report's arithmetic against hand-computed series.
add_test(NAME report_metrics
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/test_report.py
                 $<TARGET_FILE:greenmps>)
set_tests_properties(report_metrics PROPERTIES LABELS unit)
# `greenmps report` on the committed records gives every committed report's tables byte for
# byte (docs/study/README.md, "The reports"), its facts from `greenmps facts`.
add_test(NAME report_records
         COMMAND ${SYSTEM_PYTHON} -B ${VAL_SCRIPTS}/report_records.py $<TARGET_FILE:greenmps>
                 ${VAL}/report-records)
set_tests_properties(report_records PROPERTIES LABELS validation TIMEOUT 300)
# A tiny two-member study: list, run (2 jobs), skip, changed refused, kill -9 + resume
# byte-identical, Slurm scripts run as Slurm runs them, bad study files.
# With the disk-full shim (not under the sanitizers), a member whose disk fills is resumed.
if(GREENMPS_SANITIZE)
  set(STUDY_SHIM "")
else()
  set(STUDY_SHIM $<TARGET_FILE:disk_full_shim>)
endif()
add_test(NAME study_end_to_end
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/study/test_study.py
                 $<TARGET_FILE:greenmps> ${CMAKE_CURRENT_BINARY_DIR}/study ${STUDY_SHIM})
set_tests_properties(study_end_to_end PROPERTIES LABELS validation TIMEOUT 600 PROCESSORS 2)
# The shipped studies expand and every member validates (--list runs nothing).
foreach(study example paper convergence ensemble slats deck-height plates-128 timestep-64
              plate-level)
  add_test(NAME check_study_${study}
           COMMAND greenmps study ${CMAKE_SOURCE_DIR}/studies/${study}.toml --list)
  set_tests_properties(check_study_${study} PROPERTIES LABELS validation)
endforeach()
set_tests_properties(check_study_example PROPERTIES
                     PASS_REGULAR_EXPRESSION "study example: 2 members")
set_tests_properties(check_study_paper PROPERTIES PASS_REGULAR_EXPRESSION "study paper: 24 members")
set_tests_properties(check_study_convergence PROPERTIES PASS_REGULAR_EXPRESSION "study convergence: 8 members")
set_tests_properties(check_study_ensemble PROPERTIES PASS_REGULAR_EXPRESSION "study ensemble: 57 members")
set_tests_properties(check_study_slats PROPERTIES PASS_REGULAR_EXPRESSION "study slats: 5 members")
set_tests_properties(check_study_deck-height PROPERTIES
                     PASS_REGULAR_EXPRESSION "study deck-height: 16 members")
set_tests_properties(check_study_plates-128 PROPERTIES
                     PASS_REGULAR_EXPRESSION "study plates-128: 2 members")
set_tests_properties(check_study_timestep-64 PROPERTIES
                     PASS_REGULAR_EXPRESSION "study timestep-64: 9 members")
set_tests_properties(check_study_plate-level PROPERTIES
                     PASS_REGULAR_EXPRESSION "study plate-level: 6 members")
# The emitted Slurm array on a real single-node Slurm (Debian's slurmctld, slurmd, munge,
# started privately by the test); skipped (77) when not root or Slurm is not installed.
add_test(NAME study_slurm_cluster
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/study/slurm_cluster.py
                 $<TARGET_FILE:greenmps> ${CMAKE_CURRENT_SOURCE_DIR}/study/tiny.toml
                 ${CMAKE_CURRENT_BINARY_DIR}/slurm)
set_tests_properties(study_slurm_cluster PROPERTIES LABELS validation TIMEOUT 420
                     SKIP_RETURN_CODE 77 PROCESSORS 2)
