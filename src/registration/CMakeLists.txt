# Registration layer (issue 5). Uses only Eigen and OpenCV (calib3d for P3P); the non-linear
# refinement is a small Eigen Levenberg-Marquardt with analytic Jacobians, so Ceres is not linked.
jr_add_module(NAME registration DEPS jr_core jr_geometry jr_dep_opencv)
