// gist serve: the search and routing web page and its JSON API on a map
// bundle (paper §4.2, §4.4), for a phone in the store.
//
//   gist serve MAP [--port 8080] [--host 127.0.0.1] [--header-timeout-s 10]
//
// Bound to the loopback address unless --host says otherwise. The map is
// loaded once and shared read-only by the server's worker threads; see
// web_app.h for the endpoints and their error answers, web_server.h for the
// limits on slow or many connections (ServerLimits, one flag each). Runs until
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
  ServerLimits limits;  // but max_body_bytes, which is app.max_body_bytes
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
  if (args.limits.threads < 1 || args.limits.threads > 256)
    return fail(Error{
        ErrorCode::kInvalidArgument,
        StrFormat("--threads %d: must be in [1, 256]", args.limits.threads)});
  ServerLimits limits = args.limits;
  limits.max_body_bytes = args.app.max_body_bytes;
  // Before the map is loaded: a bad flag fails at once.
  if (auto valid = limits.Validate(); !valid) return fail(valid.error());
  auto app = WebApp::Create(args.map_dir, args.app, args.ontology);
  if (!app) return fail(app.error());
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
  cmd->add_option("--threads",
                  args->limits.threads,
                  "Worker threads: requests answered at once (1..256, default "
                  "32); open connections cost none");
  cmd->add_option("--header-timeout-s",
                  args->limits.header_timeout_s,
                  "Seconds a request's head may take from its first byte, "
                  "however it trickles; then 408 (default 10)");
  cmd->add_option("--body-timeout-s",
                  args->limits.body_timeout_s,
                  "Seconds a request body may take after its head; then 408 "
                  "(default 60)");
  cmd->add_option("--idle-timeout-s",
                  args->limits.idle_timeout_s,
                  "Seconds a keep-alive connection may wait for its next "
                  "request (default 5)");
  cmd->add_option("--write-timeout-s",
                  args->limits.write_timeout_s,
                  "Seconds to send one answer before the connection is cut "
                  "(default 30)");
  cmd->add_option("--max-connections",
                  args->limits.max_connections,
                  "Open connections in all; more get 503 (1..65536, default "
                  "1024)");
  cmd->add_option("--max-connections-per-address",
                  args->limits.max_connections_per_address,
                  "Open connections from one client address; more get 429 "
                  "(1..65536, default 32)");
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
