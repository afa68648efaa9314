# Batch runs, parameter sweeps, Slurm sharding and result comparison (docs/batch.md). Runs the
# pipeline and the scorer as child processes, so it links no pipeline code.
jr_add_module(NAME batch DEPS jr_core jr_io)
target_compile_definitions(jr_batch PRIVATE JR_BATCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
