// The one fuzz target of the readers: a seeded random mutator over
// every decoder (16-bit PNG, EXR, JPEG, RGB and mask PNG, .npy, both GT-normals formats) and
// every metadata reader (TransCG metadata.json and intrinsics, ClearGrasp YAML and JSON). Each
// target starts from a valid file and runs, in this order: every strict prefix on a coarse grid
// and every prefix of the first 64 bytes (the headers), fixed hostile inputs of the format (e.g.
// .npy shapes that would overflow or allocate terabytes), then the evolving random walk: mutants
// of the corpus (bit flips, interesting bytes, inserted / deleted / repeated ranges, format
// tokens, random tails, truncation), keeping those that gave an outcome not seen before. Oracles:
//  - the only acceptable outcomes are a value or an IoError whose one-line message names the
//    file (never a crash, a hang, a sanitizer report or another exception type);
//  - a strict prefix of a valid image, .npy or JSON file must be an error (a truncated file that
//    decodes "successfully" is invented data; that is how a grey JPEG once passed unnoticed).
// Budget: HDC_FUZZ_ITERATIONS mutants per target (default 400: a few seconds each in Release,
// about a minute for all of them); HDC_FUZZ_SEED changes the random stream (the default is
// fixed, so CI is reproducible). A failing input is saved under HDC_FUZZ_FAILURES (default: the
// system temp folder) and named in the failure.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>

#include "io/dataset.h"
#include "io/error.h"
#include "io/image.h"
#include "io/normals_reader.h"
#include "io/npy.h"
#include "io/synth.h"
#include "support/test_support.h"

namespace hdc::io {
namespace {

namespace fs = std::filesystem;
using hdc::test::TempDir;

std::size_t env_number(const char* name, std::size_t fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  return static_cast<std::size_t>(std::strtoull(v, nullptr, 10));
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void put(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

class Mutator {
 public:
  Mutator(std::uint64_t seed, std::vector<std::string> tokens)
      : rng_(seed), tokens_(std::move(tokens)) {}

  std::size_t below(std::size_t n) { return n == 0 ? 0 : rng_() % n; }

  // One to four stacked edits of `input`.
  std::string mutate(std::string s) {
    const std::size_t edits = 1 + below(4);
    for (std::size_t e = 0; e < edits; ++e) edit(s);
    return s;
  }

 private:
  void edit(std::string& s) {
    static const unsigned char kInteresting[] = {0x00, 0x01, 0x7f, 0x80, 0xfe, 0xff, '0', '9'};
    const std::size_t at = below(s.size() + 1);
    switch (below(10)) {
      case 0:  // flip one bit
        if (!s.empty()) s[at % s.size()] ^= static_cast<char>(1u << below(8));
        break;
      case 1:  // random byte
        if (!s.empty()) s[at % s.size()] = static_cast<char>(rng_());
        break;
      case 2:  // interesting byte
        if (!s.empty()) s[at % s.size()] = static_cast<char>(kInteresting[below(8)]);
        break;
      case 3: {  // insert random bytes
        std::string extra(1 + below(16), '\0');
        for (char& c : extra) c = static_cast<char>(rng_());
        s.insert(at, extra);
        break;
      }
      case 4:  // delete a range
        if (at < s.size()) s.erase(at, 1 + below(std::min<std::size_t>(64, s.size() - at)));
        break;
      case 5:  // repeat a range
        if (at < s.size()) s.insert(at, s.substr(at, 1 + below(32)));
        break;
      case 6:  // a token of the format (JSON / YAML syntax, odd numbers, invalid UTF-8)
        if (!tokens_.empty()) s.insert(at, tokens_[below(tokens_.size())]);
        break;
      case 7:  // overwrite with a token
        if (!tokens_.empty() && at < s.size()) {
          const std::string& t = tokens_[below(tokens_.size())];
          s.replace(at, std::min(t.size(), s.size() - at), t);
        }
        break;
      case 8: {  // a random tail (up to 2 KiB) after the first bytes
        std::string tail(below(2049), '\0');
        for (char& c : tail) c = static_cast<char>(rng_());
        s.resize(std::min<std::size_t>(s.size(), below(64)));
        s += tail;
        break;
      }
      default:  // truncate
        s.resize(at);
        break;
    }
  }

  std::mt19937_64 rng_;
  std::vector<std::string> tokens_;
};

const std::vector<std::string> kTextTokens = {"{",
                                              "}",
                                              "[",
                                              "]",
                                              ",",
                                              ":",
                                              "\"",
                                              "null",
                                              "true",
                                              "-1",
                                              "0",
                                              "1e309",
                                              "-0",
                                              "1.5",
                                              "99999999999999999999",
                                              "\"\xff\xfe\"",
                                              "\\u0000",
                                              "\n",
                                              ": ",
                                              "- ",
                                              "&a ",
                                              "*a",
                                              "!!binary ",
                                              "{}",
                                              "[]",
                                              "fx: 1\n",
                                              "xres: 0\n",
                                              "'",
                                              "#",
                                              "NaN",
                                              ".inf",
                                              "\t",
                                              "\"test\": [1, 1],"};

struct Target {
  fs::path file;                    // the file mutated in place
  std::function<void()> decode;     // reads it (through the public API)
  bool prefix_must_fail = false;    // a strict prefix of the good file is corrupt
  std::vector<std::string> tokens;  // format tokens for the mutator
};

// The outcome class of one run: "ok" or the error's problem with digits dropped (so that
// "offset 123" and "offset 456" are one class).
std::string outcome_class(const std::string& problem) {
  std::string out;
  for (char c : problem.substr(0, 60))
    if (c < '0' || c > '9') out += c;
  return out;
}

void save_failure(const std::string& name, const std::string& bytes, std::string* where) {
  const char* dir = std::getenv("HDC_FUZZ_FAILURES");
  const fs::path folder = dir && *dir ? fs::path(dir) : fs::temp_directory_path();
  const fs::path file = folder / ("hdc-fuzz-" + name + "-" + std::to_string(bytes.size()) + ".bin");
  put(file, bytes);
  *where = file.string();
}

// `fixed`: hostile inputs of the format, tried before the random walk.
void fuzz(const std::string& name, const Target& target,
          const std::vector<std::string>& fixed = {}) {
  const std::string good = bytes_of(target.file);
  ASSERT_FALSE(good.empty()) << target.file;
  ASSERT_NO_THROW(target.decode()) << "the seed input must decode";
  const std::size_t budget = env_number("HDC_FUZZ_ITERATIONS", 400);
  const std::uint64_t seed = env_number("HDC_FUZZ_SEED", 18);
  Mutator mutator(seed ^ std::hash<std::string>{}(name), target.tokens);
  std::vector<std::string> corpus = {good};
  std::set<std::string> seen;
  std::size_t failures = 0;
  auto run = [&](const std::string& input, bool must_fail) {
    put(target.file, input);
    std::string outcome = "ok";
    std::string problem;
    try {
      target.decode();
      if (must_fail) problem = "a strict prefix of a valid file decoded without an error";
    } catch (const IoError& e) {
      const std::string message = e.what();
      outcome = outcome_class(e.problem());
      if (message.find(target.file.string()) == std::string::npos &&
          message.find(target.file.parent_path().string()) == std::string::npos)
        problem = "the error does not name the file: " + message;
      else if (message.find('\n') != std::string::npos)
        problem = "the error is not one line: " + message;
    } catch (const std::exception& e) {
      problem = std::string("an exception other than IoError: ") + e.what();
    } catch (...) {
      problem = "a non-standard exception";
    }
    if (!problem.empty() && failures++ < 5) {
      std::string saved;
      save_failure(name, input, &saved);
      ADD_FAILURE() << name << ": " << problem << " (input saved as " << saved << ")";
    }
    if (seen.insert(outcome).second && corpus.size() < 64) corpus.push_back(input);
  };
  // Every strict prefix on a coarse grid and in the header, the fixed inputs, then the evolving
  // random walk.
  std::set<std::size_t> prefixes;
  const std::size_t step = std::max<std::size_t>(1, good.size() / 24);
  for (std::size_t n = 0; n < good.size(); n += step) prefixes.insert(n);
  for (std::size_t n = 0; n < std::min<std::size_t>(good.size(), 64); ++n) prefixes.insert(n);
  for (std::size_t n : prefixes) run(good.substr(0, n), target.prefix_must_fail);
  for (const std::string& input : fixed) run(input, false);
  for (std::size_t i = 0; i < budget; ++i) {
    const std::string& parent = corpus[mutator.below(corpus.size())];
    run(mutator.mutate(parent), false);
  }
  put(target.file, good);
  EXPECT_GT(seen.size(), 1u) << name << ": no input was refused (the oracles never ran)";
  std::cout << "[ fuzz ] " << name << ": " << prefixes.size() << " prefixes, " << fixed.size()
            << " fixed inputs, " << budget << " mutants, " << seen.size() << " distinct outcomes, "
            << corpus.size() << " in the corpus\n";
}

class FuzzReaders : public ::testing::Test {
 protected:
  TempDir dir;
};

TEST_F(FuzzReaders, ImageDecoders) {
  cv::Mat depth(24, 32, CV_32FC1);
  cv::randu(depth, 0.2, 2.0);
  write_depth_png16(dir / "d.png", depth, 1000);
  write_depth_exr(dir / "d.exr", depth, true);
  cv::Mat rgb(24, 32, CV_8UC3);
  cv::randu(rgb, 0, 255);
  write_rgb(dir / "c.jpg", rgb);
  write_rgb(dir / "c.png", rgb);
  cv::Mat mask = depth > 1.0f;
  write_mask(dir / "m.png", mask);
  const std::vector<std::string> none;
  fuzz("png16", {dir / "d.png", [&] { read_depth(dir / "d.png", kMillimetres); }, true, none});
  fuzz("exr", {dir / "d.exr", [&] { read_depth(dir / "d.exr", DepthUnits(1.0)); }, true, none});
  fuzz("jpeg", {dir / "c.jpg", [&] { read_rgb(dir / "c.jpg"); }, true, none});
  fuzz("png-rgb", {dir / "c.png", [&] { read_rgb(dir / "c.png"); }, true, none});
  fuzz("png-mask", {dir / "m.png", [&] { read_mask(dir / "m.png"); }, true, none});
}

// Header edits that keep the file well-formed but declare hostile shapes: they must not
// allocate absurd memory or overflow.
std::vector<std::string> hostile_shapes(const std::string& good, const std::string& shape) {
  std::vector<std::string> out;
  const auto at = good.find(shape);
  if (at == std::string::npos) return out;
  for (const char* hostile : {"(99999999999, 99999999999)", "(-3, 3)", "(3, 3, 0)", "()", "(3,)",
                              "(9223372036854775807,)", "(0, 0)", "(4294967296, 4294967296)"}) {
    std::string bytes = good;
    bytes.replace(at, shape.size(), hostile);
    out.push_back(std::move(bytes));
  }
  return out;
}

TEST_F(FuzzReaders, Npy) {
  const float values[6] = {0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.0f};
  write_npy(dir / "p.npy", {2, 3}, values);
  fuzz("npy",
       {dir / "p.npy",
        [&] { read_npy(dir / "p.npy"); },
        true,
        {"(", ")", ",", "'<f4'", "'<f8'", "'|u1'", "True", "False", "99999999999", "-1", "'descr'",
         "'shape'", "'fortran_order'", "{", "}"}},
       hostile_shapes(bytes_of(dir / "p.npy"), "(2, 3)"));
  const double k[9] = {900, 0, 640, 0, 900, 360, 0, 0, 1};
  write_npy_f64(dir / "k.npy", {3, 3}, k);
  fuzz("npy-f64",
       {dir / "k.npy",
        [&] { read_npy_f64(dir / "k.npy", nullptr); },
        true,
        {"(", ")", "'<f8'", "'<f4'", "(3, 3)", "(9,)"}},
       hostile_shapes(bytes_of(dir / "k.npy"), "(3, 3)"));
}

TEST_F(FuzzReaders, NormalsReaders) {
  cv::Mat normals(24, 32, CV_32FC3, cv::Scalar(0.0f, 0.0f, -1.0f));
  cv::randu(normals, cv::Scalar(-1.0, -1.0, -1.0), cv::Scalar(1.0, 1.0, 0.0));
  write_exr_rgb(dir / "n.exr", normals);
  cv::Mat encoded(24, 32, CV_8UC3);
  cv::randu(encoded, 0, 255);
  write_rgb(dir / "n.png", encoded);
  const std::vector<std::string> none;
  fuzz("cleargrasp-normals-exr",
       {dir / "n.exr", [&] { read_cleargrasp_normals(dir / "n.exr"); }, true, none});
  fuzz("transcg-normals-png",
       {dir / "n.png", [&] { read_transcg_normals(dir / "n.png"); }, true, none});
}

TEST_F(FuzzReaders, MetadataReaders) {
  synth::SynthOptions options;
  options.scenes = 2;
  options.perspectives = 1;
  options.width = 32;
  options.height = 24;
  synth::write_transcg(dir / "t", options);
  synth::write_cleargrasp(dir / "c", options);
  const DatasetOptions transcg{"transcg", dir / "t", "all", "both", {}};
  auto open_and_load = [](const DatasetOptions& o) {
    const auto dataset = open_dataset(o);
    for (std::size_t i = 0; i < dataset->size(); ++i) dataset->load(i);
  };
  fuzz("transcg-metadata",
       {dir / "t" / "metadata.json", [&] { open_dataset(transcg); }, true, kTextTokens});
  fuzz("transcg-scene-metadata",
       {dir / "t" / "scene1" / "metadata.json", [&] { open_dataset(transcg); }, true, kTextTokens});
  fuzz("transcg-intrinsics", {dir / "t" / "camera_intrinsics" / "1-camIntrinsics-D435.npy",
                              [&] { open_and_load(transcg); },
                              true,
                              {"(", ")", "'<f8'", "'<f4'", "(3, 3)", "(9,)"}});
  fuzz("cleargrasp-yaml", {dir / "c" / "real-val" / "d435" / "camera_intrinsics.yaml",
                           [&] {
                             open_and_load({"cleargrasp", dir / "c", {}, {}, {"real-val"}});
                           },
                           false, kTextTokens});
  fuzz("cleargrasp-json",
       {dir / "c" / "synthetic-val" / "cup-with-waves-val" / "json-files" / "000000000-masks.json",
        [&] {
          open_and_load({"cleargrasp", dir / "c", {}, {}, {"synthetic-val/cup-with-waves-val"}});
        },
        true, kTextTokens});
}

}  // namespace
}  // namespace hdc::io
