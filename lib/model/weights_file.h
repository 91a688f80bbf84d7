// Reading the HDF5 weights file, format v1 (see the project's interfaces document): root
// attributes hdc_format, hdc_format_version, arch, config_json; one float32 dataset per PyTorch
// state_dict key under /tensors. Structure only: which tensors an architecture needs is checked
// by WeightSource when the network is built.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "model/tensor.h"

namespace hdc::model {

// What a weights file says about itself, readable without loading a tensor (as a GGUF file's
// metadata): the architecture and its options.
struct WeightsHeader {
  std::filesystem::path path;
  std::string arch;
  nlohmann::json config;
};

struct WeightsFile : WeightsHeader {
  std::map<std::string, Tensor> tensors;
  // Tensors holding NaN or +-Inf values, with how many: such weights make the network's output
  // meaningless, so WeightSource reports each one it is asked for (with the other problems).
  std::map<std::string, std::size_t> non_finite;
};

// Throws ModelError naming the file (and attribute or dataset) when the file is not a readable
// HDF5 file, is not format v1, or holds a dataset that is not floating point.
// Recomputed buffers (relative_position_index, attn_mask, num_batches_tracked) are skipped.
WeightsFile read_weights_file(const std::filesystem::path& path);

// The root attributes only (no tensor is read); the same errors as read_weights_file for them.
WeightsHeader read_weights_header(const std::filesystem::path& path);

// Every dataset of one group (e.g. "/golden" of a test file), converted to float32.
std::map<std::string, Tensor> read_tensor_group(const std::filesystem::path& path,
                                                const std::string& group);

}  // namespace hdc::model
