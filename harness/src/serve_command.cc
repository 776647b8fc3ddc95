// gist serve: the search and routing web page and its JSON API on a map
// bundle (paper §4.2, §4.4), for a phone in the store.
//
//   gist serve MAP [--port 8080] [--host 127.0.0.1]
//
// Bound to the loopback address unless --host says otherwise. The map is
// loaded once and shared read-only by httplib's worker threads; see
// web_app.h for the endpoints and their error answers. Runs until
// interrupted (SIGINT/SIGTERM stop it cleanly, exit 0). Exit 1 when the map
// cannot be loaded or the address cannot be bound.
#include <cstdio>

#include "commands.h"
#include "gist/common/strings.h"
#include "web_app.h"
#include "web_server.h"

namespace gist::harness {
namespace {

struct ServeArgs {
  std::string map_dir;
  std::string host = "127.0.0.1";
  int port = 8080;
  int threads = 32;
  std::string ontology;
  WebApp::Options app;
};

int RunServe(const ServeArgs& args, CliContext& ctx) {
  auto fail = [&](const Error& e) { return ctx.Fail("serve", e); };
  if (args.port < 0 || args.port > 65535)
    return fail(Error{ErrorCode::kInvalidArgument,
                      StrFormat("--port %d: must be in [0, 65535] (0: any "
                                "free port)",
                                args.port)});
  if (args.threads < 1 || args.threads > 256)
    return fail(
        Error{ErrorCode::kInvalidArgument,
              StrFormat("--threads %d: must be in [1, 256]", args.threads)});
  auto app = WebApp::Create(args.map_dir, args.app, args.ontology);
  if (!app) return fail(app.error());

  ServerLimits limits;
  limits.max_body_bytes = args.app.max_body_bytes;
  limits.threads = args.threads;
  // The address on stdout, always (scripts read the port from it).
  const std::string host_text = args.host.find(':') != std::string::npos
                                    ? "[" + args.host + "]"
                                    : args.host;
  auto served =
      ServeUntilSignal(**app, limits, args.host, args.port, [&](int port) {
        std::printf("serving %s on http://%s:%d/\n",
                    args.map_dir.c_str(),
                    host_text.c_str(),
                    port);
        std::fflush(stdout);
      });
  if (!served) return fail(served.error());
  ctx.Info("stopped");
  return 0;
}

}  // namespace

void AddServeCommand(CLI::App& app, CliContext& ctx, int* exit_code) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "serve",
      "Web page and JSON API for search, routes and instructions on a map "
      "bundle (accessible; for a phone in the store)");
  cmd->add_option("map_dir", args->map_dir, "Folder written by `gist map`")
      ->required();
  cmd->add_option("--host",
                  args->host,
                  "Address to bind (default 127.0.0.1: this machine only)");
  cmd->add_option(
      "--port", args->port, "TCP port (default 8080; 0: any free port)");
  cmd->add_option(
      "--threads",
      args->threads,
      "Worker threads, one per open connection (1..256, default 32)");
  cmd->add_option(
      "--ontology", args->ontology, "Ontology file (default: the shipped one)");
  cmd->add_option("--max-param-bytes",
                  args->app.max_param_bytes,
                  "Longest query parameter accepted (16..65536, default 1024)");
  cmd->add_option("--max-body-bytes",
                  args->app.max_body_bytes,
                  "Largest request body (a posted frame; default 16 MiB)");
  cmd->add_option(
      "--top", args->app.max_results, "Search results per query (1..100)");
  cmd->add_option("--capture",
                  args->app.capture_dir,
                  "Capture whose frames /api/localize {\"frame\": N} names "
                  "(default: the map's own)");
  cmd->add_option("--detector",
                  args->app.detector,
                  "Localization detector: auto, simulated, none or onnx:FILE");
  cmd->add_option("--labeler",
                  args->app.labeler,
                  "Localization labeller: auto, simulated or none");
  cmd->callback([args, &ctx, exit_code] { *exit_code = RunServe(*args, ctx); });
}

}  // namespace gist::harness
