// The ground truth the route-instruction tests and benchmark share: a
// generated paper-grocery store (tests/common/cached_store.h), the shipped
// judge config (with the judge's own vocabulary: no ontology here, the
// judge never reads GIST's), the judge's truth store, and a scenario's
// ground-truth route.
//
//   const test_support::TruthWorld w(1);
//   metrics::TruthRoute r = w.RouteOf(w.store.scene.scenarios[0]);
#pragma once

#include <cstdint>

#include "common/cached_store.h"
#include "gist/metrics/instruction_judge.h"

namespace gist::test_support {

struct TruthWorld {
  explicit TruthWorld(uint64_t seed = 1)
      : store(CachedStore("paper-grocery", seed)),
        config(Loaded(
            metrics::JudgeConfig::Load(metrics::JudgeConfig::DefaultPath()))),
        truth(metrics::MakeTruthStore(
            store.scene, store.catalogue, store.occupancy)) {}

  const generators::GeneratedStore& store;
  metrics::JudgeConfig config;
  metrics::TruthStore truth;

  metrics::TruthRoute RouteOf(const scenes::Scenario& s) const {
    return metrics::MakeTruthRoute(truth,
                                   store.scene.entrance,
                                   s.route_m,
                                   s.goal_m,
                                   s.sku_id,
                                   store.catalogue,
                                   config);
  }

 private:
  // GIST_CHECKs a shipped file's load (a fixture, not input).
  template <typename T>
  static T Loaded(Result<T> r) {
    GIST_CHECK(r.has_value(), r.has_value() ? "" : r.error().message);
    return *std::move(r);
  }
};

// The shipped judge config alone, loaded once, for tests that need no store
// (GIST_CHECKs the load: a fixture, not input).
inline const metrics::JudgeConfig& ShippedJudgeConfig() {
  static const metrics::JudgeConfig* c = [] {
    auto r = metrics::JudgeConfig::Load(metrics::JudgeConfig::DefaultPath());
    GIST_CHECK(r.has_value(), r.has_value() ? "" : r.error().message);
    return new metrics::JudgeConfig(*std::move(r));
  }();
  return *c;
}

}  // namespace gist::test_support
