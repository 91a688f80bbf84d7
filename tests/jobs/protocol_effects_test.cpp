// jobs::measure_protocol_effects: each step's numbers are those of an evaluation under that
// step's protocol with freshly loaded methods (the model, loaded once, follows every step's input
// rules), and invalid options are refused before any work.
#include "jobs/protocol_effects.h"

#include <gtest/gtest.h>

#include "job_fixture.h"
#include "jobs/error.h"
#include "jobs/model_method.h"
#include "metrics/protocol_rules.h"
#include "runs/evaluation.h"

namespace {

using hdc::jobs::JobError;
using hdc::jobs::ProtocolEffectsOptions;

ProtocolEffectsOptions transcg_to_tdcnet_code() {
  ProtocolEffectsOptions o;
  o.from = "transcg";
  o.to = "tdcnet-code";
  o.dataset = hdc::test::small_transcg();
  o.dataset.split = "test";  // one scene: the model runs twice per step (12 times here)
  o.methods.models = {{"demo", hdc::test::demo_weights("tdcnet-demo-smfm0-btmfm0.h5")}};
  o.methods.builtins = {"raw"};
  o.methods.threads = 1;
  return o;
}

TEST(ProtocolEffectsJob, EachStepEqualsAFreshEvaluationUnderItsProtocol) {
  const ProtocolEffectsOptions options = transcg_to_tdcnet_code();
  const hdc::jobs::ProtocolEffects effects = hdc::jobs::measure_protocol_effects(options);
  ASSERT_FALSE(effects.rules.empty());
  EXPECT_EQ(effects.rules.back(), "empty_mask");  // taken last
  ASSERT_EQ(effects.rows.size(), 2 * (effects.rules.size() + 1));

  const auto dataset = hdc::io::open_dataset(options.dataset);
  hdc::metrics::Protocol protocol = hdc::metrics::make_protocol("transcg");
  const hdc::metrics::Protocol to = hdc::metrics::make_protocol("tdcnet-code");
  for (std::size_t step = 0; step <= effects.rules.size(); ++step) {
    if (step > 0) hdc::metrics::take_rule(protocol, to, effects.rules[step - 1]);
    std::vector<std::unique_ptr<hdc::runs::Predictor>> methods;
    methods.push_back(
        hdc::jobs::make_model_method("demo", options.methods.models[0].second, protocol, 1)
            .predictor);
    methods.push_back(hdc::runs::make_raw_predictor());
    hdc::runs::EvaluationOptions evaluation;
    evaluation.protocol = protocol;
    evaluation.threads = 1;
    const hdc::runs::EvaluationResult fresh = hdc::runs::evaluate(*dataset, methods, evaluation);
    for (std::size_t m = 0; m < 2; ++m) {
      const auto& row = effects.rows[2 * step + m];
      SCOPED_TRACE(row.method + " at step " + std::to_string(step) + " (" + row.rule + ")");
      EXPECT_EQ(row.step, step);
      EXPECT_EQ(row.method, fresh.methods[m].name);
      EXPECT_EQ(row.frames, fresh.methods[m].summary.frames);
      ASSERT_EQ(row.metrics.has_value(), fresh.methods[m].summary.metrics.has_value());
      if (row.metrics) {
        EXPECT_EQ(row.metrics->rmse, fresh.methods[m].summary.metrics->rmse);
        EXPECT_EQ(row.metrics->mae, fresh.methods[m].summary.metrics->mae);
        EXPECT_EQ(row.metrics->d105, fresh.methods[m].summary.metrics->d105);
      }
    }
  }
}

TEST(ProtocolEffectsJob, InvalidOptionsAreRefusedBeforeAnyWork) {
  ProtocolEffectsOptions o = transcg_to_tdcnet_code();
  o.to = "no-such-protocol";
  EXPECT_NE(o.invalid_reason().find("unknown protocol 'no-such-protocol'"), std::string::npos);
  o = transcg_to_tdcnet_code();
  o.methods = {};
  EXPECT_EQ(o.invalid_reason(), "--diff with --dataset needs --weights, --pred or --method");
  o = transcg_to_tdcnet_code();
  o.methods.predictions = {{"a/b", "missing.h5"}};
  EXPECT_NE(o.invalid_reason().find("--pred a/b=..."), std::string::npos) << o.invalid_reason();
  o.methods.predictions = {{"a+b", "x.h5"}, {"a-b", "y.h5"}};
  EXPECT_NE(o.invalid_reason().find("would share their error-map files"), std::string::npos);
  o = transcg_to_tdcnet_code();
  o.dataset.root.clear();
  EXPECT_THROW(hdc::jobs::measure_protocol_effects(o), JobError);
}

}  // namespace
