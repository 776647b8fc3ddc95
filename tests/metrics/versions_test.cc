// The judge's and the follower's versions (issue 24): every result records
// judge_version and follower_version, and a change to the judge's config
// file, the follower's defaults or personas, or what either computes on a
// fixed set of instructions must come with a version bump. Each table below
// holds the hash of every released version; a change without a bump fails
// here. To release a version: bump the version (judge_vN.json's "version"
// and file name, or kFollowerVersion), run this test, and add the printed
// hashes as a new row (never edit an old one).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "common/truth_world.h"
#include "gist/common/strings.h"
#include "gist/metrics/follower.h"
#include "gist/metrics/instruction_judge.h"
#include "gist/metrics/instruction_metrics.h"

namespace gist::metrics {
namespace {

// FNV-1a 64 of the config file's bytes (JudgeConfig::sha) per judge version.
const std::map<std::string, std::string> kJudgeConfigHashes = {
    {"judge_v2", "6dfe373b88710a57"},
};

// FollowerConfigHash() per follower version.
const std::map<std::string, std::string> kFollowerConfigHashes = {
    {"follower_v2", "ee1822a95a7cb4b3"},
};

// What the judge and the follower compute on fixed instructions (below) on
// the paper-grocery test store, per "judge_version/follower_version".
const std::map<std::string, std::string> kBehaviourHashes = {
    {"judge_v2/follower_v2", "6e2939b32bca7137"},
};

// Doubles rounded to 1e-9 so the fingerprint is of the values, not of the
// last bits of their printing.
nlohmann::json Rounded(const nlohmann::json& j) {
  if (j.is_number_float()) return std::round(j.get<double>() * 1e9) / 1e9;
  if (j.is_object() || j.is_array()) {
    nlohmann::json o = j;
    for (auto it = o.begin(); it != o.end(); ++it) *it = Rounded(*it);
    return o;
  }
  return j;
}

TEST(Versions, TheJudgesConfigHashBelongsToItsVersion) {
  auto cfg = JudgeConfig::Load(JudgeConfig::DefaultPath());
  ASSERT_TRUE(cfg) << cfg.error().message;
  auto it = kJudgeConfigHashes.find(cfg->version);
  ASSERT_NE(it, kJudgeConfigHashes.end())
      << "a new judge version " << cfg->version
      << ": add its row, sha = " << cfg->sha;
  EXPECT_EQ(cfg->sha, it->second)
      << JudgeConfig::DefaultPath() << " changed without a version bump ("
      << cfg->version << "); its sha is now " << cfg->sha;
  EXPECT_NE(JudgeConfig::DefaultPath().filename().string().find(cfg->version),
            std::string::npos)
      << "the file is named after its version";
}

TEST(Versions, TheFollowersConfigHashBelongsToItsVersion) {
  auto it = kFollowerConfigHashes.find(kFollowerVersion);
  ASSERT_NE(it, kFollowerConfigHashes.end())
      << "a new follower version " << kFollowerVersion
      << ": add its row, hash = " << FollowerConfigHash();
  EXPECT_EQ(FollowerConfigHash(), it->second)
      << "the follower's defaults or personas changed without a version bump "
         "("
      << kFollowerVersion << "); the hash is now " << FollowerConfigHash();
}

TEST(Versions, WhatTheJudgeAndTheFollowerComputeBelongsToTheirVersions) {
  const test_support::TruthWorld w(1);
  nlohmann::json all = nlohmann::json::array();
  FollowerParams p;
  p.trials = 20;
  int n = 0;
  for (const auto& s : w.store.scene.scenarios) {
    if (n++ == 4) break;
    const TruthRoute r = w.RouteOf(s);
    std::string exact, vague;
    for (const auto& seg : r.segments) {
      if (!seg.turn.empty()) {
        exact += "Turn " + seg.turn + ". ";
        vague += "Turn " + seg.turn + " toward the red crates. ";
      }
      exact += StrFormat("Walk forward about %d meters. ",
                         static_cast<int>(std::lround(seg.length_m)));
      vague += "Walk forward past the shopping cart. ";
    }
    exact += "Then stop. The " + s.target + " is on your " + r.goal_side + ".";
    vague += "You will find the " + s.target + " nearby.";
    // The exact text told backwards (the end first).
    std::vector<std::string> sentences;
    for (size_t at = 0; at < exact.size();) {
      size_t end = exact.find(". ", at);
      end = end == std::string::npos ? exact.size() : end + 2;
      sentences.push_back(exact.substr(at, end - at));
      at = end;
    }
    std::string backwards;
    for (auto it = sentences.rbegin(); it != sentences.rend(); ++it)
      backwards += *it + " ";
    for (const std::string& text :
         {exact,
          vague,
          backwards,
          std::string("Head north, then east, to the ") + s.target + "."}) {
      const InstructionEvaluation e =
          EvaluateInstruction(text,
                              s.target,
                              w.store.scene.entrance,
                              r,
                              w.truth,
                              w.config,
                              p,
                              SeedOf(s.id));
      all.push_back({{"judge", ToJson(e.judge)}, {"follow", ToJson(e.follow)}});
    }
  }
  const std::string hash = StrFormat(
      "%016llx", static_cast<unsigned long long>(SeedOf(Rounded(all).dump())));
  const std::string key = w.config.version + "/" + kFollowerVersion;
  auto it = kBehaviourHashes.find(key);
  ASSERT_NE(it, kBehaviourHashes.end())
      << "new versions " << key << ": add their row, hash = " << hash;
  EXPECT_EQ(hash, it->second)
      << "the judge's or the follower's results changed without a version "
         "bump ("
      << key << "); the hash is now " << hash;
}

}  // namespace
}  // namespace gist::metrics
