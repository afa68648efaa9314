jr_add_module(NAME render DEPS jr_core jr_geometry jr_io jr_scene jr_dep_osmesa jr_dep_opencv)
