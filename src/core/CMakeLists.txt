jr_add_module(NAME core DEPS Eigen3::Eigen Threads::Threads)
