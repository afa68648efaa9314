jr_add_module(NAME geometry DEPS jr_core)
