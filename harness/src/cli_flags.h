// Checks for the numeric and path flags of every `gist` command. Each is a
// CLI11 validator, so it sees the flag's text before CLI11 converts it: "-1"
// is never wrapped into an unsigned seed, "2.5" never truncated into a count,
// "nan" never accepted as a number, and a bad value is a one-line usage error
// (exit 2) naming the flag, never a silent default.
//
//   cmd->add_option("--every", args->every, "...")->check(IntegerIn(1, 10000));
//   cmd->add_option("--seed", args->seed, "...")->check(SeedValue());
//   cmd->add_option("--out", args->out, "...")->check(NonEmptyPath());
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>

namespace gist::harness {

// A decimal integer (an optional '-' and digits only) in [lo, hi].
CLI::Validator IntegerIn(int64_t lo, int64_t hi);
// A seed: decimal digits, 0 .. 2^64 − 1.
CLI::Validator SeedValue();
// Any text but the empty string (an empty --out would silently mean "here").
CLI::Validator NonEmptyPath();

}  // namespace gist::harness
