// NumPy .npy arrays (format versions 1.0-3.0), strictly: only little-endian float32 ('<f4') and
// float64 ('<f8') in C order are accepted, which is what the datasets and model fixtures hold.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace hdc::io {

struct NpyArray {
  std::vector<std::int64_t> shape;  // empty for a 0-d array
  std::vector<float> data;          // row-major (C order), converted to float
  std::string dtype;                // as stored: "<f4" or "<f8"

  std::int64_t elements() const;
};

// Reads an .npy file. Throws IoError naming the file for a missing file, bad magic, unsupported
// version, malformed header, any dtype other than <f4/<f8, Fortran order, or a data section whose
// size does not match the shape (truncated or trailing bytes).
NpyArray read_npy(const std::filesystem::path& path);

// The same checks as read_npy, values kept at double precision (for intrinsics matrices).
std::vector<double> read_npy_f64(const std::filesystem::path& path,
                                 std::vector<std::int64_t>* shape = nullptr);

// Parses .npy bytes already in memory; `name` is used in error messages.
NpyArray parse_npy(const std::string& bytes, const std::string& name);

// Writes a float32 ('<f4', C order, format 1.0) array atomically. Throws IoError.
void write_npy(const std::filesystem::path& path, const std::vector<std::int64_t>& shape,
               const float* data);

// Writes a float64 ('<f8') array atomically (TransCG stores its intrinsics this way).
void write_npy_f64(const std::filesystem::path& path, const std::vector<std::int64_t>& shape,
                   const double* data);

}  // namespace hdc::io
