// Writes the validator's crafted corpus into a folder: one <code>_<what>.slf per case, plus
// valid.slf (the file every case was made from) and valid_proxy.slf (the same with a depth
// proxy, the base of the 9xxx cases).
#include <cstdio>
#include <filesystem>
#include <string>

#include "format/core/file_io.h"
#include "tests/validator/corpus.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_validator_corpus <output folder>\n");
    return 1;
  }
  const std::filesystem::path dir = argv[1];
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  auto cases = slf::corpus::make_corpus();
  auto base = slf::corpus::make_base_file();
  auto with_proxy = slf::corpus::make_base_file({.proxy = true});
  if (!cases.ok() || !base.ok() || !with_proxy.ok()) {
    std::fprintf(stderr, "make_validator_corpus: %s\n",
                 (!cases.ok() ? cases.status() : !base.ok() ? base.status() : with_proxy.status()).to_string().c_str());
    return 2;
  }
  slf::Status s = slf::write_file_atomic((dir / "valid.slf").string(), base->data(), base->size());
  if (s.ok()) s = slf::write_file_atomic((dir / "valid_proxy.slf").string(), with_proxy->data(), with_proxy->size());
  for (const auto& c : *cases) {
    if (!s.ok()) break;
    s = slf::write_file_atomic((dir / (c.name + ".slf")).string(), c.bytes.data(), c.bytes.size());
  }
  if (!s.ok()) {
    std::fprintf(stderr, "make_validator_corpus: %s\n", s.to_string().c_str());
    return 2;
  }
  std::printf("%zu files in %s\n", cases->size() + 2, dir.c_str());
  return 0;
}
