#include "sweep/sweep_runners.h"

#include "gist/common/strings.h"

namespace gist::harness::sweep {

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

namespace {

std::string Header(const SweepPlan& plan, const RunnerOptions& o) {
  return StrFormat(
      "# Sweep %s: %zu jobs, %zu prepare jobs (written by gist sweep plan).\n"
      "gist=${GIST:-%s}\n"
      "dir=${SWEEP_DIR:-%s}\n",
      plan.spec.name.c_str(),
      plan.jobs.size(),
      plan.prepare.size(),
      ShellQuote(o.gist).c_str(),
      ShellQuote(o.sweep_dir).c_str());
}

std::string Sbatch(const SweepPlan& plan,
                   const RunnerOptions& o,
                   const char* what,  // "job" or "prepare"
                   size_t count) {
  // #SBATCH lines are read before the shell runs: no variables there.
  std::string s = "#!/usr/bin/env bash\n";
  s += StrFormat("#SBATCH --job-name=%s-%s\n",
                 plan.spec.name.c_str(),
                 std::string(what) == "job" ? "sweep" : "prepare");
  s += StrFormat("#SBATCH --array=0-%zu\n", count - 1);
  s += StrFormat(
      "#SBATCH --output=%s/logs/slurm-%s-%%a.log\n", o.sweep_dir.c_str(), what);
  for (const std::string& opt : o.sbatch_options)
    s.append("#SBATCH --").append(opt).append("\n");
  s += Header(plan, o);
  s += StrFormat(
      "# Task K runs %s K; rerun one alone: sbatch --array=K %s\n"
      "set -euo pipefail\n"
      "exec \"$gist\" sweep %s \"$dir\" \"$SLURM_ARRAY_TASK_ID\"\n",
      what,
      std::string(what) == "job" ? "sweep.sbatch" : "prepare.sbatch",
      what);
  return s;
}

}  // namespace

std::vector<RunnerScript> RunnerScripts(const SweepPlan& plan,
                                        const RunnerOptions& o) {
  std::vector<RunnerScript> out;
  const size_t n = plan.jobs.size(), p = plan.prepare.size();
  std::string par = "#!/usr/bin/env bash\n";
  par += Header(plan, o);
  par += StrFormat(
      "#\n"
      "#   bash run-parallel.sh        # JOBS=2 jobs at once, PREPARE_JOBS=1\n"
      "#   bash run-parallel.sh        # again after a failure: reruns only "
      "the failed\n"
      "#                               # and unfinished jobs "
      "(--resume-failed)\n"
      "# Logs: DIR/logs/job-K.log; joblogs: DIR/prepare.joblog, DIR/joblog.\n"
      "set -euo pipefail\n"
      "if ! command -v parallel >/dev/null 2>&1; then\n"
      "  echo \"run-parallel.sh: GNU parallel is not installed (Debian "
      "package parallel)\" >&2\n"
      "  exit 1\n"
      "fi\n"
      "mkdir -p \"$dir/logs\"\n"
      "qgist=$(printf %%q \"$gist\")\n"
      "qdir=$(printf %%q \"$dir\")\n"
      "# One capture per preset, seed and render parameters; render uses "
      "every core.\n"
      "seq 0 %zu | parallel --will-cite --joblog \"$dir/prepare.joblog\" "
      "--resume-failed \\\n"
      "  -j \"${PREPARE_JOBS:-1}\" \"$qgist sweep prepare $qdir {} > "
      "$qdir/logs/prepare-{}.log 2>&1\"\n"
      "seq 0 %zu | parallel --will-cite --joblog \"$dir/joblog\" "
      "--resume-failed \\\n"
      "  -j \"${JOBS:-2}\" \"$qgist sweep job $qdir {} > $qdir/logs/job-{}.log "
      "2>&1\"\n"
      "echo \"run-parallel.sh: %zu jobs done; merge: gist sweep merge $dir\" "
      ">&2\n",
      p - 1,
      n - 1,
      n);
  out.push_back({"run-parallel.sh", par});
  out.push_back({"prepare.sbatch", Sbatch(plan, o, "prepare", p)});
  out.push_back({"sweep.sbatch", Sbatch(plan, o, "job", n)});
  std::string submit = "#!/usr/bin/env bash\n";
  submit += Header(plan, o);
  submit +=
      "# Submits the prepare array, then the job array once every prepare "
      "task\n"
      "# succeeded. Extra arguments go to both sbatch calls (e.g. "
      "--partition=x).\n"
      "set -euo pipefail\n"
      "mkdir -p \"$dir/logs\"\n"
      "prepare=$(sbatch --parsable \"$@\" \"$dir/prepare.sbatch\")\n"
      "prepare=${prepare%%;*}\n"
      "sweep=$(sbatch --parsable --dependency=afterok:\"$prepare\" "
      "--kill-on-invalid-dep=yes \"$@\" "
      "\"$dir/sweep.sbatch\")\n"
      "echo \"submit-slurm.sh: prepare array $prepare, sweep array "
      "${sweep%%;*}\"\n";
  out.push_back({"submit-slurm.sh", submit});
  return out;
}

}  // namespace gist::harness::sweep
