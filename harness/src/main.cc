// gist: the one command of the GIST harness. `gist --help` lists subcommands.
// Exit codes: 0 success, 1 failure (one line on stderr says why), 2 usage
// error, 3 a named negative answer (gist route: no route; the outcome is
// printed).
#include <cstdio>

#include "commands.h"

#ifndef GIST_VERSION
#define GIST_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  CLI::App app{
      "GIST: grounded intelligent semantic topology — store simulator, mapping "
      "pipeline "
      "and benchmark harness"};
  app.set_version_flag("--version", std::string("gist ") + GIST_VERSION);
  app.require_subcommand(1);
  gist::harness::CliContext ctx;
  app.add_flag("-q,--quiet", ctx.quiet, "No progress bar or info lines");
  app.add_flag("-v,--verbose", ctx.verbose, "Print the time each stage took");
  int exit_code = 0;
  gist::harness::AddGenerateCommand(app, ctx, &exit_code);
  gist::harness::AddRenderCommand(app, ctx, &exit_code);
  gist::harness::AddMapCommand(app, ctx, &exit_code);
  gist::harness::AddRouteCommand(app, ctx, &exit_code);
  gist::harness::AddJudgeCommand(app, ctx, &exit_code);
  gist::harness::AddSearchCommand(app, ctx, &exit_code);
  gist::harness::AddLocalizeCommand(app, ctx, &exit_code);
  gist::harness::AddServeCommand(app, ctx, &exit_code);
  gist::harness::AddBenchCommand(app, ctx, &exit_code);
  gist::harness::AddSweepCommand(app, ctx, &exit_code);
  gist::harness::AddTasksCommand(app, ctx, &exit_code);
  gist::harness::AddScoreCommand(app, ctx, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Usage errors: one line and exit code 2.
    std::fprintf(stderr, "gist: usage error: %s (see gist --help)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gist: error: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
