#include "cli/dataset_options.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "io/dataset_registry.h"

namespace hdc::cli {
namespace {

// "transcg: scene list of metadata.json: train, test or all (default test)", one entry per reader
// that takes the option.
std::string option_help(io::DatasetOption option) {
  std::string help;
  for (const io::DatasetReaderInfo& reader : io::dataset_readers())
    if (const io::ReaderOption* o = io::find_option(reader, option))
      help += (help.empty() ? "" : "; ") + reader.name + ": " + io::describe_option(*o);
  return help;
}

// Every value some reader allows for the option (split, camera).
std::vector<std::string> option_values(io::DatasetOption option) {
  std::vector<std::string> values;
  for (const io::DatasetReaderInfo& reader : io::dataset_readers())
    if (const io::ReaderOption* o = io::find_option(reader, option))
      for (const std::string& v : o->values)
        if (std::find(values.begin(), values.end(), v) == values.end()) values.push_back(v);
  return values;
}

std::string reader_list() {
  std::string list;
  for (const io::DatasetReaderInfo& reader : io::dataset_readers())
    list += (list.empty() ? "" : ", ") + reader.name;
  return list;
}

}  // namespace

void add_dataset_options(CLI::App& app, io::DatasetOptions& options, bool required,
                         const std::string& group, const std::string& subset_note) {
  io::DatasetOptions* o = &options;
  std::vector<CLI::Option*> added;
  added.push_back(app.add_option("--dataset", o->dataset,
                                 "Dataset reader: " + reader_list() +
                                     " (`hdc-eval info` without --dataset describes them)")
                      ->check(CLI::IsMember(io::dataset_names())));
  added.push_back(app.add_option("--root", o->root, "Dataset root folder"));
  if (required)
    for (CLI::Option* option : added) option->required();
  // split and camera are optional: unset means not given, so the check can tell a value the
  // user gave to a reader that takes no such option from the reader's default.
  added.push_back(app.add_option_function<std::string>(
                         "--split", [o](const std::string& v) { o->split = v; },
                         option_help(io::DatasetOption::kSplit))
                      ->check(CLI::IsMember(option_values(io::DatasetOption::kSplit))));
  added.push_back(app.add_option_function<std::string>(
                         "--camera", [o](const std::string& v) { o->camera = v; },
                         option_help(io::DatasetOption::kCamera))
                      ->check(CLI::IsMember(option_values(io::DatasetOption::kCamera))));
  added.push_back(app.add_option("--subset", o->subsets,
                                 option_help(io::DatasetOption::kSubsets) + subset_note));
  if (!group.empty())
    for (CLI::Option* option : added) option->group(group);
}

void check_dataset_arguments(const io::DatasetOptions& options) {
  if (options.dataset.empty()) {
    for (const io::DatasetOption option : io::all_dataset_options())
      if (io::option_given(options, option))
        throw std::runtime_error(io::option_name(option, io::OptionSpelling::kCommandLine) +
                                 " selects frames of a dataset: give --dataset too");
    return;
  }
  io::check_dataset_options(options);
}

}  // namespace hdc::cli
