// The fuzz targets without libFuzzer: runs LLVMFuzzerTestOneInput once on
// every file of the folders (or files) given, in name order, so the corpora
// and every crash found so far replay as a unit test in any build (the CI's
// ASan + UBSan step among them). A folder that does not exist is skipped.
//
//   odometry_csv_fuzz_replay fuzz/corpus/odometry_csv fuzz/crashes/odometry_csv
//   odometry_csv_fuzz_replay --write-templates OUT  # scripts/fuzz-seeds.sh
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

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc == 3 && std::string(argv[1]) == "--write-templates") {
    gist::fuzz::WriteTemplates(argv[2]);
    return 0;
  }
  std::vector<fs::path> inputs;
  for (int a = 1; a < argc; ++a) {
    const fs::path p = argv[a];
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
  const auto start = std::chrono::steady_clock::now();
  for (const fs::path& p : inputs) {
    std::ifstream in(p, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "%s: cannot read\n", p.c_str());
      return 1;
    }
    const std::string bytes(std::istreambuf_iterator<char>(in), {});
    // A copy of its own, as libFuzzer gives, so reads past the end are caught.
    std::vector<uint8_t> data(bytes.begin(), bytes.end());
    LLVMFuzzerTestOneInput(data.data(), data.size());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf("%zu inputs replayed in %.2f s\n", inputs.size(), seconds);
  return 0;
}
