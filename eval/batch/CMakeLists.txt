# Batch runs, parameter sweeps, Slurm sharding and result comparison (docs/batch.md). Runs the
# pipeline and the scorer as child processes, so it links no pipeline code.
jr_add_module(NAME batch DEPS jr_core jr_io)
# src/cli links a fixed list of modules (jr_eval among them, jr_batch not): reach the jointrecon
# binary through jr_eval until that list names batch.
target_link_libraries(jr_eval PUBLIC jr_batch)
target_compile_definitions(jr_batch PRIVATE JR_BATCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
