// `hdc-eval protocols`: the named protocols (paper protocols and the presets that reproduce each
// upstream repository's code), one protocol's rules with their upstream sources (--show), and
// where two differ, rule by rule (--diff A B). With --dataset, --diff also measures each rule's
// effect: it scores the given methods under A, then switches A's rules to B's one at a time.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/dataset_options.h"
#include "cli/evaluation_options.h"
#include "io/dataset.h"
#include "io/dataset_registry.h"
#include "io/prediction_store.h"
#include "jobs/model_method.h"
#include "metrics/protocol.h"
#include "metrics/protocol_rules.h"
#include "runs/evaluation.h"
#include "runs/predictor.h"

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

// Rule keys where a and b differ, in rule order.
std::vector<std::string> differing_rules(const metrics::Protocol& a, const metrics::Protocol& b) {
  const auto ra = metrics::protocol_rules(a), rb = metrics::protocol_rules(b);
  std::vector<std::string> keys;
  for (std::size_t k = 0; k < ra.size(); ++k)
    if (ra[k].value != rb[k].value) keys.push_back(ra[k].key);
  return keys;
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

// Models take the protocol's input rules when built, so the methods are built for each step.
std::vector<std::unique_ptr<runs::Predictor>> build_methods(const ProtocolsArgs& args,
                                                            const metrics::Protocol& protocol) {
  std::vector<std::unique_ptr<runs::Predictor>> methods;
  for (const std::string& spec : args.weights) {
    const auto [name, file] = split_assignment(spec, "--weights");
    methods.push_back(jobs::make_model_method(name, file, protocol, args.threads).predictor);
  }
  for (const std::string& spec : args.predictions) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw std::runtime_error("--pred '" + spec + "': expected NAME=PATH");
    const std::string name = spec.substr(0, eq);
    methods.push_back(
        runs::make_store_predictor(name, io::PredictionSource::open(spec.substr(eq + 1), name)));
  }
  for (const std::string& m : args.methods) {
    if (m == "raw") methods.push_back(runs::make_raw_predictor());
    if (m == "inpaint") methods.push_back(runs::make_inpaint_predictor());
  }
  if (methods.empty())
    throw std::runtime_error("--diff with --dataset needs --weights, --pred or --method");
  return methods;
}

std::string number(const std::optional<metrics::MetricValues>& v, double metrics::MetricValues::*f,
                   const char* format) {
  if (!v) return "NaN";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, (*v).*f);
  return buffer;
}

// Scores the methods under a, then under a with b's rules taken one at a time (in rule order, the
// empty-mask rule last), and prints one row per (step, method) with the change from the step
// before.
void measure(const metrics::Protocol& a, const metrics::Protocol& b, const ProtocolsArgs& args,
             bool markdown, std::ostream& out) {
  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(args.dataset);
  runs::EvaluationOptions options;
  options.threads = args.threads;
  std::vector<std::pair<std::string, metrics::Protocol>> steps = {{"(" + a.name + ")", a}};
  // The empty-mask rule goes last: under `nan` every later step would read NaN too.
  std::vector<std::string> keys = differing_rules(a, b);
  std::stable_partition(keys.begin(), keys.end(),
                        [](const std::string& k) { return k != "empty_mask"; });
  for (const std::string& key : keys) {
    metrics::Protocol next = steps.back().second;
    metrics::take_rule(next, b, key);
    steps.push_back({key, next});
  }
  const char* header =
      "| step | rule taken from `%s` | method | frames | empty | RMSE | REL | MAE | d1.05 | d1.10 "
      "| d1.25 | RMSE change |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  char line[512];
  std::snprintf(line, sizeof line, header, b.name.c_str());
  out << (markdown ? ""
                   : "measured on " + std::to_string(dataset->size()) + " frames of " +
                         dataset->name() + " (markdown table):\n")
      << line;
  std::vector<std::optional<metrics::MetricValues>> previous;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    options.protocol = steps[s].second;
    const auto methods = build_methods(args, options.protocol);
    previous.resize(methods.size());
    const runs::EvaluationResult r = runs::evaluate(*dataset, methods, options);
    for (std::size_t m = 0; m < r.methods.size(); ++m) {
      const auto& sum = r.methods[m].summary;
      const auto& v = sum.metrics;
      std::string change = "";
      if (s > 0 && v && previous[m] && previous[m]->rmse != 0.0) {
        char c[32];
        std::snprintf(c, sizeof c, "%+.3g %%", 100.0 * (v->rmse / previous[m]->rmse - 1.0));
        change = c;
      } else if (s > 0) {
        change = v ? "" : "NaN";
      }
      std::snprintf(line, sizeof line,
                    "| %zu | %s | %s | %llu | %llu | %s | %s | %s | %s | %s | %s | %s |\n", s,
                    s == 0 ? steps[s].first.c_str() : ("`" + steps[s].first + "`").c_str(),
                    r.methods[m].name.c_str(), static_cast<unsigned long long>(sum.frames),
                    static_cast<unsigned long long>(sum.empty_mask),
                    number(v, &metrics::MetricValues::rmse, "%.6f").c_str(),
                    number(v, &metrics::MetricValues::rel, "%.6f").c_str(),
                    number(v, &metrics::MetricValues::mae, "%.6f").c_str(),
                    number(v, &metrics::MetricValues::d105, "%.3f").c_str(),
                    number(v, &metrics::MetricValues::d110, "%.3f").c_str(),
                    number(v, &metrics::MetricValues::d125, "%.3f").c_str(), change.c_str());
      out << line;
      previous[m] = v;
    }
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
        if (args->dataset.root.empty()) throw std::runtime_error("--dataset needs --root");
        std::cout << "\n";
        measure(a, b, *args, markdown, std::cout);
      }
    } else {
      list(std::cout);
    }
  });
}

}  // namespace hdc::cli
