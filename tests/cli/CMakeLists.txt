# End-to-end: the `slf` commands chained as a user would run them; and their clean failures
# (memory refused with the number, interrupted converts, the limits' messages).
if(TARGET slf_tool)
  foreach(script end_to_end failures)
    add_test(NAME cli_${script}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh $<TARGET_FILE:slf_tool>
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(cli_${script} PROPERTIES LABELS "cli" TIMEOUT 600)
  endforeach()
endif()

# The sharded-conversion recipes (scripts/shard-convert.sh, scripts/slurm-shard-convert.sbatch).
if(TARGET slf_tool)
  add_test(NAME cli_shard_recipes
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shard_recipes.sh $<TARGET_FILE:slf_tool>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # ~20 s alone on 2 cores (the default-resampling shards); 110-194 s before the Slurm and
  # framed recipes resampled quadrilinearly.
  set_tests_properties(cli_shard_recipes PROPERTIES LABELS "cli" TIMEOUT 600)
endif()
