ivory_module(model Eigen3::Eigen)
