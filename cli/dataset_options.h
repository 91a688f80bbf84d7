// The dataset selection options of every command that reads a dataset (the main job, ablate,
// compare, align, info, protocols): --dataset, --root, --split, --camera, --subset. Their choices
// and help come from the reader registry (io/dataset_registry.h), so a new reader needs no edit
// here.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "io/dataset.h"

namespace hdc::cli {

// Adds the options, writing into `options` (which must outlive `app`'s parsing). `required`:
// --dataset and --root must be given. `group`: the help group (empty: CLI11's default).
// `subset_note` is appended to --subset's help (what the command does without it).
void add_dataset_options(CLI::App& app, io::DatasetOptions& options, bool required,
                         const std::string& group = {}, const std::string& subset_note = {});

// Checks the parsed options against the registry (io::check_dataset_options: an option the
// reader does not take, a value it does not know). Without --dataset nothing is checked, but a
// selection option given is an error naming it. Throws io::IoError or std::runtime_error.
void check_dataset_arguments(const io::DatasetOptions& options);

}  // namespace hdc::cli
