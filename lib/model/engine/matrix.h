// Row-major float matrices for token sequences: one row per token, one column per channel, the
// layout of PyTorch's (L, C) activations. The values live in the runner's pooled storage (as
// feature maps do: model/buffer_pool.h), so that a planned forward pass serves them from its
// arena; Eigen's own matrices would take them from malloc on every pass. Eigen expressions work
// on them through the same member names (row, block, leftCols, array, <<, ...).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <new>
#include <utility>

#include "model/tensor.h"

namespace hdc::model {

using EigenMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<EigenMatrix>;
using ConstMatrixMap = Eigen::Map<const EigenMatrix>;
using Vector = Eigen::VectorXf;

class Matrix {
 public:
  using Index = Eigen::Index;

  Matrix() : map_(nullptr, 0, 0) {}
  // Values left uninitialised (every producer writes its output in full).
  Matrix(Index rows, Index cols)
      : data_(static_cast<std::size_t>(rows * cols)), map_(nullptr, 0, 0) {
    reseat(rows, cols);
  }
  template <class Derived>
  Matrix(const Eigen::MatrixBase<Derived>& e) : Matrix(e.rows(), e.cols()) {  // NOLINT: as Eigen
    map_ = e;
  }
  Matrix(const Matrix& o) : data_(o.data_), map_(nullptr, 0, 0) { reseat(o.rows(), o.cols()); }
  Matrix(Matrix&& o) noexcept : data_(std::move(o.data_)), map_(nullptr, 0, 0) {
    reseat(o.rows(), o.cols());
    o.reseat(0, 0);
  }
  Matrix& operator=(const Matrix& o) {
    if (this != &o) *this = Matrix(o);
    return *this;
  }
  Matrix& operator=(Matrix&& o) noexcept {
    data_ = std::move(o.data_);
    reseat(o.rows(), o.cols());
    o.reseat(0, 0);
    return *this;
  }
  // Evaluated into new storage first: the expression may read this matrix.
  template <class Derived>
  Matrix& operator=(const Eigen::MatrixBase<Derived>& e) {
    return *this = Matrix(e);
  }

  Matrix& operator+=(const Matrix& o) {
    map_ += o.eigen();
    return *this;
  }
  template <class Derived>
  Matrix& operator+=(const Eigen::MatrixBase<Derived>& e) {
    map_ += e;
    return *this;
  }

  static Matrix Zero(Index rows, Index cols) {
    Matrix m(rows, cols);
    m.setZero();
    return m;
  }

  Index rows() const { return map_.rows(); }
  Index cols() const { return map_.cols(); }
  Index size() const { return map_.size(); }
  float* data() { return data_.data(); }
  const float* data() const { return data_.data(); }
  void setZero() { map_.setZero(); }

  // Eigen views of the values; valid while this matrix lives and keeps its size.
  MatrixMap& eigen() { return map_; }
  ConstMatrixMap eigen() const { return ConstMatrixMap(data_.data(), rows(), cols()); }
  float& operator()(Index r, Index c) { return map_(r, c); }
  float operator()(Index r, Index c) const { return map_(r, c); }
  auto row(Index r) { return map_.row(r); }
  auto row(Index r) const { return cmap().row(r); }
  auto block(Index r, Index c, Index nr, Index nc) { return map_.block(r, c, nr, nc); }
  auto leftCols(Index n) const { return cmap().leftCols(n); }
  auto middleCols(Index s, Index n) { return map_.middleCols(s, n); }
  auto middleCols(Index s, Index n) const { return cmap().middleCols(s, n); }
  auto rightCols(Index n) const { return cmap().rightCols(n); }
  auto array() { return map_.array(); }
  auto array() const { return cmap().array(); }
  auto transpose() const { return cmap().transpose(); }
  auto operator<<(float v) { return map_ << v; }

 private:
  // A const view that lives as long as the matrix (blocks of it may be returned).
  const MatrixMap& cmap() const { return map_; }
  void reseat(Index rows, Index cols) { new (&map_) MatrixMap(data_.data(), rows, cols); }

  FloatBuffer data_;
  MatrixMap map_;
};

}  // namespace hdc::model
