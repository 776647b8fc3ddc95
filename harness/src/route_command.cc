// gist route: a walking route on a map bundle between two map points.
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/common/json_override.h"
#include "gist/common/strings.h"
#include "gist/routing/route.h"

namespace gist::harness {
namespace {

struct RouteArgs {
  std::string map_dir;
  std::vector<double> from;
  std::vector<double> to;
  bool json = false;
  std::vector<std::string> overrides;
};

int RunRoute(const RouteArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("route", e); };
  auto loaded = bundle::ReadMapBundle(args.map_dir);
  if (!loaded) return fail(loaded.error());
  nlohmann::json options = routing::ToJson(loaded->params.route);
  for (const auto& o : args.overrides) {
    std::string stripped = o;
    if (stripped.rfind("route.", 0) == 0) stripped = stripped.substr(6);
    if (auto s = ApplyOverride(options, stripped); !s) return fail(s.error());
  }
  auto route_options = routing::RouteOptionsFromJson(options, "--set route");
  if (!route_options) return fail(route_options.error());
  auto route = routing::Route(loaded->graph,
                              loaded->grid,
                              {args.from[0], args.from[1]},
                              {args.to[0], args.to[1]},
                              *route_options);
  if (!route) return fail(route.error());
  if (args.json) {
    std::cout << routing::ToJson(*route).dump(1) << "\n";
  } else {
    std::cout << routing::FormatRoute(*route);
  }
  return route->ok() ? 0 : kExitNoRoute;
}

}  // namespace

void AddRouteCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<RouteArgs>();
  CLI::App* cmd = app.add_subcommand(
      "route",
      "Walking route between two points of a map bundle (map frame metres). "
      "Exit code 3 when there is no route (outside the map, no path, ...)");
  cmd->add_option("map_dir", args->map_dir, "Folder written by `gist map`")
      ->required();
  cmd->add_option("--from", args->from, "Start X,Y in metres")
      ->required()
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--to", args->to, "Goal X,Y in metres (e.g. a product)")
      ->required()
      ->delimiter(',')
      ->expected(2);
  cmd->add_flag("--json", args->json, "Print the route as JSON");
  cmd->add_option("--set",
                  args->overrides,
                  "Override a route option, e.g. --set "
                  "route.use_virtual_nodes=false (repeatable)");
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunRoute(*args, ctx); });
}

}  // namespace gist::harness
