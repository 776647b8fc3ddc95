// gist route: a walking route on a map bundle, and route instructions.
//
//   gist route MAP --from X,Y --to X,Y            route between two map points
//   gist route MAP --to "Swad Blackeye Peas" [--from X,Y]
//                  [--method gist|naive|navcomposer] [--json]
//
// With a product name, the target is gist search's first target (the top
// hit, or its zone's fallback point) and the output is the instruction of
// the chosen method (paper §4.4, §5.1). The start is --from, else where the
// map says its walk began (FindRouteStart: the capture's first pose, as a
// scan starts at the door; never the ground truth). `--method navcomposer`
// renders first-person frames of the store along the route, so it needs the
// capture's ground truth (ground_truth/scene.json and catalogue.json); without
// it the error says so.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "gist/bundle/map_bundle.h"
#include "gist/capture/capture.h"
#include "gist/common/json_override.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/generators/simulated_navcomposer.h"
#include "gist/instructions/instructions.h"
#include "gist/instructions/navcomposer.h"
#include "gist/instructions/route_instructions.h"
#include "gist/models/llm_instructions.h"
#include "gist/routing/route.h"
#include "gist/scenes/catalogue.h"
#include "gist/scenes/scene.h"
#include "gist/semantic/ontology.h"
#include "gist/semantic/search_route.h"
#include "llm_flags.h"
#include "map_answers.h"

namespace gist::harness {
namespace {

namespace fs = std::filesystem;

struct RouteArgs {
  std::string map_dir;
  std::vector<double> from;
  std::string to;
  std::string method = "gist";
  bool json = false;
  std::string ontology;
  std::vector<std::string> overrides;
  std::string visual = "full";  // --method llm: the paper's visual inputs
  LlmArgs llm;
};

// "X,Y" → two numbers; nullopt for anything else (a product name). Two
// numbers that are not both finite ("nan,nan", "inf,2") are an error, not a
// product called "nan,nan".
Result<std::optional<Eigen::Vector2d>> ParsePoint(const std::string& s) {
  const size_t comma = s.find(',');
  if (comma == std::string::npos || s.find(',', comma + 1) != std::string::npos)
    return std::nullopt;
  const std::string a = s.substr(0, comma), b = s.substr(comma + 1);
  char* end = nullptr;
  const double x = std::strtod(a.c_str(), &end);
  if (a.empty() || *end != '\0') return std::nullopt;
  const double y = std::strtod(b.c_str(), &end);
  if (b.empty() || *end != '\0') return std::nullopt;
  if (!std::isfinite(x) || !std::isfinite(y)) {
    return InvalidArgument("--to " + s +
                           ": the coordinates must be finite numbers");
  }
  return Eigen::Vector2d(x, y);
}

int RunRoute(const RouteArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("route", e); };
  auto loaded = bundle::ReadMapBundle(args.map_dir);
  if (!loaded) return fail(loaded.error());
  nlohmann::json options = routing::ToJson(loaded->params.route);
  nlohmann::json instr_json =
      instructions::ToJson(instructions::InstructionOptions{});
  nlohmann::json landmark_json =
      instructions::ToJson(instructions::LandmarkOptions{});
  nlohmann::json nav_json =
      instructions::ToJson(instructions::NavComposerOptions{});
  for (const auto& o : args.overrides) {
    nlohmann::json* target = &options;
    std::string stripped = o;
    for (auto [prefix, j] : {std::pair{"route.", &options},
                             std::pair{"instructions.", &instr_json},
                             std::pair{"landmarks.", &landmark_json},
                             std::pair{"navcomposer.", &nav_json}}) {
      const std::string p = prefix;
      if (stripped.rfind(p, 0) == 0) {
        stripped = stripped.substr(p.size());
        target = j;
        break;
      }
    }
    if (auto s = ApplyOverride(*target, stripped); !s) return fail(s.error());
  }
  auto route_options = routing::RouteOptionsFromJson(options, "--set route");
  if (!route_options) return fail(route_options.error());

  auto parsed_to = ParsePoint(args.to);
  if (!parsed_to) return fail(parsed_to.error());
  if (parsed_to->has_value()) {
    const Eigen::Vector2d to_point = **parsed_to;
    // Between two map points: the route itself (the original form).
    if (args.from.size() != 2)
      return fail(Error{ErrorCode::kInvalidArgument,
                        "--to X,Y needs --from X,Y (the start in metres)"});
    auto route = routing::Route(loaded->graph,
                                loaded->grid,
                                {args.from[0], args.from[1]},
                                to_point,
                                *route_options);
    if (!route) return fail(route.error());
    if (args.json) {
      std::cout << routing::ToJson(*route).dump(1) << "\n";
    } else {
      std::cout << routing::FormatRoute(*route);
    }
    return route->ok() ? 0 : kExitNoRoute;
  }

  // A product: instructions.
  if (args.method != "gist" && args.method != "naive" &&
      args.method != "navcomposer" && args.method != "llm")
    return fail(Error{ErrorCode::kInvalidArgument,
                      "--method " + args.method +
                          ": must be gist, naive, navcomposer or llm"});
  auto visual = models::ParseVisualInput(args.visual);
  if (!visual) return fail(visual.error().WithContext("--visual"));
  auto instr = instructions::InstructionOptionsFromJson(instr_json,
                                                        "--set instructions");
  if (!instr) return fail(instr.error());
  auto lm =
      instructions::LandmarkOptionsFromJson(landmark_json, "--set landmarks");
  if (!lm) return fail(lm.error());
  auto nav =
      instructions::NavComposerOptionsFromJson(nav_json, "--set navcomposer");
  if (!nav) return fail(nav.error());
  const fs::path onto_path = args.ontology.empty()
                                 ? semantic::Ontology::DefaultPath()
                                 : fs::path(args.ontology);
  auto ontology = semantic::Ontology::Load(onto_path);
  if (!ontology) return fail(ontology.error());
  if (!loaded->has_products)
    ctx.Info(
        "the map has no products (geometry only): the target can only be a "
        "zone estimate, and there are no landmarks");

  RouteStart start;
  if (args.from.size() == 2) {
    start.p_m = {args.from[0], args.from[1]};
    start.source = "--from";
  } else {
    auto found = FindRouteStart(args.map_dir, *loaded);
    if (!found) return fail(found.error());
    start = std::move(*found);
  }

  const instructions::MapView view =
      MakeMapView(*loaded, *ontology, *route_options);
  auto product = PrepareProductRoute(view, args.to, start, *lm);
  if (!product) {
    if (product.error().code == ErrorCode::kNotFound) {
      std::cout << "no target: " << product.error().message << "\n";
      return kExitNoRoute;
    }
    return fail(product.error());
  }
  const instructions::RouteTarget* target = &product->target;
  const instructions::PreparedRoute* prep = &product->prep;
  if (!prep->route.ok()) {
    std::cout << routing::FormatRoute(prep->route);
    return kExitNoRoute;
  }
  std::string text;
  if (args.method == "gist") {
    auto t = instructions::TemplateLanguageModel(*instr).Write(prep->prompt);
    if (!t) return fail(t.error());
    text = *t;
  } else if (args.method == "naive") {
    text = instructions::NaiveInstruction(prep->naive, *instr);
  } else if (args.method == "llm") {
    std::string map_dir = args.map_dir;
    while (map_dir.size() > 1 && map_dir.ends_with("/")) map_dir.pop_back();
    auto client =
        MakeChatClient(args.llm, map_dir + ".llm-cache", "--method llm");
    if (!client) return fail(client.error());
    models::LlmLanguageModel writer(
        client->get(), &loaded->grid, &loaded->graph, *visual);
    auto t = writer.Write(prep->prompt);
    if (!t) return fail(t.error());
    text = *t;
    if (writer.cardinal_replies() > 0)
      ctx.Info("warning: the model's instructions use a cardinal direction");
  } else {
    auto simulated = ReadCaptureScene(args.map_dir);
    if (!simulated) return fail(simulated.error());
    const std::optional<fs::path>& capture_dir = simulated->capture_dir;
    const std::optional<fs::path>& scene_json = simulated->scene_json;
    const std::optional<scenes::Scene>& scene = simulated->scene;
    if (!scene)
      return fail(Error{
          ErrorCode::kFailedPrecondition,
          "--method navcomposer renders the store along the route and needs "
          "the capture's ground truth (ground_truth/scene.json beside the "
          "capture the map was built from" +
              (capture_dir ? ": " + capture_dir->string() + " has none"
                           : std::string(": map.json's capture path is not "
                                         "found")) +
              "); it is for simulated captures only"});
    auto catalogue = scenes::ReadCatalogue(scene_json->parent_path() /
                                           scene->catalogue_file);
    if (!catalogue) return fail(catalogue.error());
    auto vlm = generators::SimulatedFrameDescriber::Create(
        *scene, *catalogue, generators::SimulatedDescriberOptions{});
    if (!vlm) return fail(vlm.error());
    const auto frames = instructions::ActionFrames(
        prep->route, *nav, prep->prompt.start_heading_deg);
    auto seen = (*vlm)->Describe(frames, target->name);
    if (!seen) return fail(seen.error());
    text = instructions::ComposeNavComposer(frames, *seen, target->name, *nav);
  }

  if (args.json) {
    std::cout << ToJson(*product, start, args.method, text).dump(1) << "\n";
    return 0;
  }
  std::cout << StrFormat("target: %s at (%.2f, %.2f) — %s\n",
                         target->name.c_str(),
                         target->position_m.x(),
                         target->position_m.y(),
                         target->reason.c_str());
  std::cout << StrFormat("start: (%.2f, %.2f), %s\n",
                         start.p_m.x(),
                         start.p_m.y(),
                         start.source.c_str());
  std::cout << StrFormat("route: %.1f m, %d turns, %zu landmarks\n",
                         prep->route.length_m,
                         prep->route.turn_count,
                         prep->landmarks.size());
  std::cout << args.method << ": " << text << "\n";
  return 0;
}

}  // namespace

void AddRouteCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<RouteArgs>();
  CLI::App* cmd = app.add_subcommand(
      "route",
      "Walking route on a map bundle, between two points (map frame metres) "
      "or from the map's start to a product with route instructions. Exit code "
      "3 when there is no route (outside the map, no path, no target)");
  cmd->add_option("map_dir", args->map_dir, "Folder written by `gist map`")
      ->required();
  cmd->add_option(
         "--from",
         args->from,
         "Start X,Y in metres (default with a product: where the map's walk "
         "began, map.json start)")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--to",
                  args->to,
                  "Goal: X,Y in metres, or a product name (\"Swad Blackeye "
                  "Peas\") found with gist search")
      ->required();
  cmd->add_option("--method",
                  args->method,
                  "Instructions for a product: gist (default), naive, "
                  "navcomposer (simulated captures only) or llm (the "
                  "--llm-endpoint model, given the annotated map image)");
  cmd->add_option("--visual",
                  args->visual,
                  "--method llm inputs: full (default), topology_only, "
                  "map_only, text_only or naive_map (the paper's visual "
                  "ablation)");
  AddLlmFlags(cmd, &args->llm);
  cmd->add_option(
      "--ontology", args->ontology, "Ontology file (default: the shipped one)");
  cmd->add_flag("--json", args->json, "Print the route as JSON");
  cmd->add_option(
      "--set",
      args->overrides,
      "Override an option, e.g. --set route.use_virtual_nodes=false, "
      "instructions.landmarks=false, landmarks.radius_m=3 "
      "(repeatable)");
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunRoute(*args, ctx); });
}

}  // namespace gist::harness
