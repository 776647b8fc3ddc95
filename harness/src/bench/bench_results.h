// results.json of `gist bench` (format_version 1): every figure of a run,
// read from what the stages wrote (the map's metrics.json and map.json, the
// store's scene.json), never recomputed here.
//
// Capabilities that are not built yet keep their keys with null values and
// are named in "pending"; a capability plugs in by filling its section in
// CollectResults() (and a table in reports/bench_report.cc). No placeholder
// numbers: a figure is either measured or null.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"

namespace gist::harness::bench {

inline constexpr int kResultsFormatVersion = 1;

// Where the run came from: the command line (/proc/self/cmdline), the git
// commit of the source tree the binary or the working folder lies in ("unknown"
// when there is none), the machine (hostname, nproc, CPU model) and the date
// (UTC, ISO 8601).
nlohmann::json Provenance(const std::string& gist_version);

struct CollectInput {
  std::filesystem::path store_dir;  // gist generate's output
  std::filesystem::path map_dir;    // gist map's output (metrics.json too)
};

// Fills occupancy, topology, scenarios, reach, keyframes, semantic_map (and
// store, timings_s.evaluate_parts) of `results` from the stage outputs.
// Errors name the file and key.
Status CollectResults(const CollectInput& in, nlohmann::json& results);

// Adds every key of a capability not built yet (zones.pixel_accuracy,
// search.success_rate, localization.*, instructions.<method>.*) as null when
// absent, and sets results["pending"] to the dotted names of every null
// figure (a store that places no scenarios leaves reach.* null, say), less
// the paper's reference figures under instructions.paper.
void MarkPending(nlohmann::json& results);

// results["calibrations"]: every default that was calibrated, fitted or
// engineered to meet a paper figure, or assumed rather than measured — the
// parameter and its value here, what it was set on and how, the figures it
// shapes (dotted keys of results.json), and "in_sample": whether this run's
// store is the one it was set on (so its figures there are the fit itself,
// not a measurement). Reads results["preset"], ["seed"] and ["config"].
void LabelCalibrations(nlohmann::json& results);

// The keys the issue requires in every results.json (dotted).
const std::vector<std::string>& RequiredKeys();

// Every numeric leaf of `j` as (dotted key, value); arrays index as "[i]".
std::vector<std::pair<std::string, double>> NumericLeaves(
    const nlohmann::json& j);

// A fixed-width table of each numeric key of A and B: A, B, B − A and
// (B − A) / |A|; keys present on one side only show "-" on the other.
std::string CompareResultsTable(const nlohmann::json& a,
                                const nlohmann::json& b,
                                const std::string& a_name,
                                const std::string& b_name);

}  // namespace gist::harness::bench
