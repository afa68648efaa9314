# Mapping layer (issue 6): maps, keyframes, landmarks, map update, bundle adjustment. Ceres is
# used only inside bundle_adjustment.cpp.
jr_add_module(NAME mapping DEPS jr_core jr_geometry jr_registration jr_dep_opencv jr_dep_ceres)
