// The stable numeric issue codes of `slf validate`, by area (spec/validator.md). A code, once
// published, keeps its meaning: new checks get new numbers.
#pragma once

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
