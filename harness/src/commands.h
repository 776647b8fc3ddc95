// Registration of the `gist` subcommands (one file per command).
#pragma once

#include <CLI/CLI.hpp>

#include "gist/harness/cli_context.h"

namespace gist::harness {

// Each adds its subcommand to `app`; the callback stores its exit code in
// *exit_code.
void AddGenerateCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddRenderCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddMapCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddRouteCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddJudgeCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddBenchCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddSearchCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddLocalizeCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddServeCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddSweepCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddTasksCommand(CLI::App& app, CliContext& ctx, int* exit_code);
void AddScoreCommand(CLI::App& app, CliContext& ctx, int* exit_code);

// Exit code of a command whose answer is a named "no" (gist route: no route;
// gist localize: the frame showed no labels).
inline constexpr int kExitNoRoute = 3;

}  // namespace gist::harness
