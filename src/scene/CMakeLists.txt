jr_add_module(NAME scene DEPS jr_core jr_geometry jr_io nlohmann_json::nlohmann_json jr_dep_opencv)
