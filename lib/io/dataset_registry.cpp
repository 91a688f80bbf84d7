#include "io/dataset_registry.h"

#include <algorithm>

#include "io/error.h"

namespace hdc::io {
namespace {

// "a", "a or b", "a, b or c".
std::string join_words(const std::vector<std::string>& words, const std::string& last) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) out += i + 1 == words.size() ? " " + last + " " : ", ";
    out += words[i];
  }
  return out;
}

std::string unknown_dataset(std::string_view name) {
  return "unknown dataset '" + std::string(name) + "' (the readers are " +
         join_words(dataset_names(), "and") + ")";
}

// A value as the user wrote it: l515 on the command line, 'l515' in Python.
std::string quoted(const std::string& value, OptionSpelling spelling) {
  return spelling == OptionSpelling::kPython ? "'" + value + "'" : value;
}

// "--camera l515" / "camera='l515'": the option with the value at fault.
std::string as_given(DatasetOption option, const std::string& shown_value,
                     OptionSpelling spelling) {
  return option_name(option, spelling) + (spelling == OptionSpelling::kPython ? "=" : " ") +
         shown_value;
}

// Every value given for the option, as the user wrote them.
std::string given_values(const DatasetOptions& o, DatasetOption option, OptionSpelling spelling) {
  if (option == DatasetOption::kSplit) return quoted(*o.split, spelling);
  if (option == DatasetOption::kCamera) return quoted(*o.camera, spelling);
  std::string out;
  for (const std::string& s : o.subsets) out += (out.empty() ? "" : ", ") + quoted(s, spelling);
  return spelling == OptionSpelling::kPython ? "[" + out + "]" : out;
}

// "the cleargrasp reader takes no --camera option (its options: --subset)".
std::string not_taken(const DatasetReaderInfo& reader, DatasetOption option,
                      OptionSpelling spelling) {
  std::vector<std::string> names;
  for (const ReaderOption& o : reader.options) names.push_back(option_name(o.option, spelling));
  std::string out = "the " + reader.name + " reader takes no " + option_name(option, spelling) +
                    " option (its options: ";
  out += names.empty() ? std::string("none") : join_words(names, "and");
  return out + ")";
}

// The plural the value messages use: "splits", "cameras", "subsets".
std::string plural(DatasetOption option) {
  return option_name(option, OptionSpelling::kPython) + "s";
}

void check_value(const DatasetOptions& o, const DatasetReaderInfo& reader, const ReaderOption& r,
                 OptionSpelling spelling, const std::string& root) {
  const auto unknown = [&](const std::string& value, const std::string& expected) {
    throw IoError(root, as_given(r.option, quoted(value, spelling), spelling) + ": unknown " +
                            reader.display_name + " " +
                            option_name(r.option, OptionSpelling::kPython) + " '" + value + "' (" +
                            expected + ")");
  };
  const auto known = [&](const std::string& v) {
    return std::find(r.values.begin(), r.values.end(), v) != r.values.end();
  };
  const std::string listed = "the " + plural(r.option) + " are " + join_words(r.values, "and");
  if (r.option != DatasetOption::kSubsets) {
    const std::string& value = r.option == DatasetOption::kSplit ? *o.split : *o.camera;
    if (!known(value)) unknown(value, listed);
    return;
  }
  for (const std::string& subset : o.subsets) {
    // A top-level folder alone or with one folder below it (a trailing '/' is allowed).
    std::string s = subset;
    while (!s.empty() && s.back() == '/') s.pop_back();
    const auto slash = s.find('/');
    if (!known(s.substr(0, slash)) ||
        (slash != std::string::npos && s.find('/', slash + 1) != std::string::npos))
      unknown(subset, listed + ", alone or with one folder below" +
                          (r.values.empty() ? "" : ", e.g. " + r.values.front() + "/<folder>"));
  }
}

}  // namespace

const std::vector<DatasetOption>& all_dataset_options() {
  static const std::vector<DatasetOption> options = {DatasetOption::kSplit, DatasetOption::kCamera,
                                                     DatasetOption::kSubsets};
  return options;
}

std::string option_name(DatasetOption option, OptionSpelling spelling) {
  const char* name = option == DatasetOption::kSplit    ? "split"
                     : option == DatasetOption::kCamera ? "camera"
                                                        : "subset";
  return spelling == OptionSpelling::kCommandLine ? std::string("--") + name : std::string(name);
}

std::vector<std::string> dataset_names() {
  std::vector<std::string> names;
  for (const DatasetReaderInfo& r : dataset_readers()) names.push_back(r.name);
  return names;
}

const DatasetReaderInfo* dataset_reader(std::string_view name) {
  for (const DatasetReaderInfo& r : dataset_readers())
    if (r.name == name) return &r;
  return nullptr;
}

const DatasetReaderInfo& find_dataset_reader(std::string_view name) {
  if (const DatasetReaderInfo* r = dataset_reader(name)) return *r;
  throw IoError("--dataset", unknown_dataset(name));
}

const ReaderOption* find_option(const DatasetReaderInfo& reader, DatasetOption option) {
  for (const ReaderOption& o : reader.options)
    if (o.option == option) return &o;
  return nullptr;
}

bool option_given(const DatasetOptions& options, DatasetOption option) {
  switch (option) {
    case DatasetOption::kSplit:
      return options.split.has_value();
    case DatasetOption::kCamera:
      return options.camera.has_value();
    case DatasetOption::kSubsets:
      return !options.subsets.empty();
  }
  return false;
}

void check_dataset_options(const DatasetOptions& options, OptionSpelling spelling) {
  const std::string root = options.root.string();
  const DatasetReaderInfo* reader = dataset_reader(options.dataset);
  if (!reader) throw IoError(root, unknown_dataset(options.dataset));
  for (const DatasetOption option : all_dataset_options()) {
    if (!option_given(options, option)) continue;
    const ReaderOption* taken = find_option(*reader, option);
    if (!taken)
      throw IoError(root, as_given(option, given_values(options, option, spelling), spelling) +
                              ": " + not_taken(*reader, option, spelling));
    check_value(options, *reader, *taken, spelling, root);
  }
}

DatasetOptions with_reader_defaults(const DatasetOptions& options) {
  DatasetOptions o = options;
  const DatasetReaderInfo* reader = dataset_reader(options.dataset);
  if (!reader) return o;
  for (const ReaderOption& r : reader->options) {
    if (r.option == DatasetOption::kSplit && !o.split) o.split = r.default_value;
    if (r.option == DatasetOption::kCamera && !o.camera) o.camera = r.default_value;
  }
  return o;
}

DatasetOptions resolve_dataset_options(const DatasetOptions& options, OptionSpelling spelling) {
  check_dataset_options(options, spelling);
  return with_reader_defaults(options);
}

std::string describe_option(const ReaderOption& option) {
  std::string out = option.help + ": " + join_words(option.values, "or");
  if (option.option == DatasetOption::kSubsets) out += ", alone or with one folder below";
  if (!option.default_value.empty()) out += " (default " + option.default_value + ")";
  if (option.option == DatasetOption::kSubsets) out += " (default: every one present)";
  return out;
}

}  // namespace hdc::io
