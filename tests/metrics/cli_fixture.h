// Shared by the CLI tests: a synthetic TransCG dataset written once per test program with
// `hdc-eval synth`, and small helpers to run hdc-eval and read its outputs.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "support/test_support.h"

namespace hdc::test {

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Built with append: GCC 12 warns falsely (-Wrestrict) on "'" + std::string.
inline std::string quote(const std::filesystem::path& p) {
  std::string q(1, '\'');
  q.append(p.string()).push_back('\'');
  return q;
}

class SynthTransCG : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<TempDir>();
    std::string out;
    const int rc = run_command(
        hdc_eval_exe() + " synth --layout transcg --scenes 3 --out " + quote(root()), &out);
    ASSERT_EQ(rc, 0) << out;
  }
  static void TearDownTestSuite() { dir_.reset(); }
  static std::filesystem::path root() { return dir_->path() / "transcg"; }
  static std::filesystem::path scratch(const std::string& name) { return dir_->path() / name; }
  // Runs the main job on the synthetic data with extra arguments; returns the exit status.
  static int evaluate(const std::string& args, const std::filesystem::path& out,
                      std::string* output) {
    return run_command(hdc_eval_exe() + " --dataset transcg --root " + quote(root()) +
                           " --split all " + args + " --out " + quote(out),
                       output);
  }

 private:
  static inline std::unique_ptr<TempDir> dir_;
};

}  // namespace hdc::test
