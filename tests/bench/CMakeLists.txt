# Recomputes the small benchmark report (sweep subset + reduced Table 1) and compares its sizes
# and PSNR, never its times, with the committed bench/results/small/report.json.
if(TARGET slf_tool)
  add_test(NAME bench_small_report
           COMMAND slf_tool bench --small --table1 --quiet --check bench/results/small/report.json
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # Ray casting + OSMesa: too slow under sanitizers; deterministic sizes, PSNR within 0.3 dB.
  set_tests_properties(bench_small_report PROPERTIES LABELS "bench;no-asan" TIMEOUT 180)
endif()

# Recomputes the small fidelity report (three scenes, 4x4 and 8x8 cubes, every fit and
# resampling, exact rays) and compares its PSNR with bench/results/small/fidelity.json.
if(TARGET slf_tool)
  add_test(NAME bench_small_fidelity
           COMMAND slf_tool bench --fidelity --small --quiet --check bench/results/small/fidelity.json
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(bench_small_fidelity PROPERTIES LABELS "bench;no-asan" TIMEOUT 900)
endif()
