# Pipeline layer (issue 6): per-frame orchestration, config adapters, run-folder writer.
jr_add_module(NAME pipeline DEPS jr_core jr_geometry jr_io jr_frontend jr_registration jr_mapping)
