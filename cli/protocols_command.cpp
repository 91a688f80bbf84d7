// `hdc-eval protocols`: the named protocols (paper protocols and the presets that reproduce each
// upstream repository's code), one protocol's rules with their upstream sources (--show), and
// where two differ, rule by rule (--diff A B). With --dataset, --diff also prints each rule's
// measured effect (jobs/protocol_effects.h).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/dataset_options.h"
#include "cli/evaluation_options.h"
#include "io/dataset_registry.h"
#include "jobs/protocol_effects.h"
#include "metrics/protocol.h"
#include "metrics/protocol_rules.h"

namespace hdc::cli {
namespace {

struct ProtocolsArgs {
  std::string show;
  std::vector<std::string> diff;
  std::string format = "text";
  io::DatasetOptions dataset;
  std::vector<std::string> methods;
  std::vector<std::string> predictions;
  std::vector<std::string> weights;
  int threads = 0;
};

void list(std::ostream& out) {
  out << "protocol              description\n";
  for (const auto& name : metrics::protocol_names()) {
    char line[64];
    std::snprintf(line, sizeof line, "%-21s ", name.c_str());
    out << line << metrics::make_protocol(name).description << "\n";
  }
  std::string defaults;
  for (const io::DatasetReaderInfo& r : io::dataset_readers())
    defaults += (defaults.empty() ? "" : ", ") + r.default_protocol + " for --dataset " + r.name;
  out << "\nDefaults: " << defaults
      << ". `hdc-eval protocols --show NAME` lists a protocol's rules and their upstream sources; "
         "`--diff A B` where two differ.\n";
}

void show(const std::string& name, std::ostream& out) {
  const metrics::Protocol p = metrics::make_protocol(name);
  out << p.name << ": " << p.description << "\n";
  for (const auto& r : metrics::protocol_rules(p)) {
    out << "  " << r.key << ": " << r.value << "\n";
    if (!r.source.empty()) out << "      from: " << r.source << "\n";
  }
}

void print_diff(const metrics::Protocol& a, const metrics::Protocol& b, bool markdown,
                std::ostream& out) {
  const auto ra = metrics::protocol_rules(a), rb = metrics::protocol_rules(b);
  if (markdown) {
    out << "| rule | `" << a.name << "` | `" << b.name << "` |\n|---|---|---|\n";
  } else {
    out << "rules where " << a.name << " and " << b.name << " differ:\n";
  }
  std::size_t n = 0;
  for (std::size_t k = 0; k < ra.size(); ++k) {
    if (ra[k].value == rb[k].value) continue;
    ++n;
    if (markdown) {
      out << "| " << ra[k].key << " | " << ra[k].value << " (" << ra[k].source << ") | "
          << rb[k].value << " (" << rb[k].source << ") |\n";
    } else {
      out << "  " << ra[k].key << "\n    " << a.name << ": " << ra[k].value
          << "\n      from: " << ra[k].source << "\n    " << b.name << ": " << rb[k].value
          << "\n      from: " << rb[k].source << "\n";
    }
  }
  if (n == 0 && !markdown) out << "  (none: the two protocols score identically)\n";
}

std::string number(const std::optional<metrics::MetricValues>& v, double metrics::MetricValues::*f,
                   const char* format) {
  if (!v) return "NaN";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, (*v).*f);
  return buffer;
}

// The measured effects as one markdown table: one row per (step, method) with the change from
// the step before.
void print_effects(const jobs::ProtocolEffects& effects, const std::string& to, bool markdown,
                   std::ostream& out) {
  const char* header =
      "| step | rule taken from `%s` | method | frames | empty | RMSE | REL | MAE | d1.05 | d1.10 "
      "| d1.25 | RMSE change |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  char line[512];
  std::snprintf(line, sizeof line, header, to.c_str());
  out << (markdown ? ""
                   : "measured on " + std::to_string(effects.frames) + " frames of " +
                         effects.dataset + " (markdown table):\n")
      << line;
  for (const jobs::ProtocolEffectRow& row : effects.rows) {
    const auto& v = row.metrics;
    std::string change;
    if (row.rmse_change) {
      char c[32];
      std::snprintf(c, sizeof c, "%+.3g %%", 100.0 * *row.rmse_change);
      change = c;
    } else if (row.step > 0 && !v) {
      change = "NaN";
    }
    std::snprintf(line, sizeof line,
                  "| %zu | %s | %s | %llu | %llu | %s | %s | %s | %s | %s | %s | %s |\n", row.step,
                  row.step == 0 ? row.rule.c_str() : ("`" + row.rule + "`").c_str(),
                  row.method.c_str(), static_cast<unsigned long long>(row.frames),
                  static_cast<unsigned long long>(row.empty_mask),
                  number(v, &metrics::MetricValues::rmse, "%.6f").c_str(),
                  number(v, &metrics::MetricValues::rel, "%.6f").c_str(),
                  number(v, &metrics::MetricValues::mae, "%.6f").c_str(),
                  number(v, &metrics::MetricValues::d105, "%.3f").c_str(),
                  number(v, &metrics::MetricValues::d110, "%.3f").c_str(),
                  number(v, &metrics::MetricValues::d125, "%.3f").c_str(), change.c_str());
    out << line;
  }
}

}  // namespace

void add_protocols_command(CLI::App& app) {
  auto args = std::make_shared<ProtocolsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "protocols",
      "The evaluation protocols and upstream-code presets; --show NAME, --diff A B (with "
      "--dataset: the measured effect of each differing rule)");
  const auto names = metrics::protocol_names();
  cmd->add_option("--show", args->show, "List one protocol's rules and their upstream sources")
      ->check(CLI::IsMember(names));
  cmd->add_option("--diff", args->diff, "Two protocols: print the rules where they differ")
      ->expected(2)
      ->check(CLI::IsMember(names));
  cmd->add_option("--format", args->format, "text or markdown (--diff)")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "markdown"}));
  add_dataset_options(*cmd, args->dataset, false,
                      "With --diff: measure each rule's effect on a dataset");
  cmd->add_option("--method", args->methods, "Built-in method: raw or inpaint")
      ->check(CLI::IsMember({"raw", "inpaint"}));
  cmd->add_option("--pred", args->predictions, "Stored predictions NAME=PATH");
  cmd->add_option("--weights", args->weights, "Model NAME=FILE.h5, run on the CPU at each step");
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)");
  cmd->callback([args] {
    check_dataset_arguments(args->dataset);
    const bool markdown = args->format == "markdown";
    if (!args->show.empty()) {
      show(args->show, std::cout);
    } else if (args->diff.size() == 2) {
      const metrics::Protocol a = metrics::make_protocol(args->diff[0]);
      const metrics::Protocol b = metrics::make_protocol(args->diff[1]);
      print_diff(a, b, markdown, std::cout);
      if (!args->dataset.dataset.empty()) {
        jobs::ProtocolEffectsOptions options;
        options.from = a.name;
        options.to = b.name;
        options.dataset = args->dataset;
        options.methods.threads = args->threads;
        options.methods.builtins = args->methods;
        for (const std::string& spec : args->weights)
          options.methods.models.push_back(split_assignment(spec, "--weights"));
        for (const std::string& spec : args->predictions)
          options.methods.predictions.push_back(split_assignment(spec, "--pred"));
        const jobs::ProtocolEffects effects = jobs::measure_protocol_effects(options);
        std::cout << "\n";
        print_effects(effects, b.name, markdown, std::cout);
      }
    } else {
      list(std::cout);
    }
  });
}

}  // namespace hdc::cli
