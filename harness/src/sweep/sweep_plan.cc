#include "sweep/sweep_plan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "bench/bench_config.h"
#include "bench/stage_cache.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"

namespace gist::harness::sweep {
namespace {

using nlohmann::json;

bool IsScalar(const json& v) {
  return v.is_number() || v.is_boolean() || v.is_string();
}

bool ValidName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                    (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

// A list of scalars under `key` of `j` (at `path`), non-empty.
Result<std::vector<json>> ScalarList(const json& value,
                                     const std::string& path) {
  if (!value.is_array() || value.empty())
    return InvalidArgument(path + ": must be a non-empty array of values");
  std::vector<json> out;
  std::set<std::string> seen;
  for (const json& v : value) {
    if (!IsScalar(v))
      return InvalidArgument(path + ": " + v.dump() +
                             ": values must be numbers, booleans or strings");
    if (!seen.insert(v.dump()).second)
      return InvalidArgument(path + ": " + v.dump() + " is listed twice");
    out.push_back(v);
  }
  return out;
}

Result<RandomParameter> RandomParameterFromJson(const std::string& key,
                                                const json& j,
                                                const std::string& path) {
  RandomParameter p;
  p.key = key;
  if (!j.is_object())
    return InvalidArgument(path +
                           ": must be an object {\"min\", \"max\"} or "
                           "{\"values\": [...]}");
  JsonReader r(j, path);
  json values;
  r.Optional("values", values);
  r.Optional("min", p.min);
  r.Optional("max", p.max);
  r.Optional("integer", p.integer);
  r.Optional("log", p.log);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (j.contains("values")) {
    if (j.contains("min") || j.contains("max"))
      return InvalidArgument(path + ": give either values or min and max");
    GIST_ASSIGN_OR_RETURN(p.values, ScalarList(values, path + ".values"));
    return p;
  }
  if (!j.contains("min") || !j.contains("max"))
    return InvalidArgument(path + ": needs min and max (or values)");
  if (!(p.min <= p.max))
    return InvalidArgument(
        StrFormat("%s: min = %g > max = %g", path.c_str(), p.min, p.max));
  if (p.log && p.min <= 0)
    return InvalidArgument(path + ": log sampling needs min > 0");
  if (p.integer && (std::floor(p.min) != p.min || std::floor(p.max) != p.max))
    return InvalidArgument(path + ": integer sampling needs integer min, max");
  return p;
}

// Uniform in [0, 1) from the engine's raw output: std::mt19937_64's sequence
// is fixed by the standard, the distributions' algorithms are not.
double Unit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

json Draw(const RandomParameter& p, std::mt19937_64& rng) {
  const double u = Unit(rng);
  if (!p.values.empty()) {
    const size_t i =
        std::min(p.values.size() - 1, static_cast<size_t>(u * p.values.size()));
    return p.values[i];
  }
  if (p.integer) {
    const double span = p.max - p.min + 1;
    return static_cast<int64_t>(std::min(p.max, p.min + std::floor(u * span)));
  }
  const double v =
      p.log
          ? std::exp(std::log(p.min) + u * (std::log(p.max) - std::log(p.min)))
          : p.min + u * (p.max - p.min);
  // Six significant digits: readable in the CSV and on a --set.
  return std::stod(StrFormat("%.6g", v));
}

std::string JobLabel(const SweepJob& job,
                     const std::vector<std::string>& params) {
  std::string s = StrFormat("job %d (%s seed %llu",
                            job.id,
                            job.preset.c_str(),
                            static_cast<unsigned long long>(job.seed));
  for (size_t i = 0; i < params.size(); ++i)
    s.append(", ").append(params[i]).append("=").append(
        ValueText(job.values[i]));
  return s + ")";
}

}  // namespace

std::string ValueText(const json& value) {
  return value.is_string() ? value.get<std::string>() : value.dump();
}

std::string JobFolderName(int id) { return StrFormat("%04d", id); }

Result<SweepSpec> SweepSpecFromJson(const json& j, const std::string& source) {
  SweepSpec s;
  if (!j.is_object()) return InvalidArgument(source + ": must be an object");
  JsonReader r(j, source);
  int version = 0;
  r.Required("format_version", version);
  r.Required("name", s.name);
  r.Optional("description", s.description);
  r.Required("presets", s.presets);
  r.Required("seeds", s.seeds);
  r.Optional("every", s.every);
  r.Optional("frames", s.frames);
  r.Optional("series", s.series);
  const json& set = r.Object("set");
  const json& grid = r.Object("grid");
  const json& random = r.Object("random");
  GIST_RETURN_IF_ERROR(r.Finish());
  if (version != kSweepSpecFormatVersion)
    return InvalidArgument(StrFormat("%s: format_version = %d: expected %d",
                                     source.c_str(),
                                     version,
                                     kSweepSpecFormatVersion));
  if (!ValidName(s.name))
    return InvalidArgument(source + ": name = \"" + s.name +
                           "\": use 1-64 of A-Z a-z 0-9 . _ -");
  if (s.presets.empty())
    return InvalidArgument(source + ".presets: must not be empty");
  if (s.seeds.empty())
    return InvalidArgument(source + ".seeds: must not be empty");
  if (std::set<std::string>(s.presets.begin(), s.presets.end()).size() !=
      s.presets.size())
    return InvalidArgument(source + ".presets: a preset is listed twice");
  if (std::set<uint64_t>(s.seeds.begin(), s.seeds.end()).size() !=
      s.seeds.size())
    return InvalidArgument(source + ".seeds: a seed is listed twice");
  if (s.every < 0) return InvalidArgument(source + ".every: must be >= 0");
  if (s.frames < 0) return InvalidArgument(source + ".frames: must be >= 0");
  for (auto it = set.begin(); it != set.end(); ++it) {
    if (!IsScalar(it.value()) && !it.value().is_array())
      return InvalidArgument(source + ".set." + it.key() +
                             ": must be a number, boolean, string or array");
    s.set.emplace_back(it.key(), it.value());
  }
  for (auto it = grid.begin(); it != grid.end(); ++it) {
    GridParameter p;
    p.key = it.key();
    GIST_ASSIGN_OR_RETURN(p.values,
                          ScalarList(it.value(), source + ".grid." + it.key()));
    s.grid.push_back(std::move(p));
  }
  if (!random.empty()) {
    JsonReader rr(random, source + ".random");
    rr.Required("samples", s.samples);
    rr.Optional("seed", s.random_seed);
    const json& params = rr.Object("parameters");
    GIST_RETURN_IF_ERROR(rr.Finish());
    if (s.samples < 1 || s.samples > 10000)
      return InvalidArgument(
          StrFormat("%s.random.samples = %d: must be in [1, 10000]",
                    source.c_str(),
                    s.samples));
    if (params.empty())
      return InvalidArgument(source + ".random.parameters: must not be empty");
    for (auto it = params.begin(); it != params.end(); ++it) {
      GIST_ASSIGN_OR_RETURN(
          RandomParameter p,
          RandomParameterFromJson(
              it.key(), it.value(), source + ".random.parameters." + it.key()));
      s.random.push_back(std::move(p));
    }
  }
  std::set<std::string> keys;
  auto claim = [&](const std::string& key, const char* where) -> Status {
    if (key.empty() || key.find('=') != std::string::npos)
      return InvalidArgument(source + "." + where + ": \"" + key +
                             "\" is not a parameter key");
    if (!keys.insert(key).second)
      return InvalidArgument(source + "." + where + "." + key +
                             ": the key is also set or swept elsewhere");
    return Ok();
  };
  for (const auto& [key, value] : s.set)
    GIST_RETURN_IF_ERROR(claim(key, "set"));
  for (const auto& p : s.grid) GIST_RETURN_IF_ERROR(claim(p.key, "grid"));
  for (const auto& p : s.random)
    GIST_RETURN_IF_ERROR(claim(p.key, "random.parameters"));
  if (!s.series.empty()) {
    const bool swept =
        std::ranges::any_of(s.grid,
                            [&](const auto& p) { return p.key == s.series; }) ||
        std::ranges::any_of(s.random,
                            [&](const auto& p) { return p.key == s.series; });
    if (!swept)
      return InvalidArgument(source + ".series = \"" + s.series +
                             "\": not a swept parameter (grid or random)");
  }
  return s;
}

Result<SweepSpec> ReadSweepSpec(const std::string& path) {
  GIST_ASSIGN_OR_RETURN(json j, ReadJsonFile(path));
  return SweepSpecFromJson(j, path);
}

Result<SweepPlan> PlanSweep(const SweepSpec& spec,
                            const json& spec_json,
                            const std::string& source,
                            const std::string& gist_version) {
  SweepPlan plan;
  plan.spec = spec;
  plan.spec_json = spec_json;
  for (const auto& p : spec.grid) plan.parameters.push_back(p.key);
  for (const auto& p : spec.random) plan.parameters.push_back(p.key);

  // Points: the grid's cartesian product (last key fastest), each crossed
  // with the random samples.
  std::vector<std::vector<json>> points = {{}};
  for (const auto& p : spec.grid) {
    std::vector<std::vector<json>> next;
    for (const auto& point : points) {
      for (const json& v : p.values) {
        next.push_back(point);
        next.back().push_back(v);
      }
    }
    points = std::move(next);
  }
  if (spec.samples > 0) {
    std::mt19937_64 rng(spec.random_seed);
    std::vector<std::vector<json>> draws(spec.samples);
    for (auto& d : draws)
      for (const auto& p : spec.random) d.push_back(Draw(p, rng));
    std::vector<std::vector<json>> next;
    for (const auto& point : points) {
      for (const auto& d : draws) {
        next.push_back(point);
        next.back().insert(next.back().end(), d.begin(), d.end());
      }
    }
    points = std::move(next);
  }
  constexpr size_t kMaxJobs = 100000;
  if (spec.presets.size() * spec.seeds.size() * points.size() > kMaxJobs)
    return InvalidArgument(
        StrFormat("%s: %zu jobs: more than %zu",
                  source.c_str(),
                  spec.presets.size() * spec.seeds.size() * points.size(),
                  kMaxJobs));

  std::map<std::string, int> prepare_of_hash;
  for (const std::string& preset : spec.presets) {
    for (uint64_t seed : spec.seeds) {
      for (const auto& point : points) {
        SweepJob job;
        job.id = static_cast<int>(plan.jobs.size());
        job.preset = preset;
        job.seed = seed;
        job.values = point;
        bench::ConfigRequest request;
        request.preset = preset;
        request.every = spec.every;
        request.frames = spec.frames;
        job.bench_args = {"--preset", preset, "--seed", std::to_string(seed)};
        if (spec.every > 0) {
          job.bench_args.push_back("--every");
          job.bench_args.push_back(std::to_string(spec.every));
        }
        if (spec.frames > 0) {
          job.bench_args.push_back("--frames");
          job.bench_args.push_back(std::to_string(spec.frames));
        }
        auto add_set = [&](const std::string& key, const json& value) {
          const std::string assignment = key + "=" + value.dump();
          request.overrides.push_back(assignment);
          job.bench_args.push_back("--set");
          job.bench_args.push_back(assignment);
        };
        for (const auto& [key, value] : spec.set) add_set(key, value);
        for (size_t i = 0; i < point.size(); ++i)
          add_set(plan.parameters[i], point[i]);
        auto config = bench::ResolveBenchConfig(request);
        if (!config)
          return std::unexpected(config.error().WithContext(
              source + ": " + JobLabel(job, plan.parameters)));
        const std::string render_hash = bench::StageHash(
            bench::MakeStageKeys(config->doc, seed, gist_version).render);
        auto [it, inserted] = prepare_of_hash.emplace(
            render_hash, static_cast<int>(plan.prepare.size()));
        if (inserted) {
          PrepareJob prep;
          prep.id = it->second;
          prep.preset = preset;
          prep.seed = seed;
          prep.render_hash = render_hash;
          prep.bench_args = job.bench_args;
          prep.bench_args.push_back("--stop-after");
          prep.bench_args.push_back("render");
          plan.prepare.push_back(std::move(prep));
        }
        job.prepare = it->second;
        ++plan.prepare[job.prepare].jobs;
        plan.jobs.push_back(std::move(job));
      }
    }
  }
  return plan;
}

json PlanToJson(const SweepPlan& plan, const std::string& cache) {
  json jobs = json::array();
  for (const SweepJob& job : plan.jobs) {
    jobs.push_back({{"id", job.id},
                    {"folder", "jobs/" + JobFolderName(job.id)},
                    {"preset", job.preset},
                    {"seed", job.seed},
                    {"values", job.values},
                    {"prepare", job.prepare},
                    {"bench_args", job.bench_args}});
  }
  json prepare = json::array();
  for (const PrepareJob& p : plan.prepare) {
    prepare.push_back({{"id", p.id},
                       {"preset", p.preset},
                       {"seed", p.seed},
                       {"render_hash", p.render_hash},
                       {"jobs", p.jobs},
                       {"bench_args", p.bench_args}});
  }
  return {{"format_version", kSweepPlanFormatVersion},
          {"name", plan.spec.name},
          {"spec", plan.spec_json},
          {"cache", cache},
          {"parameters", plan.parameters},
          {"prepare", std::move(prepare)},
          {"jobs", std::move(jobs)}};
}

Result<StoredPlan> PlanFromJson(const json& j, const std::string& source) {
  StoredPlan out;
  SweepPlan& plan = out.plan;
  if (!j.is_object()) return InvalidArgument(source + ": must be an object");
  JsonReader r(j, source);
  int version = 0;
  std::string name;
  json jobs, prepare;
  r.Required("format_version", version);
  r.Required("name", name);
  r.Required("spec", plan.spec_json);
  r.Required("cache", out.cache);
  r.Required("parameters", plan.parameters);
  r.Required("prepare", prepare);
  r.Required("jobs", jobs);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (version != kSweepPlanFormatVersion)
    return InvalidArgument(StrFormat("%s: format_version = %d: expected %d",
                                     source.c_str(),
                                     version,
                                     kSweepPlanFormatVersion));
  GIST_ASSIGN_OR_RETURN(plan.spec,
                        SweepSpecFromJson(plan.spec_json, source + ".spec"));
  if (!jobs.is_array() || !prepare.is_array())
    return InvalidArgument(source + ": jobs and prepare must be arrays");
  for (size_t i = 0; i < prepare.size(); ++i) {
    const std::string path = StrFormat("%s.prepare[%zu]", source.c_str(), i);
    PrepareJob p;
    JsonReader pr(prepare[i], path);
    pr.Required("id", p.id);
    pr.Required("preset", p.preset);
    pr.Required("seed", p.seed);
    pr.Required("render_hash", p.render_hash);
    pr.Required("jobs", p.jobs);
    pr.Required("bench_args", p.bench_args);
    GIST_RETURN_IF_ERROR(pr.Finish());
    if (p.id != static_cast<int>(i))
      return InvalidArgument(path + ".id: must be " + std::to_string(i));
    plan.prepare.push_back(std::move(p));
  }
  for (size_t i = 0; i < jobs.size(); ++i) {
    const std::string path = StrFormat("%s.jobs[%zu]", source.c_str(), i);
    SweepJob job;
    std::string folder;
    JsonReader jr(jobs[i], path);
    jr.Required("id", job.id);
    jr.Required("folder", folder);
    jr.Required("preset", job.preset);
    jr.Required("seed", job.seed);
    jr.Required("values", job.values);
    jr.Required("prepare", job.prepare);
    jr.Required("bench_args", job.bench_args);
    GIST_RETURN_IF_ERROR(jr.Finish());
    if (job.id != static_cast<int>(i))
      return InvalidArgument(path + ".id: must be " + std::to_string(i));
    if (job.values.size() != plan.parameters.size())
      return InvalidArgument(path + ".values: one per parameter expected");
    if (job.prepare < 0 || job.prepare >= static_cast<int>(plan.prepare.size()))
      return InvalidArgument(path + ".prepare: no such prepare job");
    plan.jobs.push_back(std::move(job));
  }
  return out;
}

}  // namespace gist::harness::sweep
