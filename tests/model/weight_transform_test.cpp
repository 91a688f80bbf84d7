// Weight transforms (blocked layouts, Winograd, bf16 copies) happen once per layer and input
// size: oneDNN's own trace (its verbose mode) of a steady-state pass shows no weight reorder.
#include <dnnl.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "model/model.h"
#include "model/weights_file.h"
#include "support/test_support.h"

namespace hdc::model {
namespace {

struct Reorders {
  int executed = 0, weights = 0;
  std::string weight_lines;
};

// The layout tag of "src_f32::blocked:abcd:f0" (or dst_...): "abcd".
std::string layout_tag(const std::string& line, const std::string& arg) {
  const std::size_t at = line.find(arg + "_");
  if (at == std::string::npos) return {};
  const std::size_t begin = line.find("blocked:", at);
  if (begin == std::string::npos) return {};
  return line.substr(begin + 8, line.find(':', begin + 8) - begin - 8);
}

// Lines "onednn_verbose,exec,cpu,reorder,impl,...,src_... dst_...,,,DIMS,TIME". Activations are
// feature maps (1xCxHxW, between plain and blocked layouts) or token matrices converted to bf16
// in place of their layout (same tag on both sides); anything else is a weight being packed.
Reorders count_reorders(const std::string& log) {
  Reorders r;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.find("onednn_verbose,exec,") != 0 || line.find(",reorder,") == std::string::npos)
      continue;
    ++r.executed;
    const std::size_t last = line.rfind(',');
    const std::size_t before = line.rfind(',', last - 1);
    const std::string dims = line.substr(before + 1, last - before - 1);
    const bool feature_map =
        dims.rfind("1x", 0) == 0 && std::count(dims.begin(), dims.end(), 'x') == 3;
    const bool type_only = layout_tag(line, "src") == layout_tag(line, "dst");
    if (!feature_map && !type_only) {
      ++r.weights;
      r.weight_lines += line + "\n";
    }
  }
  return r;
}

Reorders traced_pass(const Model& m, const std::map<std::string, Tensor>& g) {
  std::fflush(stdout);
  testing::internal::CaptureStdout();
  dnnl_set_verbose(1);
  m.forward(g.at("rgb"), g.at("depth"));
  dnnl_set_verbose(0);
  std::fflush(stdout);
  return count_reorders(testing::internal::GetCapturedStdout());
}

TEST(RunnerWeights, SteadyStatePassReordersNoWeight) {
  std::vector<Precision> precisions{Precision::F32};
  if (bf16_supported()) precisions.push_back(Precision::BF16);  // its bf16 weight copies too
  for (const char* name : {"hdcnet-smfm1-btmfm1-240x320.h5", "dfnet-250x333.h5"})
    for (int threads : {1, 2})
      for (Precision precision : precisions) {
        SCOPED_TRACE(precision_name(precision));
        const auto path = hdc::test::source_dir() / "tests" / "model" / "golden" / name;
        const auto g = read_tensor_group(path, "/golden");
        Model m = Model::load(path);
        m.set_threads(threads);
        m.set_precision(precision);
        // The first pass packs the weights, and the trace shows it.
        EXPECT_GT(traced_pass(m, g).weights, 0)
            << name << ": no weight reorder seen in the first pass";
        m.forward(g.at("rgb"), g.at("depth"));
        const Reorders r = traced_pass(m, g);
        // The trace works: activations still move between plain and blocked layouts.
        EXPECT_GT(r.executed, 0) << name << ": oneDNN printed no reorder at all";
        EXPECT_EQ(r.weights, 0) << name << ", " << threads << " threads:\n" << r.weight_lines;
      }
}

}  // namespace
}  // namespace hdc::model
