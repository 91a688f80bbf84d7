// Which hdc-eval this is: the project version and the git commit it was configured from, for
// `--version`, the Python module's __version__ and every run's provenance.
#pragma once

namespace hdc::core {

// "0.1.0"
const char* hdc_eval_version();
// The short commit hash at configure time, or "unknown" outside a git checkout.
const char* git_commit();

}  // namespace hdc::core
