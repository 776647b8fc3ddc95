// gist search: intent-aware product search on a map bundle (paper §4.2), with
// a walking route to the target, or a multi-stop route for a dish.
//
// Exit codes: 0 answered (a product or a zone estimate for the query, or for
// some ingredient of a dish); 3 nothing found (neither the product nor its
// zone is on the map: the answer is printed); 1 bad input (missing map,
// unreadable ontology, an empty query or one without letters, bad --top),
// with a one-line error.
//
// The route starts at --from, or by default where the map's walk began
// (map.json "start", the capture's first pose), or for a bundle without one
// at the lowest-id node of the graph's largest connected component (small
// islands of a scan cannot be routed from).
#include <cstdio>
#include <fstream>
#include <iostream>

#include "cli_flags.h"
#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/models/llm_search.h"
#include "gist/routing/multi_stop.h"
#include "gist/routing/route.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/search.h"
#include "gist/semantic/search_route.h"
#include "gist/semantic/zones.h"
#include "llm_flags.h"
#include "map_answers.h"

namespace gist::harness {
namespace {

struct SearchArgs {
  std::string map_dir;
  std::string query;
  std::vector<double> from;
  bool json = false;
  std::string ontology;
  int top = 10;
  std::string search = "ontology";  // or "llm"
  LlmArgs llm;
};

std::string Xy(const Eigen::Vector2d& p) {
  return StrFormat("(%.2f, %.2f)", p.x(), p.y());
}

int RunSearch(const SearchArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("search", e); };
  auto loaded = bundle::ReadMapBundle(args.map_dir);
  if (!loaded) return fail(loaded.error());
  const std::filesystem::path onto_path =
      args.ontology.empty() ? semantic::Ontology::DefaultPath()
                            : std::filesystem::path(args.ontology);
  auto ontology = semantic::Ontology::Load(onto_path);
  if (!ontology) return fail(ontology.error());
  semantic::SearchOptions options;
  options.max_results = args.top;
  if (auto s = options.Validate(); !s) return fail(s.error());

  // ReadMapBundle reads map.json's "zones" (and zones_index.png) when the
  // bundle has them; without, fallbacks use the mapped products.
  const semantic::ZoneMap* zones = loaded->has_zones ? &loaded->zones : nullptr;
  semantic::ProductSearch search(*ontology, loaded->products, zones);
  std::optional<Eigen::Vector2d> from;
  if (args.from.size() == 2) {
    from = Eigen::Vector2d(args.from[0], args.from[1]);
  } else if (loaded->start) {
    from = loaded->start->position_m;
  }
  Result<SearchReply> reply = InvalidArgument("--search: unset");
  if (args.search == "ontology") {
    reply = SearchAndRoute(*loaded, search, args.query, from, options);
  } else if (args.search == "llm") {
    std::string map_dir = args.map_dir;
    while (map_dir.size() > 1 && map_dir.ends_with("/")) map_dir.pop_back();
    auto client =
        MakeChatClient(args.llm, map_dir + ".llm-cache", "--search llm");
    if (!client) return fail(client.error());
    auto answer =
        models::LlmSearch(client->get(), search).Search(args.query, args.top);
    if (!answer) return fail(answer.error());
    reply = RouteSearchAnswer(*loaded, *std::move(answer), from);
  } else {
    return fail(Error{ErrorCode::kInvalidArgument,
                      "--search " + args.search + ": must be ontology or llm"});
  }
  if (!reply) return fail(reply.error());
  if (reply->answer.status == semantic::SearchStatus::kInvalidQuery)
    return fail(
        Error{ErrorCode::kInvalidArgument, "query: " + reply->answer.message});
  if (!loaded->has_products)
    ctx.Info(
        "the map has no products (geometry only): answers are zone estimates "
        "at best");
  if (!zones)
    ctx.Info(
        "the map has no zones section: zone fallbacks use the mapped products");

  const int code = reply->answer.status == semantic::SearchStatus::kNotFound
                       ? kExitNoRoute
                       : 0;
  if (args.json) {
    std::cout << ToJson(*reply).dump(1) << "\n";
    return code;
  }
  const Eigen::Vector2d& from_m = reply->from_m;
  const bool has_from = reply->has_from;
  const std::optional<routing::MultiStopResult>& plan = reply->plan;
  const std::vector<int>& point_target = reply->point_target;

  const semantic::SearchAnswer& a = reply->answer;
  std::string intent(semantic::SearchIntentName(a.intent));
  if (!a.dish.empty()) intent += " " + a.dish;
  if (!a.attributes.empty()) {
    intent += ":";
    for (const auto& at : a.attributes) intent += " " + at;
  }
  std::cout << "query: \"" << a.query << "\" (" << intent;
  if (!a.zone_name.empty()) std::cout << "; zone " << a.zone_name;
  std::cout << ")\n";
  for (const auto& n : a.notes) std::cout << "note: " << n << "\n";
  std::cout << StrFormat(
      "status: %s — %s\n",
      std::string(semantic::SearchStatusName(a.status)).c_str(),
      a.message.c_str());
  if (!a.hits.empty()) std::cout << "results:\n";
  for (size_t i = 0; i < a.hits.size(); ++i) {
    const semantic::SearchHit& h = a.hits[i];
    std::cout << StrFormat(
        "  %2zu. %-11s %-34s at %s  %.2f  %s%s\n",
        i + 1,
        std::string(semantic::HitClassName(h.hit_class)).c_str(),
        h.name.c_str(),
        Xy(h.position_m).c_str(),
        h.score,
        h.reason.c_str(),
        h.ingredient.empty() ? "" : (" [for " + h.ingredient + "]").c_str());
  }
  std::cout << "targets:\n";
  for (const semantic::SearchTarget& t : a.targets) {
    std::string what =
        t.kind == semantic::TargetKind::kProduct ? a.hits[t.hit].name
        : t.kind == semantic::TargetKind::kZone  ? "zone " + t.zone_name
                                                 : "none";
    std::cout << StrFormat("  - %s → %s%s: %s\n",
                           t.label.c_str(),
                           what.c_str(),
                           t.kind == semantic::TargetKind::kNone
                               ? ""
                               : (" at " + Xy(t.position_m)).c_str(),
                           t.reason.c_str());
  }
  if (!has_from) {
    std::cout << "route: none (the map has no graph)\n";
  } else if (!plan) {
    std::cout << "route: none (nothing to walk to)\n";
  } else if (plan->legs.size() == 1 && plan->unreachable.empty()) {
    std::cout << "route from " << Xy(from_m) << ":\n"
              << routing::FormatRoute(plan->legs[0]);
  } else {
    std::cout << "route from " << Xy(from_m) << ": " << plan->message << "\n";
    for (size_t k = 0; k < plan->order.size(); ++k) {
      const semantic::SearchTarget& t = a.targets[point_target[plan->order[k]]];
      std::cout << StrFormat("  %zu. %-22s %6.1f m, %d turns\n",
                             k + 1,
                             t.label.c_str(),
                             plan->legs[k].length_m,
                             plan->legs[k].turn_count);
    }
    for (int u : plan->unreachable)
      std::cout << "  unreachable: " << a.targets[point_target[u]].label
                << "\n";
  }
  return code;
}

}  // namespace

void AddSearchCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<SearchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "search",
      "Intent-aware product search on a map bundle: ranked results, targets "
      "and a walking route (multi-stop for dishes). Exit code 3 when nothing "
      "is found, not even the product's zone");
  cmd->add_option("map_dir", args->map_dir, "Folder written by `gist map`")
      ->required();
  cmd->add_option(
         "query", args->query, "What to look for, e.g. \"vegan protein\"")
      ->required();
  cmd->add_option("--from",
                  args->from,
                  "Start X,Y in metres (default: where the map's walk began, "
                  "map.json start)")
      ->delimiter(',')
      ->expected(2);
  cmd->add_flag("--json", args->json, "Print the answer and route as JSON");
  cmd->add_option(
      "--ontology", args->ontology, "Ontology file (default: the shipped one)");
  cmd->add_option("--top", args->top, "Results to list (1..1000, default 10)")
      ->check(IntegerIn(1, 1000));
  cmd->add_option("--search",
                  args->search,
                  "Matcher: ontology (default, offline) or llm (the "
                  "--llm-endpoint model picks from the map's products)");
  AddLlmFlags(cmd, &args->llm);
  cmd->callback(
      [args, &ctx, exit_code] { *exit_code = RunSearch(*args, ctx); });
}

}  // namespace gist::harness
