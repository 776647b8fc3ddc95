#include "sweep/sweep_plan.h"

#include <gtest/gtest.h>

#include "bench/stage_cache.h"
#include "sweep/sweep_runners.h"

namespace gist::harness::sweep {
namespace {

using nlohmann::json;

json TwoByTwo() {
  return json::parse(R"({
    "format_version": 1, "name": "t", "presets": ["ci-small"], "seeds": [1, 2],
    "every": 60,
    "set": {"semantic.zones.k": 5},
    "grid": {"topology.turn_threshold_deg": [30, 90],
             "semantic.keyframes.similarity_threshold": [0.75, 0.9]}})");
}

Result<SweepPlan> Plan(const json& j) {
  GIST_ASSIGN_OR_RETURN(SweepSpec spec, SweepSpecFromJson(j, "spec.json"));
  return PlanSweep(spec, j, "spec.json", "test");
}

TEST(SweepPlan, GridTimesSeedsInKeyOrderLastKeyFastest) {
  auto plan = Plan(TwoByTwo());
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  ASSERT_EQ(plan->jobs.size(), 8u);
  EXPECT_EQ(plan->parameters,
            (std::vector<std::string>{"semantic.keyframes.similarity_threshold",
                                      "topology.turn_threshold_deg"}));
  const SweepJob& j1 = plan->jobs[1];
  EXPECT_EQ(j1.id, 1);
  EXPECT_EQ(j1.seed, 1u);
  EXPECT_EQ(j1.values, (std::vector<json>{0.75, 90}));
  EXPECT_EQ(plan->jobs[4].seed, 2u);
  EXPECT_EQ(plan->jobs[4].values, (std::vector<json>{0.75, 30}));
  const std::vector<std::string> want = {
      "--preset",
      "ci-small",
      "--seed",
      "1",
      "--every",
      "60",
      "--set",
      "semantic.zones.k=5",
      "--set",
      "semantic.keyframes.similarity_threshold=0.75",
      "--set",
      "topology.turn_threshold_deg=90"};
  EXPECT_EQ(j1.bench_args, want);
}

TEST(SweepPlan, MappingParametersShareOneCapturePerSeed) {
  auto plan = Plan(TwoByTwo());
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  ASSERT_EQ(plan->prepare.size(), 2u);
  for (const auto& job : plan->jobs)
    EXPECT_EQ(job.prepare, job.seed == 1 ? 0 : 1);
  EXPECT_EQ(plan->prepare[0].jobs, 4);
  EXPECT_EQ(plan->prepare[0].bench_args.back(), "render");
  EXPECT_NE(plan->prepare[0].render_hash, plan->prepare[1].render_hash);
}

TEST(SweepPlan, RenderParametersNeedTheirOwnCaptures) {
  json j = TwoByTwo();
  j["seeds"] = {1};
  j["grid"] = {{"render.trajectory.drift_translation_fraction", {0.0, 0.01}},
               {"topology.turn_threshold_deg", {30, 60}}};
  auto plan = Plan(j);
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  EXPECT_EQ(plan->jobs.size(), 4u);
  EXPECT_EQ(plan->prepare.size(), 2u);
}

TEST(SweepPlan, UnknownKeyFailsAtPlanNamingJobAndKey) {
  json j = TwoByTwo();
  j["grid"] = {{"topology.turn_treshold_deg", {30, 60}}};
  auto plan = Plan(j);
  ASSERT_FALSE(plan.has_value());
  EXPECT_NE(plan.error().message.find("job 0"), std::string::npos)
      << plan.error().message;
  EXPECT_NE(plan.error().message.find("turn_treshold_deg"), std::string::npos)
      << plan.error().message;
}

TEST(SweepPlan, ValueOutOfRangeFailsAtPlan) {
  json j = TwoByTwo();
  j["grid"] = {{"semantic.keyframes.similarity_threshold", {0.8, 7}}};
  auto plan = Plan(j);
  ASSERT_FALSE(plan.has_value());
  EXPECT_NE(plan.error().message.find("job 1"), std::string::npos)
      << plan.error().message;
}

TEST(SweepSpec, RejectsUnknownKeysDuplicatesAndBadNames) {
  json j = TwoByTwo();
  j["seed"] = 3;
  EXPECT_FALSE(SweepSpecFromJson(j, "s").has_value());
  j = TwoByTwo();
  j["seeds"] = {1, 1};
  EXPECT_FALSE(SweepSpecFromJson(j, "s").has_value());
  j = TwoByTwo();
  j["name"] = "a b";
  EXPECT_FALSE(SweepSpecFromJson(j, "s").has_value());
  j = TwoByTwo();
  j["grid"]["semantic.zones.k"] = {3, 5};  // also under "set"
  auto s = SweepSpecFromJson(j, "s");
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("semantic.zones.k"), std::string::npos);
  j = TwoByTwo();
  j["grid"]["topology.turn_threshold_deg"] = json::array();
  EXPECT_FALSE(SweepSpecFromJson(j, "s").has_value());
  j = TwoByTwo();
  j["format_version"] = 2;
  EXPECT_FALSE(SweepSpecFromJson(j, "s").has_value());
}

TEST(SweepPlan, RandomSamplesAreDeterministicAndInRange) {
  json j = TwoByTwo();
  j["seeds"] = {1};
  j.erase("grid");
  j["random"] = {{"samples", 16},
                 {"seed", 7},
                 {"parameters",
                  {{"simulated_labeler.accuracy", {{"min", 0.6}, {"max", 1.0}}},
                   {"topology.turn_threshold_deg",
                    {{"min", 20}, {"max", 80}, {"integer", true}}},
                   {"topology.merge_radius_m", {{"values", {0.3, 0.5}}}}}}};
  auto a = Plan(j);
  auto b = Plan(j);
  ASSERT_TRUE(a.has_value()) << a.error().message;
  ASSERT_EQ(a->jobs.size(), 16u);
  std::set<double> seen;
  for (size_t i = 0; i < a->jobs.size(); ++i) {
    EXPECT_EQ(a->jobs[i].values, b->jobs[i].values);
    const auto& v = a->jobs[i].values;  // accuracy, merge radius, turn
    EXPECT_GE(v[0].get<double>(), 0.6);
    EXPECT_LE(v[0].get<double>(), 1.0);
    EXPECT_TRUE(v[1] == 0.3 || v[1] == 0.5) << v[1];
    EXPECT_TRUE(v[2].is_number_integer());
    EXPECT_GE(v[2].get<int>(), 20);
    EXPECT_LE(v[2].get<int>(), 80);
    seen.insert(v[0].get<double>());
  }
  EXPECT_GT(seen.size(), 10u);  // draws differ
  j["random"]["seed"] = 8;
  auto c = Plan(j);
  ASSERT_TRUE(c.has_value());
  EXPECT_NE(c->jobs[0].values, a->jobs[0].values);
}

TEST(SweepPlan, RoundTripsThroughJobsJson) {
  auto plan = Plan(TwoByTwo());
  ASSERT_TRUE(plan.has_value());
  const json doc = PlanToJson(*plan, "cache");
  auto back = PlanFromJson(doc, "jobs.json");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->cache, "cache");
  EXPECT_EQ(PlanToJson(back->plan, "cache"), doc);
  json bad = doc;
  bad["jobs"][2]["id"] = 7;
  EXPECT_FALSE(PlanFromJson(bad, "jobs.json").has_value());
}

TEST(SweepRunners, SlurmArraysCoverEveryJobAndParallelResumes) {
  auto plan = Plan(TwoByTwo());
  ASSERT_TRUE(plan.has_value());
  const auto scripts =
      RunnerScripts(*plan, {"/opt/gist", "/data/sw", {"time=01:00:00"}});
  std::map<std::string, std::string> by_name;
  for (const auto& s : scripts) by_name[s.file] = s.text;
  ASSERT_EQ(by_name.size(), 4u);
  EXPECT_NE(by_name["sweep.sbatch"].find("#SBATCH --array=0-7\n"),
            std::string::npos);
  EXPECT_NE(by_name["prepare.sbatch"].find("#SBATCH --array=0-1\n"),
            std::string::npos);
  EXPECT_NE(by_name["sweep.sbatch"].find("#SBATCH --time=01:00:00\n"),
            std::string::npos);
  EXPECT_NE(by_name["run-parallel.sh"].find("--resume-failed"),
            std::string::npos);
  EXPECT_NE(by_name["run-parallel.sh"].find("--joblog \"$dir/joblog\""),
            std::string::npos);
  EXPECT_NE(by_name["submit-slurm.sh"].find("--dependency=afterok"),
            std::string::npos);
  EXPECT_EQ(ShellQuote("it's"), "'it'\\''s'");
}

}  // namespace
}  // namespace gist::harness::sweep
