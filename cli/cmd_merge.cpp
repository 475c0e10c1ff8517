// slf merge: join the shard files of one conversion into the .slf a one-pass run writes.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/command.h"
#include "converters/field_builder.h"

namespace slf::cli {
namespace {

std::function<int()> setup_merge(CLI::App& sub) {
  struct Args {
    std::vector<std::string> shards;
    std::string output;
  };
  auto a = std::make_shared<Args>();
  sub.description("Join the shard files written by 'slf convert --shard k/N' (all N of them, any order) into one "
                  ".slf, byte-identical to converting in one pass. Shards are checked (CRC-32C per record, same "
                  "conversion, every group present) before anything is written.");
  sub.add_option("SHARD", a->shards, "Shard files")->required();
  sub.add_option("-o,--output", a->output, "Output .slf")->required();
  return [a]() {
    auto r = merge_shards(a->shards, a->output);
    if (!r.ok()) return report_error("merge", r.status());
    std::printf("wrote %s: %llu vertices, %llu units from %zu shards; coverage %.2f %%\n", a->output.c_str(),
                (unsigned long long)r->vertex_count, (unsigned long long)r->unit_count, a->shards.size(),
                100.0 * r->coverage());
    for (size_t i = 0; i < r->part_names.size(); ++i)
      std::printf("  %s: %.2f %%\n", r->part_names[i].c_str(), r->rays ? 100.0 * r->part_covered[i] / r->rays : 0.0);
    return kExitOk;
  };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(merge, "merge", "Join shard files of one conversion into a .slf", slf::cli::setup_merge)
