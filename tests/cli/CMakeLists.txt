# End-to-end: the `slf` commands chained as a user would run them.
if(TARGET slf_tool)
  add_test(NAME cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/end_to_end.sh $<TARGET_FILE:slf_tool>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_end_to_end PROPERTIES LABELS "cli" TIMEOUT 600)
endif()

# The sharded-conversion recipes (scripts/shard-convert.sh, scripts/slurm-shard-convert.sbatch).
if(TARGET slf_tool)
  add_test(NAME cli_shard_recipes
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shard_recipes.sh $<TARGET_FILE:slf_tool>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_shard_recipes PROPERTIES LABELS "cli" TIMEOUT 300)
endif()
