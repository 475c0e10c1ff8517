// The stable numeric issue codes of `slf validate`, by area, and their catalogue: one
// constexpr table of (code, severity, name, meaning) that the checks resolve at compile time
// and spec/validator.md's table must match (tests/validator checks both ways). A code, once
// published, keeps its meaning: new checks get new numbers.
#pragma once

#include <cstdlib>

#include "validator/validator.h"

namespace slf::validator::code {

// 1xxx: signature and header (spec/slf.md section 3)
constexpr int kSignature = 1001;
constexpr int kHeaderTruncated = 1002;
constexpr int kHeaderCrc = 1003;
constexpr int kVersionMajor = 1004;
constexpr int kVersionMinorNewer = 1005;
constexpr int kHeaderSize = 1006;
constexpr int kRequiredFeatures = 1007;
constexpr int kCompatibleFeatures = 1008;
constexpr int kHeaderReserved = 1009;
constexpr int kFileTruncated = 1010;
constexpr int kTrailingBytes = 1011;
constexpr int kChunkCount = 1012;
constexpr int kTableEnd = 1013;
constexpr int kTableOffset = 1014;
constexpr int kTableCrc = 1015;
constexpr int kFeatureVersion = 1016;

// 2xxx: chunk table and chunk bytes (sections 2 and 4)
constexpr int kChunkTypeLetters = 2001;
constexpr int kChunkCoding = 2002;
constexpr int kChunkEntryReserved = 2003;
constexpr int kChunkMisaligned = 2004;
constexpr int kChunkOutOfBounds = 2005;
constexpr int kChunkOverlap = 2006;
constexpr int kChunkGap = 2007;
constexpr int kChunkPadding = 2008;
constexpr int kChunkCrc = 2009;
constexpr int kRawLengthUncoded = 2010;
constexpr int kZstdEmpty = 2011;
constexpr int kUnknownCritical = 2012;
constexpr int kUnknownAncillary = 2013;
constexpr int kDuplicateChunk = 2014;
constexpr int kMissingChunk = 2015;
constexpr int kUnexpectedColourTables = 2016;
constexpr int kChunkLimit = 2017;
constexpr int kZstdNotAFrame = 2018;
constexpr int kZstdContentSize = 2019;
constexpr int kZstdCorrupt = 2020;
constexpr int kZstdLength = 2021;
constexpr int kZstdTrailing = 2022;
constexpr int kUnitFrames = 2023;
constexpr int kUnitFrameCrc = 2024;

// 3xxx: FDSC field description (section 5)
constexpr int kFdscLength = 3001;
constexpr int kPositionalKind = 3002;
constexpr int kPositionalBase = 3003;
constexpr int kPositionalLevel = 3004;
constexpr int kDirectionalLevel = 3005;
constexpr int kDirectionalMap = 3006;
constexpr int kUnitPlacement = 3007;
constexpr int kGroupSize = 3008;
constexpr int kVqFlag = 3009;
constexpr int kChannels = 3010;
constexpr int kColourSpace = 3011;
constexpr int kAlphaMode = 3012;
constexpr int kFdscReserved = 3013;
constexpr int kVertexCount = 3014;
constexpr int kUnitCount = 3015;
constexpr int kCentre = 3016;
constexpr int kRadius = 3017;
constexpr int kWorldTransform = 3018;
constexpr int kStatedNotFinite = 3019;
constexpr int kFieldLimit = 3020;

// 4xxx: UIDX unit index and UDAT unit data (sections 7 and 8)
constexpr int kUidxLength = 4001;
constexpr int kUnitRecordReserved = 4002;
constexpr int kCoefficientCount = 4003;
constexpr int kNonnullCount = 4004;
constexpr int kDataOffset = 4005;
constexpr int kUdatLength = 4006;
constexpr int kTagOrder = 4007;
constexpr int kTagCount = 4008;
constexpr int kEmptyFlagBlock = 4009;
constexpr int kSubblockOffset = 4010;
constexpr int kStreamLength = 4011;

// 5xxx: CTAB colour tables (section 9)
constexpr int kCtabLength = 5001;
constexpr int kTableEntries = 5002;
constexpr int kTableReserved = 5003;
constexpr int kUnusedEntry = 5004;
constexpr int kColourIndex = 5005;

// 6xxx: PMSH positional mesh (section 6)
constexpr int kMeshTruncated = 6001;
constexpr int kMeshEncoding = 6002;
constexpr int kMeshReserved = 6003;
constexpr int kMeshVertexCount = 6004;
constexpr int kMeshTriangleCount = 6005;
constexpr int kMeshRawLength = 6006;
constexpr int kDracoDecode = 6007;
constexpr int kDracoCounts = 6008;
constexpr int kMeshVertex = 6009;
constexpr int kMeshIndex = 6010;
constexpr int kMeshNotClosed = 6011;
constexpr int kMeshOrientation = 6012;
constexpr int kMeshNotGenerated = 6013;
constexpr int kMeshLimit = 6014;
constexpr int kMeshOmittedPresent = 6015;
constexpr int kMeshOmittedExplicit = 6016;

// 7xxx: meta metadata (section 10)
constexpr int kMetaOverrun = 7001;
constexpr int kMetaTrailing = 7002;
constexpr int kMetaReserved = 7003;
constexpr int kMetaEmptyKey = 7004;
constexpr int kMetaUtf8 = 7005;
constexpr int kMetaNul = 7006;
constexpr int kMetaOrder = 7007;
constexpr int kMetaDuplicate = 7008;
constexpr int kMetaLimit = 7009;

// 8xxx: cross-checks between chunks (section 5.4)
constexpr int kCoefficientTotal = 8001;
constexpr int kNonnullTotal = 8002;
constexpr int kStatedAlpha = 8003;
constexpr int kStatedBeta = 8004;
constexpr int kStatedRatio = 8005;

// 9xxx: prxy depth proxy (section 11)
constexpr int kProxyTruncated = 9001;
constexpr int kProxyEncoding = 9002;
constexpr int kProxyOrigin = 9003;
constexpr int kProxyReserved = 9004;
constexpr int kProxyVertexCount = 9005;
constexpr int kProxyTriangleCount = 9006;
constexpr int kProxyRawLength = 9007;
constexpr int kProxyDracoDecode = 9008;
constexpr int kProxyDracoCounts = 9009;
constexpr int kProxyVertex = 9010;
constexpr int kProxyIndex = 9011;
constexpr int kProxyLimit = 9012;

}  // namespace slf::validator::code

namespace slf::validator {

// One row per code, in code order.
namespace catalogue_rows {
using S = Severity;
namespace c = code;
inline constexpr IssueKind kRows[] = {
    {c::kSignature, S::kFatal, "signature", "shorter than 8 bytes or the signature is wrong: not an .slf file"},
    {c::kHeaderTruncated, S::kFatal, "header_truncated", "shorter than the 64-byte header"},
    {c::kHeaderCrc, S::kFatal, "header_crc", "header_crc does not match header bytes 0..59"},
    {c::kVersionMajor, S::kFatal, "version_major", "version_major is 0 or newer than 1"},
    {c::kVersionMinorNewer, S::kWarning, "version_minor_newer", "version_minor > 1: checked by the 1.1 rules only"},
    {c::kHeaderSize, S::kFatal, "header_size", "header_size is not 64"},
    {c::kRequiredFeatures, S::kFatal, "required_features", "required_features has a bit this validator does not know"},
    {c::kCompatibleFeatures, S::kWarning, "compatible_features", "compatible_features is not 0 (ignored)"},
    {c::kHeaderReserved, S::kError, "header_reserved", "header reserved field is not 0"},
    {c::kFileTruncated, S::kFatal, "file_truncated", "the file is shorter than file_size"},
    {c::kTrailingBytes, S::kError, "trailing_bytes", "the file is longer than file_size"},
    {c::kChunkCount, S::kFatal, "chunk_count", "chunk_count is not in 1..65536"},
    {c::kTableEnd, S::kFatal, "table_end", "table_offset + 40 * chunk_count is not file_size"},
    {c::kTableOffset, S::kFatal, "table_offset", "table_offset is below 64 or not a multiple of 8"},
    {c::kTableCrc, S::kFatal, "table_crc", "table_crc does not match the chunk table"},
    {c::kFeatureVersion, S::kError, "feature_version", "a required-feature bit in a file of an older minor version than the bit's"},

    {c::kChunkTypeLetters, S::kError, "chunk_type", "chunk type is not four ASCII letters"},
    {c::kChunkCoding, S::kError, "chunk_coding", "chunk coding is not 0 (none) or 1 (zstd)"},
    {c::kChunkEntryReserved, S::kError, "chunk_entry_reserved", "a reserved field of a table entry is not 0"},
    {c::kChunkMisaligned, S::kError, "chunk_misaligned", "chunk offset is not a multiple of 8"},
    {c::kChunkOutOfBounds, S::kError, "chunk_out_of_bounds", "chunk bytes run past the chunk table"},
    {c::kChunkOverlap, S::kError, "chunk_overlap", "chunk starts before the end of the previous chunk (or the header)"},
    {c::kChunkGap, S::kError, "chunk_gap", "chunk (or the table) starts after align8(end of the previous chunk)"},
    {c::kChunkPadding, S::kError, "chunk_padding", "padding after a chunk is not zero"},
    {c::kChunkCrc, S::kError, "chunk_crc", "chunk crc does not match its stored bytes"},
    {c::kRawLengthUncoded, S::kError, "raw_length_uncoded", "coding 0 but raw_length differs from stored_length"},
    {c::kZstdEmpty, S::kError, "zstd_empty", "coding 1 with raw_length 0"},
    {c::kUnknownCritical, S::kError, "unknown_critical", "critical chunk type unknown to version 1.1"},
    {c::kUnknownAncillary, S::kWarning, "unknown_ancillary", "ancillary chunk type unknown (skipped)"},
    {c::kDuplicateChunk, S::kError, "duplicate_chunk", "a chunk type that may appear once appears again"},
    {c::kMissingChunk, S::kError, "missing_chunk", "a required chunk is absent"},
    {c::kUnexpectedColourTables, S::kError, "unexpected_ctab", "CTAB present although vq = 0"},
    {c::kChunkLimit, S::kError, "chunk_limit", "chunk raw_length exceeds the validator's limits: not checked"},
    {c::kZstdNotAFrame, S::kError, "zstd_not_a_frame", "stored bytes do not start with a zstd frame (or a skippable one)"},
    {c::kZstdContentSize, S::kError, "zstd_content_size", "zstd frame header declares a content size other than raw_length"},
    {c::kZstdCorrupt, S::kError, "zstd_corrupt", "zstd frame does not decode"},
    {c::kZstdLength, S::kError, "zstd_length", "zstd frame decodes to more or fewer bytes than raw_length"},
    {c::kZstdTrailing, S::kError, "zstd_trailing", "bytes after the zstd frame"},
    {c::kUnitFrames, S::kError, "unit_frames", "UFRM absent with required feature bit 0 (framed unit data), present without it, or malformed"},
    {c::kUnitFrameCrc, S::kError, "unit_frame_crc", "a UDAT frame's stored bytes do not match its CRC in UFRM"},

    {c::kFdscLength, S::kError, "fdsc_length", "FDSC raw_length is not 256 (or below 256)"},
    {c::kPositionalKind, S::kError, "positional_kind", "positional_kind is not 0 or 1"},
    {c::kPositionalBase, S::kError, "positional_base", "positional_base invalid for the kind"},
    {c::kPositionalLevel, S::kError, "positional_level", "positional_level invalid for the kind"},
    {c::kDirectionalLevel, S::kError, "directional_level", "directional_level is above 8"},
    {c::kDirectionalMap, S::kError, "directional_map", "directional_map is not 0 or 1"},
    {c::kUnitPlacement, S::kError, "unit_placement", "unit_placement is not 0"},
    {c::kGroupSize, S::kError, "group_size", "group_size is not in 1..8"},
    {c::kVqFlag, S::kError, "vq", "vq is not 0 or 1"},
    {c::kChannels, S::kError, "channels", "channels is not 3 or 4"},
    {c::kColourSpace, S::kError, "colour_space", "colour_space is not 0 or 1"},
    {c::kAlphaMode, S::kError, "alpha_mode", "alpha_mode does not fit channels"},
    {c::kFdscReserved, S::kError, "fdsc_reserved", "FDSC reserved bytes are not 0"},
    {c::kVertexCount, S::kError, "vertex_count", "vertex_count is 0 or not the generated sphere's"},
    {c::kUnitCount, S::kError, "unit_count", "unit_count differs from the placement's (section 5.3)"},
    {c::kCentre, S::kError, "centre", "centre is not finite, or a component exceeds 10^15 in magnitude"},
    {c::kRadius, S::kError, "radius", "radius is not in [10^-15, 10^15]"},
    {c::kWorldTransform, S::kError, "world_transform", "world_transform is not finite, affine and invertible, or an element exceeds 10^15 in magnitude"},
    {c::kStatedNotFinite, S::kError, "stated_not_finite", "a stated figure is not finite"},
    {c::kFieldLimit, S::kError, "field_limit", "vertex or unit count exceeds the validator's limits: units not checked"},

    {c::kUidxLength, S::kError, "uidx_length", "UIDX raw_length is not 16 * unit_count"},
    {c::kUnitRecordReserved, S::kError, "unit_record_reserved", "unit record reserved field is not 0"},
    {c::kCoefficientCount, S::kError, "coefficient_count", "coefficient_count above 16384"},
    {c::kNonnullCount, S::kError, "nonnull_subblocks", "nonnull_subblocks above 256"},
    {c::kDataOffset, S::kError, "data_offset", "data_offset is not the sum of the previous payload lengths"},
    {c::kUdatLength, S::kError, "udat_length", "UDAT raw_length is not the sum of the payload lengths"},
    {c::kTagOrder, S::kError, "tag_order", "a tag is not 0 or the next number in scan order"},
    {c::kTagCount, S::kError, "tag_count", "non-zero tags do not number nonnull_subblocks"},
    {c::kEmptyFlagBlock, S::kError, "empty_flag_block", "a flag block of a non-null subblock has no bit set"},
    {c::kSubblockOffset, S::kError, "subblock_offset", "a subblock offset is not the running popcount"},
    {c::kStreamLength, S::kError, "stream_length", "the flag bits do not count coefficient_count"},

    {c::kCtabLength, S::kError, "ctab_length", "CTAB raw_length is not group_count * (4 + 256 * channels)"},
    {c::kTableEntries, S::kError, "table_entries", "colour table entry count is not in 1..256"},
    {c::kTableReserved, S::kError, "table_reserved", "colour table reserved field is not 0"},
    {c::kUnusedEntry, S::kError, "unused_entry", "an unused colour table entry is not 0"},
    {c::kColourIndex, S::kError, "colour_index", "a stream index is not below its table's entry count"},

    {c::kMeshTruncated, S::kError, "mesh_truncated", "PMSH is shorter than its 24-byte header"},
    {c::kMeshEncoding, S::kError, "mesh_encoding", "PMSH encoding is not 0 (raw) or 1 (Draco)"},
    {c::kMeshReserved, S::kError, "mesh_reserved", "PMSH reserved bytes are not 0"},
    {c::kMeshVertexCount, S::kError, "mesh_vertex_count", "PMSH vertex_count differs from FDSC's"},
    {c::kMeshTriangleCount, S::kError, "mesh_triangle_count", "PMSH triangle_count below 4"},
    {c::kMeshRawLength, S::kError, "mesh_raw_length", "raw PMSH length is not 24 + 12 V + 12 T"},
    {c::kDracoDecode, S::kError, "draco_decode", "the Draco bitstream does not decode"},
    {c::kDracoCounts, S::kError, "draco_counts", "the decoded Draco mesh has other counts than declared"},
    {c::kMeshVertex, S::kError, "mesh_vertex", "a vertex is not finite or is zero"},
    {c::kMeshIndex, S::kError, "mesh_index", "a triangle index is >= V or repeats within its triangle"},
    {c::kMeshNotClosed, S::kError, "mesh_not_closed", "an edge is not shared by exactly two oppositely wound triangles"},
    {c::kMeshOrientation, S::kError, "mesh_orientation", "a triangle faces inward, or the mesh is not star-shaped about the origin"},
    {c::kMeshNotGenerated, S::kError, "mesh_not_generated", "kind 0 but the vertices are not the generated sphere's"},
    {c::kMeshLimit, S::kError, "mesh_limit", "mesh counts exceed the validator's limits: not decoded"},
    {c::kMeshOmittedPresent, S::kError, "mesh_omitted_present", "required feature bit 1 (mesh omitted) but a PMSH chunk is present"},
    {c::kMeshOmittedExplicit, S::kError, "mesh_omitted_explicit", "required feature bit 1 (mesh omitted) with an explicit mesh (kind 1)"},

    {c::kMetaOverrun, S::kError, "meta_overrun", "a metadata record runs past the chunk"},
    {c::kMetaTrailing, S::kError, "meta_trailing", "bytes after the last metadata record"},
    {c::kMetaReserved, S::kError, "meta_reserved", "metadata reserved field is not 0"},
    {c::kMetaEmptyKey, S::kError, "meta_empty_key", "a metadata key is empty"},
    {c::kMetaUtf8, S::kError, "meta_utf8", "a metadata key or value is not valid UTF-8"},
    {c::kMetaNul, S::kError, "meta_nul", "a metadata key or value contains the byte 0"},
    {c::kMetaOrder, S::kError, "meta_order", "metadata keys are not in ascending byte order"},
    {c::kMetaDuplicate, S::kError, "meta_duplicate", "a metadata key appears twice"},
    {c::kMetaLimit, S::kError, "meta_limit", "metadata count exceeds the validator's limit: not checked"},

    {c::kCoefficientTotal, S::kError, "coefficient_total", "coefficient_total is not the sum over units"},
    {c::kNonnullTotal, S::kError, "nonnull_total", "nonnull_total is not the sum over units"},
    {c::kStatedAlpha, S::kError, "stated_alpha", "stated_alpha is not coefficient_total / (16384 U)"},
    {c::kStatedBeta, S::kError, "stated_beta", "stated_beta is not nonnull_total / (256 U)"},
    {c::kStatedRatio, S::kError, "stated_ratio", "stated_ratio is not raw sample bytes / coded bytes"},

    {c::kProxyTruncated, S::kError, "proxy_truncated", "prxy is shorter than its 24-byte header"},
    {c::kProxyEncoding, S::kError, "proxy_encoding", "prxy encoding is not 0 (raw) or 1 (Draco)"},
    {c::kProxyOrigin, S::kError, "proxy_origin", "prxy origin is not 0..4"},
    {c::kProxyReserved, S::kError, "proxy_reserved", "prxy reserved bytes are not 0"},
    {c::kProxyVertexCount, S::kError, "proxy_vertex_count", "prxy vertex_count below 3"},
    {c::kProxyTriangleCount, S::kError, "proxy_triangle_count", "prxy triangle_count below 1"},
    {c::kProxyRawLength, S::kError, "proxy_raw_length", "raw prxy length is not 24 + 12 V + 12 T"},
    {c::kProxyDracoDecode, S::kError, "proxy_draco_decode", "the prxy Draco bitstream does not decode"},
    {c::kProxyDracoCounts, S::kError, "proxy_draco_counts", "the decoded prxy Draco mesh has other counts than declared"},
    {c::kProxyVertex, S::kError, "proxy_vertex", "a prxy vertex is not finite or has a component beyond 10^15 in magnitude"},
    {c::kProxyIndex, S::kError, "proxy_index", "a prxy triangle index is >= V or repeats within its triangle"},
    {c::kProxyLimit, S::kError, "proxy_limit", "prxy counts exceed the validator's limits: not decoded"},
};
}  // namespace catalogue_rows
inline constexpr const auto& kIssueCatalogue = catalogue_rows::kRows;


// An index, not a pointer: with -fsanitize=undefined GCC inserts null checks on pointers and
// references into the table, and those are not constant expressions in CataloguedCode.
constexpr int catalogue_index(int code) {
  for (std::size_t i = 0; i < std::size(catalogue_rows::kRows); ++i)
    if (catalogue_rows::kRows[i].code == code) return static_cast<int>(i);
  return -1;
}

constexpr const IssueKind* find_in_catalogue(int code) {
  const int i = catalogue_index(code);
  return i < 0 ? nullptr : &catalogue_rows::kRows[i];
}

// A code the catalogue holds, its severity taken from there at compile time: a check cannot
// report a code that the catalogue (and so spec/validator.md) lacks, nor with another
// severity. Built implicitly from a code constant: add(code::kHeaderCrc, ...).
// clang 14 miscompiles a full-expression that holds a consteval call beside temporaries with
// destructors (the fuzz build double-freed a message string in check_mesh_geometry). There the
// constructor is constexpr and an uncatalogued code aborts at run time; GCC, which builds the
// release and sanitizer suites, still refuses it at compile time.
#if defined(__clang__) && __clang_major__ < 15
#define SLF_CATALOGUE_EVAL constexpr
#else
#define SLF_CATALOGUE_EVAL consteval
#endif
struct CataloguedCode {
  int code;
  Severity severity;
  SLF_CATALOGUE_EVAL CataloguedCode(int c)  // NOLINT: implicit by design
      : code(c), severity(catalogue_index(c) >= 0 ? catalogue_rows::kRows[catalogue_index(c)].severity
                                                   : not_catalogued()) {}

 private:
  // Not constexpr: reaching it in a consteval constructor fails the build.
  static Severity not_catalogued() { std::abort(); }
};

}  // namespace slf::validator
