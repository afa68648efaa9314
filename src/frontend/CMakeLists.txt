jr_add_module(NAME frontend DEPS jr_core jr_geometry jr_dep_opencv)
