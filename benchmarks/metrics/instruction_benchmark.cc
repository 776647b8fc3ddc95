// Route-instruction evaluation (issue 8): the rubric judge and the simulated
// follower on the paper-grocery store (seed 1), for each of the 15
// scenarios' ground-truth routes with a plain exact instruction:
//   metrics_benchmark --benchmark_filter=Instruction --benchmark_repetitions=5
//
//   BM_ParseAndJudge   parse + judge of one instruction (mean over the 15)
//   BM_Follow100       100 follower trials of one instruction
//   BM_AllScenarios    all 15: parse + judge + 100 trials each
//
// `gist map`'s instruction scoring does this for six methods per scenario
// (timings.json "instructions"); this isolates the metric's own cost.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "common/truth_world.h"
#include "gist/common/strings.h"
#include "gist/metrics/follower.h"
#include "gist/metrics/instruction_judge.h"
#include "gist/metrics/instruction_metrics.h"

namespace gist::metrics {
namespace {

struct World : test_support::TruthWorld {
  struct Case {
    std::string target, text;
    TruthRoute route;
  };
  std::vector<Case> cases;
  World() {
    for (const auto& s : store.scene.scenarios) {
      Case c;
      c.target = s.target;
      c.route = RouteOf(s);
      for (const auto& seg : c.route.segments) {
        if (!seg.turn.empty()) c.text += "Turn " + seg.turn + ". ";
        c.text += StrFormat("Walk about %.0f meters. ", seg.length_m);
      }
      c.text +=
          "Stop. The " + s.target + " is on your " + c.route.goal_side + ".";
      cases.push_back(std::move(c));
    }
  }
};

World& W() {
  static World* w = new World();
  return *w;
}

void BM_ParseAndJudge(benchmark::State& state) {
  World& w = W();
  size_t i = 0;
  for (auto _ : state) {
    const auto& c = w.cases[i++ % w.cases.size()];
    const ParsedInstruction ir = ParseInstruction(c.text, w.config, c.target);
    benchmark::DoNotOptimize(Judge(ir, c.route, w.truth, w.config));
  }
}
BENCHMARK(BM_ParseAndJudge)->Unit(benchmark::kMicrosecond);

void BM_Follow100(benchmark::State& state) {
  World& w = W();
  FollowerParams p;
  p.trials = 100;
  size_t i = 0;
  for (auto _ : state) {
    const auto& c = w.cases[i++ % w.cases.size()];
    FollowTask task{ParseInstruction(c.text, w.config, c.target),
                    w.store.scene.entrance,
                    c.route,
                    SeedOf(c.target)};
    benchmark::DoNotOptimize(Follow(task, w.truth, p));
  }
}
BENCHMARK(BM_Follow100)->Unit(benchmark::kMillisecond);

void BM_AllScenarios(benchmark::State& state) {
  World& w = W();
  FollowerParams p;
  p.trials = 100;
  for (auto _ : state) {
    for (const auto& c : w.cases)
      benchmark::DoNotOptimize(EvaluateInstruction(c.text,
                                                   c.target,
                                                   w.store.scene.entrance,
                                                   c.route,
                                                   w.truth,
                                                   w.config,
                                                   p,
                                                   SeedOf(c.target)));
  }
}
BENCHMARK(BM_AllScenarios)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gist::metrics
