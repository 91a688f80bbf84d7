#include "calib/solver_options.h"

namespace hdc::calib {

ceres::Solver::Options small_dense_solver_options(int max_iterations) {
  ceres::Solver::Options options;
  // A handful of parameters and a few thousand residuals: dense QR is exact and fastest, and
  // the checks already run frames in parallel, so the solver stays on one thread.
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.function_tolerance = 1e-10;
  options.parameter_tolerance = 1e-10;
  return options;
}

}  // namespace hdc::calib
