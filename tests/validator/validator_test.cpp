// The validator against its crafted corpus (one ctest per issue code, each file reporting
// exactly the codes it was made for), the writer's own files, and every single-byte flip.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>
#include <sstream>
#include <type_traits>

#include "format/core/bytes.h"
#include "format/core/file_io.h"
#include "tests/validator/corpus.h"
#include "validator/issue_codes.h"
#include "validator/validator.h"
#include "validator/validator_internal.h"

namespace slf {
namespace {

using corpus::Bytes;
using validator::Report;

const std::vector<corpus::Case>& cases() {
  static const std::vector<corpus::Case> all = [] {
    auto made = corpus::make_corpus();
    if (!made.ok()) {
      ADD_FAILURE() << made.status().to_string();
      return std::vector<corpus::Case>{};
    }
    return std::move(made).value();
  }();
  return all;
}

const Bytes& base() {
  static const Bytes b = [] {
    auto made = corpus::make_base_file();
    return made.ok() ? std::move(made).value() : Bytes{};
  }();
  return b;
}

std::set<int> codes_of(const Report& r) {
  std::set<int> s;
  for (const auto& i : r.issues) s.insert(i.code);
  return s;
}

std::string describe(const Report& r) {
  std::ostringstream out;
  validator::write_text(out, r);
  return out.str();
}

TEST(ValidatorBase, WriterFilesAreValidWithoutAnyIssue) {
  const std::vector<corpus::BaseOptions> variants = {
      {}, {.vq = false}, {.draco_mesh = true}, {.zstd_units = true}, {.vq = false, .draco_mesh = true, .zstd_units = true},
      {.proxy = true}, {.draco_mesh = true, .proxy = true}, {.vq = false, .zstd_units = true, .proxy = true, .zstd_proxy = true},
      {.draco_mesh = true, .proxy = true, .zstd_proxy = true}, {.omit_mesh = true},
      {.vq = false, .zstd_units = true, .proxy = true, .omit_mesh = true}};
  for (const auto& options : variants) {
    auto file = corpus::make_base_file(options);
    ASSERT_TRUE(file.ok()) << file.status().to_string();
    const Report r = validator::validate_bytes(*file);
    EXPECT_TRUE(r.issues.empty()) << describe(r);
    EXPECT_TRUE(r.valid());
  }
}

TEST(ValidatorBase, BaseFileIsSmallAndRebuildsIdentically) {
  ASSERT_FALSE(base().empty());
  EXPECT_LT(base().size(), 8192u);
  EXPECT_EQ(corpus::build(corpus::split(base())), base());
}

TEST(ValidatorCorpus, EveryCodeHasACraftedFile) {
  std::set<int> made;
  for (const auto& c : cases()) made.insert(c.code);
  for (const auto& kind : validator::issue_catalogue()) EXPECT_TRUE(made.count(kind.code)) << kind.code << " " << kind.name;
  EXPECT_GE(cases().size(), validator::issue_catalogue().size());
}

TEST(ValidatorCorpus, CodesAreUniqueAndGroupedByArea) {
  std::set<int> seen;
  for (const auto& kind : validator::issue_catalogue()) {
    EXPECT_TRUE(seen.insert(kind.code).second) << kind.code;
    EXPECT_GE(kind.code, 1000);
    EXPECT_LT(kind.code, 10000);
  }
}

class ValidatorCode : public testing::TestWithParam<validator::IssueKind> {};

TEST_P(ValidatorCode, CraftedFilesReportExactlyTheirCodes) {
  const int code = GetParam().code;
  int checked = 0;
  for (const auto& c : cases()) {
    if (c.code != code) continue;
    ++checked;
    const Report r = validator::validate_bytes(c.bytes, c.limits, c.name);
    EXPECT_EQ(codes_of(r), c.expect) << c.name << ":\n" << describe(r);
    const bool only_warnings = std::all_of(c.expect.begin(), c.expect.end(), [](int k) {
      return validator::find_issue_kind(k)->severity == validator::Severity::kWarning;
    });
    EXPECT_EQ(r.valid(), only_warnings) << c.name;
    for (const auto& issue : r.issues) {
      EXPECT_LE(issue.offset, c.bytes.size()) << c.name;
      EXPECT_FALSE(issue.message.empty());
    }
  }
  EXPECT_GE(checked, 1) << "no crafted file for code " << code;
}

INSTANTIATE_TEST_SUITE_P(Corpus, ValidatorCode, testing::ValuesIn(validator::issue_catalogue().begin(),
                                                                  validator::issue_catalogue().end()),
                         [](const testing::TestParamInfo<validator::IssueKind>& info) {
                           return std::to_string(info.param.code) + "_" + info.param.name;
                         });

// Every byte of the file matters: any single flipped byte must make it invalid.
TEST(ValidatorByteFlip, EveryFlippedByteIsRejected) {
  const Bytes& b = base();
  ASSERT_FALSE(b.empty());
  Bytes flipped = b;
  for (size_t i = 0; i < b.size(); ++i) {
    for (uint8_t mask : {uint8_t(0x01), uint8_t(0x80)}) {
      flipped[i] = uint8_t(b[i] ^ mask);
      const Report r = validator::validate_bytes(flipped);
      EXPECT_FALSE(r.valid()) << "flipping bit mask " << int(mask) << " of byte " << i << " was not detected";
    }
    flipped[i] = b[i];
  }
}

// Deeper than the checksums: flip each content byte, re-lay the file out with correct CRCs,
// and let the content checks see it (they must not crash or overrun, whatever they say).
TEST(ValidatorByteFlip, ContentFlipsWithFreshChecksumsAreHandled) {
  const corpus::RawFile original = corpus::split(base());
  size_t rejected = 0, total = 0;
  for (size_t ci = 0; ci < original.chunks.size(); ++ci) {
    for (size_t i = 0; i < original.chunks[ci].stored.size(); ++i) {
      corpus::RawFile f = original;
      f.chunks[ci].stored[i] ^= 0x5A;
      const Report r = validator::validate_bytes(corpus::build(f));
      rejected += !r.valid();
      ++total;
    }
  }
  // Coefficient and colour bytes may legitimately take any value; structure bytes may not.
  EXPECT_GT(rejected, total / 4) << rejected << " of " << total;
}

TEST(ValidatorReport, JsonAndTextNameCodeSeverityOffset) {
  Bytes b = base();
  b[1] = 's';
  const Report r = validator::validate_bytes(b, {}, "x.slf");
  const auto j = nlohmann::json::parse(validator::to_json({r}));
  ASSERT_EQ(j["files"].size(), 1u);
  EXPECT_EQ(j["files"][0]["path"], "x.slf");
  EXPECT_EQ(j["files"][0]["valid"], false);
  EXPECT_EQ(j["files"][0]["issues"][0]["code"], validator::code::kSignature);
  EXPECT_EQ(j["files"][0]["issues"][0]["severity"], "fatal");
  EXPECT_EQ(j["files"][0]["issues"][0]["offset"], 0);
  EXPECT_NE(describe(r).find("fatal 1001 at byte 0"), std::string::npos);
}

TEST(ValidatorReport, RepeatedIssuesAreCappedAndCounted) {
  corpus::RawFile f = corpus::split(base());
  Bytes& idx = f.content("UIDX");
  for (size_t u = 0; 16 * u < idx.size(); ++u) idx[16 * u + 14] = 1;  // every record's reserved field
  validator::Limits limits;
  limits.max_issues_per_code = 1;
  const Report r = validator::validate_bytes(corpus::build(f), limits);
  EXPECT_EQ(std::count_if(r.issues.begin(), r.issues.end(), [](const auto& i) { return i.code == 4002; }), 1);
  EXPECT_EQ(r.suppressed, idx.size() / 16 - 1);
}

// One slf::Limits value bounds the reader and the validator alike (format/core/limits.h):
// validator::Limits is the reader's struct plus how checking runs.
TEST(ValidatorLimits, TheReadersLimitsBindTheValidator) {
  static_assert(std::is_base_of_v<slf::Limits, validator::Limits>);
  corpus::BaseOptions zstd;
  zstd.zstd_units = true;
  auto file = corpus::make_base_file(zstd);
  ASSERT_TRUE(file.ok()) << file.status().to_string();
  ASSERT_TRUE(validator::validate_bytes(*file).valid());
  slf::Limits reader;
  reader.max_vertices = 5;  // the file has 6
  EXPECT_TRUE(validator::validate_bytes(*file, validator::Limits{reader}).has_code(validator::code::kFieldLimit));
  reader = {};
  reader.max_triangles = 7;  // and 8
  EXPECT_TRUE(validator::validate_bytes(*file, validator::Limits{reader}).has_code(validator::code::kMeshLimit));
  // max_memory_bytes bounds the decoded chunk bytes the validator holds (UDAT here).
  reader = {};
  reader.max_memory_bytes = 64;
  EXPECT_TRUE(validator::validate_bytes(*file, validator::Limits{reader}).has_code(validator::code::kChunkLimit));
  validator::Limits checking{reader};
  EXPECT_EQ(checking.max_issues_per_code, validator::Limits{}.max_issues_per_code);
}

TEST(ValidatorFile, MissingFileIsAnIoError) {
  auto r = validator::validate_file("/nonexistent/slf/validator/file.slf");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIoError);
}

TEST(ValidatorFile, EmptyFileIsNotAnSlfFile) {
  const auto path = std::filesystem::temp_directory_path() / ("slf_validator_empty_" + std::to_string(::getpid()));
  { std::FILE* f = std::fopen(path.c_str(), "wb"); ASSERT_NE(f, nullptr); std::fclose(f); }
  auto r = validator::validate_file(path.string());
  std::filesystem::remove(path);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(codes_of(*r), std::set<int>{validator::code::kSignature});
}

TEST(ValidatorUtf8, Rfc3629) {
  using validator::valid_utf8;
  EXPECT_TRUE(valid_utf8("plain"));
  EXPECT_TRUE(valid_utf8("\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80"));
  EXPECT_FALSE(valid_utf8("\xC0\x80"));          // overlong NUL
  EXPECT_FALSE(valid_utf8("\xE0\x80\xAF"));      // overlong
  EXPECT_FALSE(valid_utf8("\xED\xA0\x80"));      // surrogate
  EXPECT_FALSE(valid_utf8("\xF4\x90\x80\x80"));  // above U+10FFFF
  EXPECT_FALSE(valid_utf8("\xE2\x82"));          // cut short
  EXPECT_FALSE(valid_utf8("\x80"));
  EXPECT_FALSE(valid_utf8("\xFF"));
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// spec/validator.md lists every code with its severity and name.
TEST(ValidatorSpec, SpecListsEveryCode) {
  auto text = read_file("spec/validator.md", 1 << 20);
  ASSERT_TRUE(text.ok()) << text.status().to_string();
  const std::string spec(text->begin(), text->end());
  for (const auto& kind : validator::issue_catalogue()) {
    const std::string row = "| " + std::to_string(kind.code) + " | " + validator::severity_name(kind.severity) +
                            " | `" + kind.name + "` |";
    EXPECT_NE(spec.find(row), std::string::npos) << "spec/validator.md lacks: " << row;
  }
}

// The validator's FDSC offsets are spec/slf.md section 5's table.
TEST(ValidatorSpec, DescriptionOffsetsAreTheSpecs) {
  auto text = read_file("spec/slf.md", 1 << 20);
  ASSERT_TRUE(text.ok()) << text.status().to_string();
  const std::string spec(text->begin(), text->end());
  const size_t section = spec.find("## 5. `FDSC`");
  ASSERT_NE(section, std::string::npos);
  namespace f = validator::fdsc;
  const std::pair<uint64_t, const char*> rows[] = {
      {f::kPositionalKind, "u8 | positional_kind"}, {f::kPositionalBase, "u8 | positional_base"},
      {f::kPositionalLevel, "u8 | positional_level"}, {f::kDirectionalLevel, "u8 | directional_level"},
      {f::kDirectionalMap, "u8 | directional_map"}, {f::kUnitPlacement, "u8 | unit_placement"},
      {f::kGroupSize, "u8 | group_size"}, {f::kVq, "u8 | vq"}, {f::kChannels, "u8 | channels"},
      {f::kColourSpace, "u8 | colour_space"}, {f::kAlphaMode, "u8 | alpha_mode"},
      {f::kReserved0, "u8[5] | reserved"}, {f::kVertexCount, "u64 | vertex_count"},
      {f::kUnitCount, "u64 | unit_count"}, {f::kCentre, "f64[3] | centre"}, {f::kRadius, "f64 | radius"},
      {f::kWorldTransform, "f64[16] | world_transform"}, {f::kStatedAlpha, "f64 | stated_alpha"},
      {f::kStatedBeta, "f64 | stated_beta"}, {f::kStatedRatio, "f64 | stated_ratio"},
      {f::kCoefficientTotal, "u64 | coefficient_total"}, {f::kNonnullTotal, "u64 | nonnull_total"},
      {f::kReserved1, "u8[24] | reserved"}};
  for (const auto& [offset, rest] : rows) {
    const std::string row = "\n| " + std::to_string(offset) + " | " + rest + " |";
    EXPECT_NE(spec.find(row, section), std::string::npos) << "spec/slf.md section 5 lacks: " << row.substr(1);
  }
  EXPECT_EQ(f::kReserved1 + 24, f::kSize);
  EXPECT_EQ(f::kReserved0 + 5, f::kReserved0End);
}

// ... and nothing else: every row of its code table is a catalogue row, word for word
// (code, severity, name, meaning), so the spec and the constexpr table cannot drift apart.
TEST(ValidatorSpec, SpecTableIsTheCatalogue) {
  auto text = read_file("spec/validator.md", 1 << 20);
  ASSERT_TRUE(text.ok()) << text.status().to_string();
  std::istringstream lines(std::string(text->begin(), text->end()));
  std::string line;
  size_t rows = 0;
  while (std::getline(lines, line)) {
    if (line.size() < 8 || line.compare(0, 2, "| ") != 0 || !std::isdigit(uint8_t(line[2])) || line[6] != ' ') continue;
    ++rows;
    const int code = std::stoi(line.substr(2, 4));
    const validator::IssueKind* kind = validator::find_issue_kind(code);
    ASSERT_NE(kind, nullptr) << "spec/validator.md lists code " << code << ", which the catalogue lacks";
    const std::string want = "| " + std::to_string(kind->code) + " | " + validator::severity_name(kind->severity) +
                             " | `" + kind->name + "` | " + kind->summary + " |";
    EXPECT_EQ(line, want) << "spec/validator.md and validator/issue_codes.h disagree on code " << code;
  }
  EXPECT_EQ(rows, validator::issue_catalogue().size()) << "spec/validator.md lists a code twice or misses one";
}

}  // namespace
}  // namespace slf
