#include "gist/common/progress.h"

namespace gist {
namespace {

class NullProgressImpl final : public Progress {
 public:
  void Begin(std::string_view, int64_t) override {}
  void Advance(int64_t) override {}
  void End() override {}
};

}  // namespace

Progress& NullProgress() {
  static NullProgressImpl instance;
  return instance;
}

}  // namespace gist
