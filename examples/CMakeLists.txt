# Every example is one readable file (plus cli.hpp and cli.cpp, their command lines: CLI11 with strict
# numbers, ranges, checked paths and one error-to-exit-code wrapper; train_rlmpc keeps its ~45
# flags in train_rlmpc_flags.hpp and its printing in train_rlmpc_report.hpp), built with the project's
# optimisation flags (-O3, and -march=native when RLMPC_NATIVE) because their timing and cost
# figures are quoted in docs/. CLI11 (header-only, Debian libcli11-dev, tools/install-deps.sh) is
# the examples' dependency only: the library target rlmpc never links it.
find_package(CLI11 CONFIG REQUIRED)
# CLI11 is header-only and costs ~7 s of compile in every file that includes it; only cli.cpp
# does, compiled once (at -O2: parsing a command line is not where the examples' time goes).
add_library(rlmpc_example_cli STATIC cli.cpp)
rlmpc_project_target(rlmpc_example_cli)
target_link_libraries(rlmpc_example_cli PRIVATE CLI11::CLI11)
# Largest compile first (make starts them in this order; on 2 cores a large one started last
# runs alone at the end of the build: docs/architecture.md, "Build time").
set(RLMPC_EXAMPLES train_rlmpc double_integrator train_nnmpc qube_model pendulum_compare
                   hardware_loop reference_downsampling)
foreach(example ${RLMPC_EXAMPLES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${example}.cpp)
    add_executable(${example} ${example}.cpp)
    rlmpc_project_target(${example} OPTIMIZED)
    target_link_libraries(${example} PRIVATE rlmpc_example_cli)
    target_compile_definitions(${example} PRIVATE
      RLMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()

# The examples refuse bad command lines, paths and files with a message naming the flag and
# exit code 2 (examples/cli.hpp); --help exits 0. Each case runs the example through
# expect_exit.cmake, which checks both the exit code and the message (ctest -L hostile).
if(RLMPC_BUILD_TESTS)
  set(rlmpc_scratch ${CMAKE_CURRENT_BINARY_DIR}/hostile)
  file(MAKE_DIRECTORY ${rlmpc_scratch})
  set(rlmpc_shipped_nnmpc ${CMAKE_CURRENT_SOURCE_DIR}/weights/nnmpc_qube_float.rlw)
  # rlmpc_example_expect(<name> <example> <exit code> <regex> [SETUP <sh command>] ARGS <args...>)
  # (SETUP: no ';' in it, CMake would split the command there)
  function(rlmpc_example_expect name example code regex)
    cmake_parse_arguments(ARG "" "SETUP" "ARGS" ${ARGN})
    set(setup)
    if(ARG_SETUP)
      set(setup "-DSETUP=${ARG_SETUP}")
    endif()
    add_test(NAME example_flags.${name}
             COMMAND ${CMAKE_COMMAND} "-DCODE=${code}" "-DMATCH=${regex}" ${setup}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake -- $<TARGET_FILE:${example}> ${ARG_ARGS})
    set_tests_properties(example_flags.${name} PROPERTIES LABELS "examples;hostile")
  endfunction()

  foreach(example ${RLMPC_EXAMPLES})
    rlmpc_example_expect(help.${example} ${example} 0 "Usage: ${example}.*--help" ARGS --help)
  endforeach()
  rlmpc_example_expect(help_describes_ranges train_rlmpc 0 "--tau NUMBER=0.005 +soft target update factor; range \\(0, 1\\]"
                       ARGS --help)

  # Unknown and misspelt flags, unknown choices.
  rlmpc_example_expect(unknown_flag pendulum_compare 2 "--frobnicate: unknown flag" ARGS --frobnicate)
  rlmpc_example_expect(misspelt_flag reference_downsampling 2 "--strat: unknown flag \\(did you mean --start\\?\\)"
                       ARGS --strat 5)
  rlmpc_example_expect(misspelt_flag_train train_rlmpc 2 "--episode: unknown flag \\(did you mean --episodes\\?\\)"
                       ARGS --episode 3)
  rlmpc_example_expect(flag_without_value train_nnmpc 2 "--seed" ARGS --seed)
  rlmpc_example_expect(positional_argument qube_model 2 "not expected: fuller" ARGS fuller)
  rlmpc_example_expect(bad_enum_profile hardware_loop 2 "--profile: 'labb' is not one of lab\\|nominal" ARGS --profile labb)
  rlmpc_example_expect(bad_enum_policy hardware_loop 2 "--policy: 'x' is not one of mpc\\|drmpc" ARGS --policy x)
  rlmpc_example_expect(bad_enum_arch train_rlmpc 2 "--arch: 'foo' is not one of warm\\|plus" ARGS --arch foo)
  rlmpc_example_expect(base_not_with_warm train_rlmpc 2 "--base offset-free: the base input of RL \\+ MPC; not with --arch warm"
                       ARGS --base offset-free --arch warm)
  rlmpc_example_expect(bad_enum_select train_rlmpc 2 "--select: 'best' is not one of eval\\|return\\|last"
                       ARGS --select best)

  # Malformed numbers (std::from_chars of the whole text, then the flag's interval).
  rlmpc_example_expect(decimal_comma train_rlmpc 2 "--tau: '0,005' is not a finite number" ARGS --tau "0,005")
  rlmpc_example_expect(nan_even_where_inf_is_allowed train_rlmpc 2 "--recovery-rate: 'nan' is not a number"
                       ARGS --recovery-rate nan)
  rlmpc_example_expect(nan_number hardware_loop 2 "--amplitude: 'nan' is not a finite number" ARGS --amplitude nan)
  rlmpc_example_expect(trailing_text hardware_loop 2 "--seconds: '3x' is not a finite number" ARGS --seconds 3x)
  rlmpc_example_expect(infinity pendulum_compare 2 "--seconds: 'inf' is not a finite number" ARGS --seconds inf)
  rlmpc_example_expect(negative_seed train_nnmpc 2 "--seed: '-1' is not a non-negative integer in range" ARGS --seed -1)
  rlmpc_example_expect(integer_out_of_range train_rlmpc 2 "--episodes: '99999999999' is not an integer in range"
                       ARGS --episodes 99999999999)
  rlmpc_example_expect(uint64_out_of_range train_nnmpc 2 "--seed: '18446744073709551616' is not a non-negative integer"
                       ARGS --seed 18446744073709551616)
  rlmpc_example_expect(float_overflow train_rlmpc 2 "--actor-lr: '1e39' is not a finite number" ARGS --actor-lr 1e39)

  # Out of range.
  rlmpc_example_expect(tau_out_of_range train_rlmpc 2 "--tau: 2 is outside \\(0, 1\\]" ARGS --tau 2)
  rlmpc_example_expect(reward_scale_zero train_rlmpc 2 "--reward-scale: 0 is outside \\(0, 1000\\]" ARGS --reward-scale 0)
  rlmpc_example_expect(critic_layers train_rlmpc 2 "--critic: 3 is outside \\[1, 2\\]" ARGS --critic 3)
  rlmpc_example_expect(shield_beyond_hard_limit train_rlmpc 2 "--shield-alpha: 0.6 is outside \\(0, 0.5\\]"
                       ARGS --shield-alpha 0.6)
  rlmpc_example_expect(run_length_cap pendulum_compare 2 "--seconds: 1e6 is outside \\[0.01, 600\\]" ARGS --seconds 1e6)
  rlmpc_example_expect(zero_seconds hardware_loop 2 "--seconds: 0 is outside \\[0.01, 600\\]" ARGS --seconds 0)
  rlmpc_example_expect(negative_start reference_downsampling 2 "--start: -1 is outside \\[0, 1000\\]" ARGS --start -1)

  # Outputs checked before any work.
  rlmpc_example_expect(unwritable_out_dir pendulum_compare 2 "--out /proc/rlmpc-no: cannot create the directory"
                       ARGS --out /proc/rlmpc-no)
  rlmpc_example_expect(out_under_regular_file train_rlmpc 2 "--out ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt/x: its parent .* is not a directory"
                       ARGS --out ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt/x)
  rlmpc_example_expect(out_is_a_file reference_downsampling 2 "--out .*CMakeLists.txt: exists and is not a directory"
                       ARGS --out ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
  rlmpc_example_expect(unwritable_out_file train_nnmpc 2 "--out /proc/rlmpc-no/n.rlw: cannot write there"
                       ARGS --out /proc/rlmpc-no/n.rlw)
  # --smoke's network is not usable: never shipped, and not a variant of the full run.
  rlmpc_example_expect(smoke_not_shipped train_nnmpc 2 "--smoke excludes --ship" ARGS --smoke --ship)
  rlmpc_example_expect(smoke_not_full train_nnmpc 2 "--full excludes --smoke" ARGS --smoke --full)

  # A disk that fills up during training (--smoke: seconds of training, also under the
  # sanitizers, where the short run took 65 s; a file-size limit of 2-4 kB, SIGXFSZ ignored, below
  # the 6292-byte weight file): the error names the path and the failed write, and says where
  # the trained network went (here the rescue copy hits the same limit, so "nowhere"); exit 1.
  # (No ';' in the sh command: expect_exit.cmake receives it as a CMake list.)
  add_test(NAME example_flags.out_fills_up_after_training
           COMMAND ${CMAKE_COMMAND} -DCODE=1
                   "-DMATCH=full.rlw: writing .*full.rlw.tmp.* failed: File too large.*the trained network could not be saved anywhere"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake --
                   sh -c "trap '' XFSZ && ulimit -f 4 && exec \"$0\" --smoke --quiet --out ${rlmpc_scratch}/full.rlw"
                   $<TARGET_FILE:train_nnmpc>)
  set_tests_properties(example_flags.out_fills_up_after_training PROPERTIES LABELS "examples;hostile")

  # Input files: never a silent substitute.
  rlmpc_example_expect(missing_nnmpc train_rlmpc 2 "--nnmpc ${rlmpc_scratch}/missing.rlw: no such file"
                       ARGS --nnmpc ${rlmpc_scratch}/missing.rlw --out ${rlmpc_scratch})
  rlmpc_example_expect(nnmpc_is_a_directory train_rlmpc 2 "--nnmpc ${rlmpc_scratch}: not a regular file"
                       ARGS --nnmpc ${rlmpc_scratch} --out ${rlmpc_scratch})
  rlmpc_example_expect(truncated_nnmpc train_rlmpc 2 "--nnmpc ${rlmpc_scratch}/truncated.rlw: .*(truncated|too short|size)"
                       SETUP "head -c 100 '${rlmpc_shipped_nnmpc}' > '${rlmpc_scratch}/truncated.rlw'"
                       ARGS --nnmpc ${rlmpc_scratch}/truncated.rlw --out ${rlmpc_scratch})
  rlmpc_example_expect(bad_magic_nnmpc train_rlmpc 2 "--nnmpc ${rlmpc_scratch}/magic.rlw: .*bad magic"
                       SETUP "printf 'this is not a weight file at all' > '${rlmpc_scratch}/magic.rlw'"
                       ARGS --nnmpc ${rlmpc_scratch}/magic.rlw --out ${rlmpc_scratch})
  rlmpc_example_expect(wrong_version_nnmpc train_rlmpc 2 "--nnmpc ${rlmpc_scratch}/version.rlw: .*version 2"
                       SETUP "(printf 'RLMPCNN\\000\\002\\000\\000\\000' && tail -c +13 '${rlmpc_shipped_nnmpc}') > '${rlmpc_scratch}/version.rlw'"
                       ARGS --nnmpc ${rlmpc_scratch}/version.rlw --out ${rlmpc_scratch})
  rlmpc_example_expect(stand_in_and_file train_rlmpc 2 "--stand-in-nnmpc: not with --nnmpc"
                       ARGS --stand-in-nnmpc --nnmpc ${rlmpc_shipped_nnmpc})

  # The config file: the shipped Table III settings parse, run (short override) and stay exact.
  set(rlmpc_table3 ${CMAKE_CURRENT_SOURCE_DIR}/config/table3.toml)
  rlmpc_example_expect(config_table3_settings train_rlmpc 0
                       "evaluate=true.*episodes=300.*pretrain=50.*seeds=5.*first-seed=1.*select=\"eval\".*revert=0.1"
                       ARGS --config ${rlmpc_table3} --print-config)
  rlmpc_example_expect(config_table3_short_run train_rlmpc 0
                       "Table III analog: lab plant, J_ac over 7-14 s, shipped NNMPC, 1 seeds \\(mean \\[min..max\\]\\), 1\\+2 episodes"
                       ARGS --config ${rlmpc_table3} --episodes 2 --pretrain 1 --seeds 1 --quiet --out ${rlmpc_scratch}/table3)
  rlmpc_example_expect(config_unknown_key train_rlmpc 2 "--config: .*strat"
                       SETUP "printf 'strat = 5\\n' > '${rlmpc_scratch}/unknown.toml'"
                       ARGS --config ${rlmpc_scratch}/unknown.toml)
  rlmpc_example_expect(config_out_of_range train_rlmpc 2 "tau: 2 is outside \\(0, 1\\]"
                       SETUP "printf 'tau = 2\\n' > '${rlmpc_scratch}/tau.toml'"
                       ARGS --config ${rlmpc_scratch}/tau.toml)
  rlmpc_example_expect(config_missing train_rlmpc 2 "${rlmpc_scratch}/missing.toml"
                       ARGS --config ${rlmpc_scratch}/missing.toml)
endif()
