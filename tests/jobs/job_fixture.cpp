#include "job_fixture.h"

#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::test {

const io::DatasetOptions& small_transcg() {
  static TempDir* dir = new TempDir();  // lives as long as the test program
  static const io::DatasetOptions options = [] {
    io::synth::SynthOptions synth;
    synth.seed = 3;
    synth.scenes = 2;
    synth.perspectives = 2;
    synth.width = 320;
    synth.height = 240;
    io::synth::write_transcg(dir->path() / "transcg", synth);
    io::DatasetOptions d;
    d.dataset = "transcg";
    d.root = dir->path() / "transcg";
    d.split = "all";
    return d;
  }();
  return options;
}

std::filesystem::path demo_weights(const std::string& name) {
  return source_dir() / "data/demo-weights" / name;
}

}  // namespace hdc::test
