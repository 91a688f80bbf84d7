// The Ceres settings every calib fit uses (one home): small dense problems solved on one thread,
// silently, to tight tolerances, within an iteration budget.
#pragma once

#include <ceres/solver.h>

namespace hdc::calib {

// Dense QR, one thread, no logging, function and parameter tolerance 1e-10, at most
// `max_iterations` iterations.
ceres::Solver::Options small_dense_solver_options(int max_iterations);

}  // namespace hdc::calib
