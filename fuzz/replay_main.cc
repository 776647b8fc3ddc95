// The fuzz targets without libFuzzer: runs one target's
// LLVMFuzzerTestOneInput once on every file of the folders (or files) given,
// in name order, so the corpora and every crash found so far replay as unit
// tests in any build (the CI's ASan + UBSan step among them). A folder that
// does not exist is skipped; files whose names start with '.' too.
//
//   gist_fuzz_replay posemap fuzz/corpus/posemap fuzz/crashes/posemap
//   gist_fuzz_replay --all fuzz       # every target: corpus/ and crashes/
//   gist_fuzz_replay --write-templates OUT   # for scripts/fuzz-seeds.sh
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

#include "fuzz_support.h"
#include "replay_targets.h"

namespace {

namespace fs = std::filesystem;

// Every regular file of the folders or files given, in name order.
std::vector<fs::path> Inputs(const std::vector<fs::path>& paths) {
  std::vector<fs::path> inputs;
  for (const fs::path& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      for (const auto& e : fs::directory_iterator(p)) {
        if (e.is_regular_file() && e.path().filename().string()[0] != '.')
          inputs.push_back(e.path());
      }
    } else if (fs::is_regular_file(p, ec)) {
      inputs.push_back(p);
    }
  }
  std::sort(inputs.begin(), inputs.end());
  return inputs;
}

bool Replay(const gist::fuzz::ReplayTarget& target,
            const std::vector<fs::path>& paths) {
  const std::vector<fs::path> inputs = Inputs(paths);
  const auto start = std::chrono::steady_clock::now();
  for (const fs::path& p : inputs) {
    std::ifstream in(p, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "%s: cannot read\n", p.c_str());
      return false;
    }
    const std::string bytes(std::istreambuf_iterator<char>(in), {});
    // A copy of its own, as libFuzzer gives, so reads past the end are caught.
    std::vector<uint8_t> data(bytes.begin(), bytes.end());
    std::fflush(stdout);
    target.test_one_input(data.data(), data.size());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf("%-18.*s %4zu inputs replayed in %.2f s\n",
              static_cast<int>(target.name.size()),
              target.name.data(),
              inputs.size(),
              seconds);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const auto& targets = gist::fuzz::ReplayTargets();
  if (argc == 3 && std::string(argv[1]) == "--write-templates") {
    gist::fuzz::WriteTemplates(argv[2]);
    return 0;
  }
  if (argc == 3 && std::string(argv[1]) == "--all") {
    const fs::path root = argv[2];
    for (const auto& t : targets) {
      const std::string name(t.name);
      if (!Replay(t, {root / "corpus" / name, root / "crashes" / name}))
        return 1;
    }
    return 0;
  }
  for (const auto& t : targets) {
    if (argc >= 2 && t.name == argv[1])
      return Replay(t, std::vector<fs::path>(argv + 2, argv + argc)) ? 0 : 1;
  }
  std::fprintf(stderr,
               "usage: %s TARGET [FOLDER|FILE]... | --all FUZZ_DIR | "
               "--write-templates OUT\ntargets:",
               argv[0]);
  for (const auto& t : targets)
    std::fprintf(
        stderr, " %.*s", static_cast<int>(t.name.size()), t.name.data());
  std::fprintf(stderr, "\n");
  return 2;
}
