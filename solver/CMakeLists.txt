# solver/: the Ceres problem, Adam and ivory_solve (issue 5).
