// Row-major float matrices (Eigen) for token sequences: one row per token, one column per
// channel, the layout of PyTorch's (L, C) activations.
#pragma once

#include <Eigen/Core>

namespace hdc::model {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<Matrix>;
using ConstMatrixMap = Eigen::Map<const Matrix>;
using Vector = Eigen::VectorXf;

}  // namespace hdc::model
