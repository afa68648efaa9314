# The scoring layer (docs/run-folder.md): reads run folders and sequences, never used by src/.
jr_add_module(NAME eval DEPS jr_core jr_geometry jr_io)
add_subdirectory(batch)
add_subdirectory(report)
