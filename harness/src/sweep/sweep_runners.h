// The runner scripts `gist sweep plan` writes beside jobs.json: existing
// engines run the jobs, nothing of ours schedules.
//
//   run-parallel.sh  GNU parallel on this machine: the prepare jobs (one
//                    capture per preset, seed and render parameters), then
//                    the jobs; --joblog DIR/joblog, so a rerun after a
//                    failure runs only the failed and unfinished jobs
//                    (--resume-failed).
//   prepare.sbatch   Slurm job array, one task per prepare job.
//   sweep.sbatch     Slurm job array, one task per job (task K = job K); a
//                    failed task reruns alone: sbatch --array=K sweep.sbatch.
//   submit-slurm.sh  sbatch prepare.sbatch, then sweep.sbatch with
//                    --dependency=afterok on it.
//
// Every task runs `gist sweep job DIR K` (or `gist sweep prepare DIR K`).
// The scripts hold absolute paths of the gist binary and the sweep folder,
// overridable with the GIST and SWEEP_DIR environment variables.
#pragma once

#include <string>
#include <vector>

#include "sweep/sweep_plan.h"

namespace gist::harness::sweep {

struct RunnerOptions {
  std::string gist;       // absolute path of the gist binary
  std::string sweep_dir;  // absolute path of the sweep folder
  // Extra "#SBATCH --<option>" lines, e.g. "cpus-per-task=2",
  // "partition=batch", "time=01:00:00".
  std::vector<std::string> sbatch_options;
};

struct RunnerScript {
  std::string file;  // "run-parallel.sh"
  std::string text;
};

std::vector<RunnerScript> RunnerScripts(const SweepPlan& plan,
                                        const RunnerOptions& options);

// `s` quoted for a POSIX shell ('...' with ' as '\'').
std::string ShellQuote(const std::string& s);

}  // namespace gist::harness::sweep
