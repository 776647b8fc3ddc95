// gist serve's request handling without a socket (harness::WebApp::Handle)
// on the template bundle. The input is a request as text:
//
//   METHOD\n PATH\n KEY=VALUE\n ... \n\n CONTENT-TYPE\n BODY
//
// (parameters already decoded, as the HTTP layer hands them over; a line
// without '=' is a key with an empty value). Missing parts are empty.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>

#include "fuzz_support.h"
#include "web_app.h"

namespace {

// The next line of `rest` (without its '\n'), consumed.
std::string_view NextLine(std::string_view& rest) {
  const size_t nl = rest.find('\n');
  const std::string_view line = rest.substr(0, nl);
  rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
  return line;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const gist::harness::WebApp* app = [] {
    auto created = gist::harness::WebApp::Create(gist::fuzz::TemplateMap(), {});
    if (!created) {
      std::fprintf(stderr, "%s\n", created.error().message.c_str());
      std::abort();
    }
    return created->release();
  }();
  std::string_view rest = gist::fuzz::AsText(data, size);
  gist::harness::WebRequest r;
  r.method = NextLine(rest);
  r.path = NextLine(rest);
  while (!rest.empty()) {
    const std::string_view line = NextLine(rest);
    if (line.empty()) break;
    const size_t eq = line.find('=');
    r.params.emplace_back(
        line.substr(0, eq),
        eq == std::string_view::npos ? "" : line.substr(eq + 1));
  }
  r.content_type = NextLine(rest);
  r.body = rest;
  const gist::harness::WebResponse response = app->Handle(r);
  if (response.status < 100 || response.status > 599) std::abort();
  return 0;
}
