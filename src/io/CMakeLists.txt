jr_add_module(NAME io DEPS jr_core jr_geometry nlohmann_json::nlohmann_json jr_dep_opencv)
