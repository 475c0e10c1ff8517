// The checker: ordered passes over the raw bytes (header, chunk table, each chunk's contents,
// cross-checks), each rule of spec/slf.md reported under its own code. Every size read from
// the file is checked (format/core/checked.h) before it decides an offset or an allocation.
#include "validator/validator.h"

#include <sys/mman.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <condition_variable>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <cmath>
#include <cstring>
#include <exception>
#include <utility>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <string_view>

#include "format/core/bits.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"
#include "format/core/file_io.h"
#include "format/core/parallel.h"
#include "format/core/text.h"
#include "format/geometry/positional_sphere.h"
#include "format/mesh/mesh.h"
#include "validator/issue_codes.h"
#include "validator/validator_internal.h"

namespace slf::validator {
namespace {

namespace c = code;
using std::to_string;

constexpr uint8_t kSignatureBytes[8] = {0x89, 'S', 'L', 'F', 0x0D, 0x0A, 0x1A, 0x0A};
constexpr uint64_t kHeaderBytes = 64;
constexpr uint64_t kEntryBytes = 40;
constexpr uint64_t kMaxChunks = 65536;
constexpr uint32_t kZstdMagic = 0xFD2FB528u;
constexpr int kZstdWindowLogMax = 27;  // 128 MiB decoder window at most
constexpr uint16_t kKnownVersionMinor = 1;  // 1.1: framed unit data, generated mesh omitted
constexpr uint64_t kFramedUnitsBit = 1;     // required feature bit 0 (spec/slf.md section 8.1)
constexpr uint64_t kMeshOmittedBit = 2;     // required feature bit 1 (spec/slf.md section 3.1)
constexpr uint16_t kVersionMinorGeneratedMeshOmitted = 1;
// The largest unit: 256 tags, 256 flag blocks and offsets, 16384 four-byte coefficients.
constexpr uint64_t kMaxUnitBytes = 256 + 10 * 256 + 16384 * 4;
constexpr uint64_t kMinUnitBlock = kMaxUnitBytes;  // a unit spans at most two stream blocks

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08X", v);
  return buf;
}

std::string type_string(const uint8_t* t) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const uint8_t ch = t[i];
    if (ch >= 0x20 && ch < 0x7F) {
      s += char(ch);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", ch);
      s += buf;
    }
  }
  return s;
}

bool is_letter(uint8_t ch) { return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z'); }

enum class Kind { kUdat, kUidx, kCtab, kPmsh, kFdsc, kMeta, kPrxy, kUfrm, kUnknown };

Kind kind_of(const uint8_t* t) {
  static constexpr std::pair<const char*, Kind> kKnown[] = {
      {"UDAT", Kind::kUdat}, {"UIDX", Kind::kUidx}, {"CTAB", Kind::kCtab},
      {"PMSH", Kind::kPmsh}, {"FDSC", Kind::kFdsc}, {"meta", Kind::kMeta}, {"prxy", Kind::kPrxy},
      {"UFRM", Kind::kUfrm}};
  for (const auto& [name, kind] : kKnown)
    if (std::memcmp(t, name, 4) == 0) return kind;
  return Kind::kUnknown;
}

struct Entry {
  uint64_t entry_offset = 0;  // of the table entry
  std::array<uint8_t, 4> type{};
  Kind kind = Kind::kUnknown;
  uint8_t coding = 0;
  uint32_t crc = 0;
  uint64_t offset = 0;
  uint64_t stored = 0;
  uint64_t raw = 0;
  bool in_bounds = false;  // stored bytes lie between the header and the table
  std::string name() const { return type_string(type.data()); }
};

// The FDSC fields, as read (not trusted).
struct Description {
  bool present = false;
  bool usable = false;  // enough is valid to check units, tables and the mesh
  uint8_t kind = 0, base = 0, level = 0, dir_level = 0, vq = 0, channels = 0;
  uint8_t group_size = 0;
  uint64_t vertices = 0, units = 0;
  uint64_t coefficient_total = 0, nonnull_total = 0;
  double alpha = 0, beta = 0, ratio = 0;
  bool stated_finite = false;
  bool generated_valid = false;  // kind 0 with a valid base and level
};

struct IndexSummary {
  bool usable = false;  // UIDX had the right length; every record read
  uint64_t coefficient_total = 0;
  uint64_t nonnull_total = 0;
  uint64_t payload_total = 0;  // sum of payload lengths (as declared by the records)
};

// Issues of a pass that runs apart (ahead of its turn, or on another thread), kept in their
// order and merged into the report at the pass's place in the sequential order
// (Checker::replay). It keeps the first max_issues_per_code of each code and counts the rest:
// the report's cap can only keep fewer, and those are the first, so the merged report is the
// one the sequential passes give.
struct IssueBuffer {
  explicit IssueBuffer(size_t cap) : cap(cap) {}
  size_t cap;
  std::vector<Issue> issues;
  std::map<int, size_t> per_code;
  uint64_t overflow = 0;
  void add(CataloguedCode code, uint64_t offset, std::string message) {
    push({code.code, code.severity, offset, std::move(message)});
  }
  void push(Issue&& issue) {
    size_t& n = per_code[issue.code];
    if (n >= cap) {
      ++overflow;
      return;
    }
    ++n;
    issues.push_back(std::move(issue));
  }
};
thread_local IssueBuffer* t_sink = nullptr;

// Memory for large buffers (the file, decoded chunks, the unit stream's ring): an anonymous
// mapping in 2 MiB pages where the system gives them (MADV_HUGEPAGE, a hint), else the heap
// for small sizes. On the machines of spec/bench.md the first touch of each fresh 4 KiB page
// costs more than the checks do on it. Empty (data() null) when the memory is not there.
class PageBuffer {
 public:
  PageBuffer() = default;
  explicit PageBuffer(size_t n) {
    if (n < kHuge) {
      heap_.reset(new (std::nothrow) uint8_t[std::max<size_t>(n, 1)]);
      data_ = heap_.get();
      return;
    }
    if (n > std::numeric_limits<size_t>::max() - 2 * kHuge) return;
    const size_t size = (n + kHuge - 1) & ~(kHuge - 1);
    void* p = ::mmap(nullptr, size + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) return;
    // Aligned to 2 MiB (the pages are only that when aligned); the rest unmapped.
    const uintptr_t start = uintptr_t(p), aligned = (start + kHuge - 1) & ~uintptr_t(kHuge - 1);
    if (aligned > start) ::munmap(p, aligned - start);
    if (aligned + size < start + size + kHuge) ::munmap(reinterpret_cast<void*>(aligned + size), start + kHuge - aligned);
#ifdef MADV_HUGEPAGE
    ::madvise(reinterpret_cast<void*>(aligned), size, MADV_HUGEPAGE);
#endif
    data_ = reinterpret_cast<uint8_t*>(aligned);
    mapped_ = size;
  }
  PageBuffer(PageBuffer&& o) noexcept
      : heap_(std::move(o.heap_)), data_(std::exchange(o.data_, nullptr)), mapped_(std::exchange(o.mapped_, 0)) {}
  PageBuffer& operator=(PageBuffer&& o) noexcept {
    if (this != &o) {
      release();
      heap_ = std::move(o.heap_);
      data_ = std::exchange(o.data_, nullptr);
      mapped_ = std::exchange(o.mapped_, 0);
    }
    return *this;
  }
  ~PageBuffer() { release(); }
  uint8_t* data() const { return data_; }

 private:
  static constexpr size_t kHuge = size_t(2) << 20;
  void release() {
    if (mapped_) ::munmap(data_, mapped_);
    heap_.reset();
    data_ = nullptr;
    mapped_ = 0;
  }
  std::unique_ptr<uint8_t[]> heap_;
  uint8_t* data_ = nullptr;
  size_t mapped_ = 0;
};

// UDAT's decoded bytes in order, produced into a ring of kSlots blocks (by a thread of its own,
// or on demand when there is one thread) and read by the unit checks at non-decreasing
// offsets. Memory: kSlots blocks plus one unit, whatever the chunk's raw_length.
class UnitStream {
 public:
  using Fill = std::function<size_t(uint8_t*, size_t)>;  // up to n bytes; 0: nothing more
  static constexpr uint64_t kSlots = 4;

  UnitStream(size_t block, Fill fill, bool threaded)
      : block_(block), fill_(std::move(fill)), ring_(kSlots * block) {
    if (!ring_.data()) throw std::bad_alloc();
    if (threaded) producer_ = std::thread([this] { produce(); });
  }
  ~UnitStream() {
    try {
      finish();
    } catch (...) {
    }
  }

  // Bytes [off, off + n) (n <= block), or nullptr when the data ended before them.
  const uint8_t* get(uint64_t off, size_t n) {
    const uint64_t first = off / block_, last = (off + n - 1) / block_;
    std::unique_lock<std::mutex> lock(m_);
    if (first > released_) {
      released_ = first;
      cv_.notify_all();
    }
    if (!producer_.joinable()) {
      lock.unlock();
      while (!ended_ && produced_ < off + n) produce_block();
      lock.lock();
    } else {
      cv_.wait(lock, [&] { return ended_ || produced_ >= off + n; });
    }
    if (produced_ < off + n) return nullptr;
    if (first == last) return ring_.data() + (first % kSlots) * block_ + (off - first * block_);
    scratch_.resize(n);
    for (uint64_t b = first, done = 0; b <= last; ++b) {
      const uint64_t from = b == first ? off - first * block_ : 0;
      const uint64_t len = std::min<uint64_t>(block_ - from, n - done);
      std::memcpy(scratch_.data() + done, ring_.data() + (b % kSlots) * block_ + from, size_t(len));
      done += len;
    }
    return scratch_.data();
  }

  // No more reads: the rest is produced (and dropped) to its end.
  void finish() {
    {
      std::lock_guard<std::mutex> lock(m_);
      released_ = std::numeric_limits<uint64_t>::max() / 2;
      cv_.notify_all();
    }
    if (producer_.joinable()) {
      producer_.join();
      if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    } else {
      while (!ended_) produce_block();
    }
  }

 private:
  // Fills the next block; false once the data ended.
  bool produce_block() {
    uint64_t g;
    {
      std::unique_lock<std::mutex> lock(m_);
      cv_.wait(lock, [&] { return blocks_ < released_ + kSlots; });
      g = blocks_;
    }
    uint8_t* dst = ring_.data() + (g % kSlots) * block_;
    size_t got = 0;
    bool more = true;
    while (got < block_) {
      const size_t n = fill_(dst + got, block_ - got);
      if (n == 0) {
        more = false;
        break;
      }
      got += n;
    }
    std::lock_guard<std::mutex> lock(m_);
    ++blocks_;
    produced_ += got;
    ended_ = !more;
    cv_.notify_all();
    return more;
  }
  void produce() {
    try {
      while (produce_block()) {
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(m_);
      error_ = std::current_exception();
      ended_ = true;
      cv_.notify_all();
    }
  }

  const size_t block_;
  Fill fill_;
  PageBuffer ring_;
  std::vector<uint8_t> scratch_;
  std::mutex m_;
  std::condition_variable cv_;
  uint64_t released_ = 0;  // blocks before it are no longer read
  uint64_t blocks_ = 0;    // blocks produced
  uint64_t produced_ = 0;  // bytes produced
  bool ended_ = false;
  std::exception_ptr error_;
  std::thread producer_;
};

// The generated sphere built on a thread of its own (Checker::check_contents).
struct SphereJob {
  std::thread* thread = nullptr;
  std::optional<StatusOr<std::vector<glm::dvec3>>> vertices;
  std::exception_ptr error;
};

class Checker {
 public:
  Checker(std::span<const uint8_t> bytes, const Limits& limits, Report& report)
      : file_(bytes.data()), actual_size_(bytes.size()), limits_(limits), report_(report),
        threads_(resolve_thread_count(limits.threads)) {}

  void run() {
    if (!check_header()) return;
    if (threads_ <= 1) {
      const std::vector<uint32_t> crcs = chunk_crcs(1);
      if (check_table(&crcs, entries_)) check_contents();
      return;
    }
    // The chunk CRCs (a pass over the whole file) are summed on a thread of their own beside the
    // contents. The table pass is run first without them: a CRC mismatch is an error, never
    // fatal, so that run says whether the contents are checked; its issues are dropped, and the
    // pass is run again, with the CRCs, once they are known, before the contents' issues.
    bool fatal;
    {
      const size_t issues = report_.issues.size();
      const uint64_t suppressed = report_.suppressed;
      const std::map<int, size_t> per_code = per_code_;
      check_table(nullptr, entries_);
      fatal = has_fatal();
      report_.issues.erase(report_.issues.begin() + std::ptrdiff_t(issues), report_.issues.end());
      report_.suppressed = suppressed;
      per_code_ = per_code;
    }
    std::vector<Entry> again;  // entries_ stays as the contents read it
    if (fatal) {
      const std::vector<uint32_t> crcs = chunk_crcs(threads_);
      check_table(&crcs, again);
      return;
    }
    std::vector<uint32_t> crcs;
    std::exception_ptr crc_error, contents_error;
    std::thread crc_thread([&] {
      try {
        crcs = chunk_crcs(1);
      } catch (...) {
        crc_error = std::current_exception();
      }
    });
    IssueBuffer contents(limits_.max_issues_per_code);
    try {
      SinkScope scope(&contents);
      check_contents();
    } catch (...) {
      contents_error = std::current_exception();
    }
    crc_thread.join();
    if (crc_error) std::rethrow_exception(crc_error);
    if (contents_error) std::rethrow_exception(contents_error);
    check_table(&crcs, again);
    replay(contents);
  }

 private:
  // ---- reporting
  void add(CataloguedCode code, uint64_t offset, std::string message) {
    if (IssueBuffer* b = t_sink) {
      b->add(code, offset, std::move(message));
      return;
    }
    size_t& n = per_code_[code.code];
    if (n >= limits_.max_issues_per_code) {
      ++report_.suppressed;
      return;
    }
    ++n;
    report_.issues.push_back({code.code, code.severity, offset, std::move(message)});
  }
  // A buffer's issues, reported as if they had been added here and now (same caps, same order).
  // Into this thread's buffer when there is one (a pass within a pass).
  void replay(IssueBuffer& b) {
    if (IssueBuffer* to = t_sink) {
      for (Issue& i : b.issues) to->push(std::move(i));
      to->overflow += b.overflow;
      b.issues.clear();
      b.overflow = 0;
      return;
    }
    for (Issue& i : b.issues) {
      size_t& n = per_code_[i.code];
      if (n >= limits_.max_issues_per_code) {
        ++report_.suppressed;
        continue;
      }
      ++n;
      report_.issues.push_back(std::move(i));
    }
    report_.suppressed += b.overflow;
    b.issues.clear();
    b.overflow = 0;
  }
  // Issues added on this thread go to b while the scope lives.
  struct SinkScope {
    IssueBuffer* saved;
    explicit SinkScope(IssueBuffer* b) : saved(t_sink) { t_sink = b; }
    ~SinkScope() { t_sink = saved; }
  };
  bool has_fatal() const {
    return std::any_of(report_.issues.begin(), report_.issues.end(),
                       [](const Issue& i) { return i.severity == Severity::kFatal; });
  }
  // File offset of byte `rel` of a chunk's content (the chunk start when it is compressed).
  static uint64_t at(const Entry& e, uint64_t rel) { return e.coding == 0 ? e.offset + rel : e.offset; }
  static std::string where(const Entry& e, uint64_t rel) {
    return e.name() + (e.coding == 0 ? " byte " : " decoded byte ") + to_string(rel);
  }

  // ---- pass 1: signature and header
  bool check_header() {
    if (actual_size_ < 8 || std::memcmp(file_, kSignatureBytes, 8) != 0) {
      add(c::kSignature, 0,
          actual_size_ < 8 ? "file of " + to_string(actual_size_) + " bytes: not an .slf file"
                           : "signature is not 89 53 4C 46 0D 0A 1A 0A: not an .slf file"
                             " (a text-mode transfer changes it)");
      return false;
    }
    if (actual_size_ < kHeaderBytes) {
      add(c::kHeaderTruncated, actual_size_,
          "file of " + to_string(actual_size_) + " bytes ends inside the 64-byte header");
      return false;
    }
    const uint32_t stored_crc = load_u32le(file_ + 60);
    const uint32_t crc = crc32c(file_, 60);
    if (crc != stored_crc) {
      add(c::kHeaderCrc, 60, "header_crc is " + hex32(stored_crc) + ", header bytes 0..59 give " + hex32(crc));
      return false;
    }
    const uint16_t major = load_u16le(file_ + 8);
    version_minor_ = load_u16le(file_ + 10);
    if (major != 1)
      add(c::kVersionMajor, 8,
          "version_major is " + to_string(major) + (major == 0 ? " (invalid)" : " (unsupported: newer major version)"));
    if (version_minor_ > kKnownVersionMinor)
      add(c::kVersionMinorNewer, 10,
          "version_minor is " + to_string(version_minor_) + ": fields and chunks newer than 1.1 are not checked");
    const uint32_t header_size = load_u32le(file_ + 12);
    if (header_size != kHeaderBytes) add(c::kHeaderSize, 12, "header_size is " + to_string(header_size) + ", expected 64");
    const uint64_t required = load_u64le(file_ + 16);
    framed_units_ = (required & kFramedUnitsBit) != 0;
    mesh_omitted_ = (required & kMeshOmittedBit) != 0;
    if (required & ~(kFramedUnitsBit | kMeshOmittedBit))
      add(c::kRequiredFeatures, 16,
          "required_features is " + to_string(required) +
              ": only bits 0 (framed unit data) and 1 (generated mesh omitted) are defined in 1.1");
    if (mesh_omitted_ && version_minor_ < kVersionMinorGeneratedMeshOmitted)
      add(c::kFeatureVersion, 16,
          "required feature bit 1 (generated mesh omitted) in a version 1." + to_string(version_minor_) +
              " file: the bit belongs to 1.1");
    const uint64_t compatible = load_u64le(file_ + 24);
    if (compatible != 0)
      add(c::kCompatibleFeatures, 24, "compatible_features is " + to_string(compatible) + " (writers write 0)");
    const uint32_t reserved = load_u32le(file_ + 56);
    if (reserved != 0) add(c::kHeaderReserved, 56, "header reserved field (offset 56) is " + to_string(reserved));
    if (has_fatal()) return false;

    const uint64_t file_size = load_u64le(file_ + 32);
    if (file_size > actual_size_) {
      add(c::kFileTruncated, actual_size_,
          "truncated: file_size says " + to_string(file_size) + " bytes, the file has " + to_string(actual_size_));
      return false;
    }
    if (file_size < actual_size_)
      add(c::kTrailingBytes, file_size,
          to_string(actual_size_ - file_size) + " bytes after file_size (" + to_string(file_size) + ")");
    end_ = file_size;

    table_offset_ = load_u64le(file_ + 40);
    chunk_count_ = load_u32le(file_ + 48);
    if (chunk_count_ == 0 || chunk_count_ > kMaxChunks) {
      add(c::kChunkCount, 48, "chunk_count is " + to_string(chunk_count_) + ", expected 1..65536");
      return false;
    }
    if (table_offset_ < kHeaderBytes || table_offset_ % 8 != 0) {
      add(c::kTableOffset, 40, "table_offset is " + to_string(table_offset_) + ": must be >= 64 and a multiple of 8");
      return false;
    }
    const auto table_end = checked_add(table_offset_, kEntryBytes * chunk_count_);
    if (!table_end || *table_end != end_) {
      add(c::kTableEnd, 40,
          "table_offset " + to_string(table_offset_) + " + 40 * chunk_count " + to_string(chunk_count_) +
              (table_end ? " = " + to_string(*table_end) : " overflows") + ", file_size is " + to_string(end_));
      return false;
    }
    const uint32_t table_crc = load_u32le(file_ + 52);
    const uint32_t computed = crc32c(file_ + table_offset_, size_t(kEntryBytes * chunk_count_));
    if (table_crc != computed) {
      add(c::kTableCrc, 52, "table_crc is " + hex32(table_crc) + ", the chunk table gives " + hex32(computed));
      return false;
    }
    return true;
  }

  // ---- pass 2: chunk table
  // crcs: each chunk's CRC-32C (chunk_crcs), or nullptr to leave the CRCs unchecked.
  bool check_table(const std::vector<uint32_t>* crcs, std::vector<Entry>& entries) {
    entries.assign(chunk_count_, Entry{});
    uint64_t expected = kHeaderBytes;  // where the next chunk must start
    bool layout_known = true;
    std::map<std::array<uint8_t, 4>, int> seen;
    for (uint32_t i = 0; i < chunk_count_; ++i) {
      Entry& e = entries[i];
      const uint8_t* p = file_ + table_offset_ + kEntryBytes * i;
      e.entry_offset = table_offset_ + kEntryBytes * i;
      std::memcpy(e.type.data(), p, 4);
      e.kind = kind_of(p);
      e.coding = p[4];
      e.crc = load_u32le(p + 8);
      e.offset = load_u64le(p + 16);
      e.stored = load_u64le(p + 24);
      e.raw = load_u64le(p + 32);
      const std::string label = "chunk " + to_string(i) + " '" + e.name() + "'";

      if (!(is_letter(p[0]) && is_letter(p[1]) && is_letter(p[2]) && is_letter(p[3])))
        add(c::kChunkTypeLetters, e.entry_offset, label + ": type is not four ASCII letters");
      if (e.coding > 1) add(c::kChunkCoding, e.entry_offset + 4, label + ": coding is " + to_string(e.coding));
      if (p[5] | p[6] | p[7]) add(c::kChunkEntryReserved, e.entry_offset + 5, label + ": reserved bytes 5..7 are not 0");
      if (load_u32le(p + 12)) add(c::kChunkEntryReserved, e.entry_offset + 12, label + ": reserved field at 12 is not 0");
      if (e.coding == 0 && e.raw != e.stored)
        add(c::kRawLengthUncoded, e.entry_offset + 32,
            label + ": coding none but raw_length " + to_string(e.raw) + " != stored_length " + to_string(e.stored));
      if (e.coding == 1 && e.raw == 0) add(c::kZstdEmpty, e.entry_offset + 32, label + ": zstd coding with raw_length 0");

      // Layout (section 2): each chunk at align8(end of the previous one), nothing in between.
      if (e.offset % 8 != 0) {
        add(c::kChunkMisaligned, e.entry_offset + 16, label + ": offset " + to_string(e.offset) + " is not a multiple of 8");
      }
      if (!range_within(e.offset, e.stored, table_offset_)) {
        add(c::kChunkOutOfBounds, e.entry_offset + 24,
            label + ": bytes [" + to_string(e.offset) + ", +" + to_string(e.stored) +
                ") run past the chunk table at " + to_string(table_offset_));
        layout_known = false;
        continue;
      }
      e.in_bounds = e.offset % 8 == 0 && e.offset >= kHeaderBytes;
      if (e.offset < kHeaderBytes || (layout_known && e.offset < expected))
        add(c::kChunkOverlap, e.entry_offset + 16,
            label + ": offset " + to_string(e.offset) + " is before the end of the previous data (" +
                to_string(layout_known ? expected : kHeaderBytes) + ")");
      else if (layout_known && e.offset > expected)
        add(c::kChunkGap, e.entry_offset + 16,
            label + ": offset " + to_string(e.offset) + ", expected " + to_string(expected) +
                " (align8 of the previous end: no gaps)");
      const uint64_t end = e.offset + e.stored;
      expected = align_up(end, 8);
      // Padding up to the next 8-byte boundary (which is inside the table region bound).
      for (uint64_t b = end; b < expected && b < table_offset_; ++b)
        if (file_[b] != 0) {
          add(c::kChunkPadding, b, label + ": padding byte at " + to_string(b) + " is " + to_string(file_[b]));
          break;
        }
      if (e.in_bounds && crcs) {
        const uint32_t crc = (*crcs)[i];
        if (crc != e.crc)
          add(c::kChunkCrc, e.entry_offset + 8,
              label + ": crc is " + hex32(e.crc) + ", its " + to_string(e.stored) + " stored bytes give " + hex32(crc));
      }

      const bool critical = (p[0] & 0x20) == 0;
      if (e.kind == Kind::kUnknown) {
        if (critical)
          add(c::kUnknownCritical, e.entry_offset, label + ": unsupported critical chunk");
        else
          add(c::kUnknownAncillary, e.entry_offset, label + ": unknown ancillary chunk, skipped");
      }
      if (critical || e.kind == Kind::kMeta || e.kind == Kind::kPrxy) {
        if (++seen[e.type] > 1) add(c::kDuplicateChunk, e.entry_offset, label + ": type appears more than once");
      }
    }
    if (layout_known && table_offset_ != expected)
      add(c::kChunkGap, 40,
          "chunk table at " + to_string(table_offset_) + ", expected " + to_string(expected) +
              " (align8 of the last chunk's end)");
    return !has_fatal();
  }

  // The CRC-32C of every chunk whose stored bytes the table pass checks (in bounds, aligned,
  // after the header), summed in pieces of 4 MiB on `threads` threads and joined.
  std::vector<uint32_t> chunk_crcs(int threads) const {
    constexpr uint64_t kPiece = uint64_t(4) << 20;
    struct Piece {
      uint32_t chunk;
      uint64_t begin, length;
      uint32_t crc = 0;
    };
    std::vector<Piece> pieces;
    for (uint32_t i = 0; i < chunk_count_; ++i) {
      const uint8_t* p = file_ + table_offset_ + kEntryBytes * i;
      const uint64_t offset = load_u64le(p + 16), stored = load_u64le(p + 24);
      if (!range_within(offset, stored, table_offset_) || offset % 8 != 0 || offset < kHeaderBytes) continue;
      for (uint64_t b = 0; b == 0 || b < stored; b += kPiece) pieces.push_back({i, offset + b, std::min(kPiece, stored - b)});
    }
    parallel_for(0, int64_t(pieces.size()),
                 [&](int64_t k) { pieces[size_t(k)].crc = crc32c(file_ + pieces[size_t(k)].begin, size_t(pieces[size_t(k)].length)); },
                 threads);
    std::vector<uint32_t> crcs(chunk_count_, 0);
    std::vector<bool> started(chunk_count_, false);
    for (const Piece& piece : pieces) {
      uint32_t& c = crcs[piece.chunk];
      c = started[piece.chunk] ? crc32c_combine(c, piece.crc, piece.length) : piece.crc;
      started[piece.chunk] = true;
    }
    return crcs;
  }

  const Entry* find(Kind kind) const {
    for (const Entry& e : entries_)
      if (e.kind == kind) return &e;  // a duplicate is reported; the first is checked
    return nullptr;
  }

  // A chunk's content on its way: admitted (the limits, the frame header, the allocation and
  // the decoded-bytes count, in the order of the passes), then decoded, maybe on another thread.
  struct Pending {
    const Entry* entry = nullptr;
    std::optional<std::span<const uint8_t>> in_place;
    PageBuffer buf;  // zstd: raw_length bytes to decode into
  };

  // The chunk's content: in place when stored as is, decoded (within the limits) for zstd.
  std::optional<std::span<const uint8_t>> content(const Entry& e) {
    Pending p = admit(e);
    return decode(p);
  }

  std::optional<std::span<const uint8_t>> decode(Pending& p) {
    if (p.in_place || !p.buf.data()) return p.in_place;
    const Entry& e = *p.entry;
    const uint8_t* src = file_ + e.offset;
    PageBuffer& buf = p.buf;
    const DecodeResult r = decode_zstd_exact(src, size_t(e.stored), buf.data(), e.raw, kZstdWindowLogMax);
    switch (r.outcome) {
      case DecodeOutcome::kOk: break;
      case DecodeOutcome::kCorrupt:
        add(c::kZstdCorrupt, e.offset, "chunk '" + e.name() + "': zstd frame does not decode: " + r.detail);
        return std::nullopt;
      case DecodeOutcome::kTooLong:
        add(c::kZstdLength, e.offset, "chunk '" + e.name() + "': zstd frame decodes to more than raw_length " + to_string(e.raw));
        return std::nullopt;
      case DecodeOutcome::kTooShort:
        add(c::kZstdLength, e.offset,
            "chunk '" + e.name() + "': zstd frame decodes to " + to_string(r.produced) + " bytes, raw_length is " +
                to_string(e.raw));
        return std::nullopt;
      case DecodeOutcome::kTrailing:
        add(c::kZstdTrailing, e.offset + r.consumed,
            "chunk '" + e.name() + "': " + to_string(e.stored - r.consumed) + " bytes after the zstd frame");
        return std::nullopt;
    }
    std::lock_guard<std::mutex> lock(buffers_mutex_);
    decoded_buffers_.push_back(std::move(buf));
    return std::span<const uint8_t>(decoded_buffers_.back().data(), size_t(e.raw));
  }

  // stream: when not null, a frame with no declared content size is admitted for streaming
  // (ZstdExactReader) instead of a buffer, and *stream says so.
  Pending admit(const Entry& e, bool* stream = nullptr) {
    Pending p;
    p.entry = &e;
    if (!e.in_bounds || e.coding > 1) return p;
    const uint8_t* src = file_ + e.offset;
    if (e.coding == 0) {
      if (e.raw != e.stored) return p;
      p.in_place = std::span<const uint8_t>(src, size_t(e.stored));
      return p;
    }
    if (e.raw == 0) return p;
    if (e.raw > limits_.max_chunk_bytes || e.raw > limits_.max_memory_bytes - std::min(decoded_, limits_.max_memory_bytes)) {
      add(c::kChunkLimit, e.entry_offset + 32,
          "chunk '" + e.name() + "': raw_length " + to_string(e.raw) + " exceeds the limits (" +
              to_string(limits_.max_chunk_bytes) + " per chunk, " + to_string(limits_.max_memory_bytes) +
              " in all): contents not checked");
      return p;
    }
    if (e.stored < 4 || load_u32le(src) != kZstdMagic) {
      const bool skippable = e.stored >= 4 && (load_u32le(src) & 0xFFFFFFF0u) == 0x184D2A50u;
      add(c::kZstdNotAFrame, e.offset,
          "chunk '" + e.name() + "': stored bytes " +
              (skippable ? std::string("start with a skippable frame") : std::string("do not start with a zstd frame")));
      return p;
    }
    const unsigned long long declared = ZSTD_getFrameContentSize(src, size_t(e.stored));
    if (declared == ZSTD_CONTENTSIZE_ERROR) {
      add(c::kZstdCorrupt, e.offset, "chunk '" + e.name() + "': zstd frame header is invalid");
      return p;
    }
    if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != e.raw) {
      add(c::kZstdContentSize, e.offset,
          "chunk '" + e.name() + "': zstd frame declares " + to_string(declared) + " bytes, raw_length is " +
              to_string(e.raw));
      return p;
    }
    if (stream && declared == ZSTD_CONTENTSIZE_UNKNOWN) {
      // Streamed (the units' pass): counted as held, decoded piecewise into a small buffer.
      decoded_ += e.raw;
      *stream = true;
      return p;
    }
    PageBuffer buf(size_t(e.raw));
    if (!buf.data()) {
      add(c::kChunkLimit, e.entry_offset + 32, "chunk '" + e.name() + "': cannot allocate " + to_string(e.raw) + " bytes");
      return p;
    }
    decoded_ += e.raw;
    p.buf = std::move(buf);
    return p;
  }

  // ---- pass 3: each chunk's contents
  void check_contents() {
    const Entry* fdsc = find(Kind::kFdsc);
    const Entry* uidx = find(Kind::kUidx);
    const Entry* udat = find(Kind::kUdat);
    const Entry* ctab = find(Kind::kCtab);
    const Entry* pmsh = find(Kind::kPmsh);
    const Entry* meta = find(Kind::kMeta);
    const Entry* prxy = find(Kind::kPrxy);
    const Entry* ufrm = find(Kind::kUfrm);
    const auto missing = [&](const char* name) {
      add(c::kMissingChunk, 48, std::string("required chunk '") + name + "' is absent");
    };
    if (!fdsc) missing("FDSC");
    if (!uidx) missing("UIDX");
    if (!udat) missing("UDAT");
    if (!pmsh && !mesh_omitted_) missing("PMSH");
    if (pmsh && mesh_omitted_)
      add(c::kMeshOmittedPresent, pmsh->entry_offset,
          "chunk 'PMSH' present although required feature bit 1 says the generated mesh is omitted");
    if (framed_units_ && !ufrm)
      add(c::kUnitFrames, 16, "required feature bit 0 (framed unit data) is set but there is no 'UFRM' chunk");
    if (!framed_units_ && ufrm)
      add(c::kUnitFrames, ufrm->entry_offset, "chunk 'UFRM' present although required feature bit 0 is not set");

    Description d;
    if (fdsc) check_description(*fdsc, d);
    if (d.present && d.vq <= 1) {
      if (d.vq == 1 && !ctab) missing("CTAB");
      if (d.vq == 0 && ctab) add(c::kUnexpectedColourTables, ctab->entry_offset, "chunk 'CTAB' present although vq = 0");
    }
    if (mesh_omitted_ && d.present && d.kind == 1)
      add(c::kMeshOmittedExplicit, 16,
          "required feature bit 1 (generated mesh omitted) with positional_kind 1: an explicit mesh must be stored");
    if (meta) check_metadata(*meta);
    // The meshes (Draco decoding, the closure and star-shape checks) run beside the tables and
    // units when there are threads: admitted here in order, their issues merged in order.
    const size_t cap = limits_.max_issues_per_code;
    IssueBuffer mesh_issues(cap), proxy_issues(cap), rest_issues(cap);
    Pending mesh_bytes, proxy_bytes;
    const bool with_mesh = pmsh && d.present;
    if (with_mesh) {
      SinkScope scope(&mesh_issues);
      mesh_bytes = admit(*pmsh);
    }
    if (prxy) {
      SinkScope scope(&proxy_issues);
      proxy_bytes = admit(*prxy);
    }
    std::thread sphere_thread, mesh_thread;
    std::exception_ptr mesh_error;
    const auto meshes = [&] {
      try {
        if (with_mesh) {
          SinkScope scope(&mesh_issues);
          check_mesh(*pmsh, d, mesh_bytes);
        }
        if (prxy) {
          SinkScope scope(&proxy_issues);
          check_proxy(*prxy, proxy_bytes);
        }
      } catch (...) {
        mesh_error = std::current_exception();
      }
    };
    // On threads the meshes start once UDAT's decoding, the longest piece of work, is under way
    // (check_tables_and_units calls start_beside_units), so that it does not wait for a core
    // behind them. The generated sphere PMSH is compared with is built beside the Draco
    // decoding; within the limits FDSC passed (usable: vertex_count is the sphere's and within
    // max_vertices).
    const bool beside = threads_ > 1 && d.usable && (with_mesh || prxy);
    std::function<void()> start = [&] {
      if (with_mesh && d.generated_valid) {
        sphere_.emplace();
        sphere_thread = std::thread([this, &d] {
          try {
            sphere_->vertices.emplace(positional_sphere_vertices(PositionalBase(d.base), d.level));
          } catch (...) {
            sphere_->error = std::current_exception();
          }
        });
        sphere_->thread = &sphere_thread;
      }
      mesh_thread = std::thread(meshes);
    };
    if (beside)
      beside_units_ = &start;
    else
      meshes();
    std::exception_ptr rest_error;
    if (d.usable) {
      try {
        SinkScope scope(&rest_issues);
        check_tables_and_units(fdsc, d, uidx, udat, ctab, ufrm);
      } catch (...) {
        rest_error = std::current_exception();
      }
    }
    start_beside_units();  // when check_tables_and_units did not (it threw)
    if (mesh_thread.joinable()) mesh_thread.join();
    if (sphere_thread.joinable()) sphere_thread.join();
    sphere_.reset();
    if (mesh_error) std::rethrow_exception(mesh_error);
    if (rest_error) std::rethrow_exception(rest_error);
    replay(mesh_issues);
    replay(proxy_issues);
    replay(rest_issues);
  }

  void check_tables_and_units(const Entry* fdsc, const Description& d, const Entry* uidx, const Entry* udat,
                              const Entry* ctab, const Entry* ufrm) {
    // UDAT's decoding (the longest piece of work) starts before the colour tables are decoded
    // and checked: the chunks are admitted in the passes' order (CTAB, UIDX, UDAT: the memory
    // limit counts them so), and CTAB's issues are merged before the others.
    const size_t cap = limits_.max_issues_per_code;
    IssueBuffer table_issues(cap), later_issues(cap);
    check_tables_and_units(fdsc, d, uidx, udat, ctab, ufrm, table_issues, later_issues);
    replay(table_issues);
    replay(later_issues);
  }
  void check_tables_and_units(const Entry* fdsc, const Description& d, const Entry* uidx, const Entry* udat,
                              const Entry* ctab, const Entry* ufrm, IssueBuffer& table_issues,
                              IssueBuffer& later_issues) {
    const bool with_tables = d.vq && ctab;
    Pending table_bytes;
    if (with_tables) {
      SinkScope scope(&table_issues);
      table_bytes = admit(*ctab);
    }
    SinkScope scope(&later_issues);
    IndexSummary index;
    std::optional<std::span<const uint8_t>> index_bytes;
    if (uidx) index_bytes = content(*uidx);
    if (index_bytes) index = check_index(*uidx, *index_bytes, d, udat);
    std::optional<UnitData> unit_data;
    if (index.usable && udat && !framed_units_) unit_data.emplace(admit_unit_data(*udat));
    start_beside_units();
    std::vector<int> table_entries;  // per group; 0 = unusable table
    uint64_t colour_bytes = 0;
    bool tables_ok = !d.vq;
    if (with_tables) {
      SinkScope tables(&table_issues);
      tables_ok = check_colour_tables(*ctab, table_bytes, d, table_entries, colour_bytes);
    }
    if (index.usable && udat) check_unit_data(*udat, ufrm, *index_bytes, d, table_entries, unit_data);
    if (index.usable && fdsc) cross_check(*fdsc, d, index, udat, tables_ok, colour_bytes);
  }

  // Unframed UDAT, admitted: in place or decoded whole (p), or streamed (stream: its decoding
  // already under way).
  struct StreamedUnits {
    StreamedUnits(const uint8_t* src, size_t n, uint64_t raw, size_t block, bool threaded)
        : reader(src, n, raw, kZstdWindowLogMax),
          stream(block, [this](uint8_t* out, size_t k) { return reader.read(out, k); }, threaded) {}
    ZstdExactReader reader;
    UnitStream stream;  // after reader: it stops reading from it before reader is destroyed
  };
  struct UnitData {
    Pending p;
    std::unique_ptr<StreamedUnits> stream;
  };
  UnitData admit_unit_data(const Entry& e) {
    UnitData u;
    bool stream = false;
    u.p = admit(e, &stream);
    if (stream)
      u.stream = std::make_unique<StreamedUnits>(file_ + e.offset, size_t(e.stored), e.raw, unit_block(), threads_ > 1);
    return u;
  }
  size_t unit_block() const { return size_t(std::max<uint64_t>(limits_.unit_block_bytes, kMinUnitBlock)); }

  struct FramePlan {
    std::span<const uint8_t> ufrm;  // UFRM's content
    uint64_t per = 0, frames = 0;
    std::vector<uint64_t> starts;   // stored offsets, and UDAT's stored_length last
  };

  // Framed unit data (spec/slf.md section 8.1): UFRM checked, then (check_frame) every frame's
  // CRC, and its bytes decoded (zstd) or taken in place (none) at its first unit's data_offset.
  // The index is usable (check_index), so every frame's raw range is known.
  std::optional<FramePlan> plan_frames(const Entry& e, const Entry& f_entry, std::span<const uint8_t> index,
                                       const Description& d) {
    auto fb = content(f_entry);
    if (!fb || !e.in_bounds || e.coding > 1) return std::nullopt;
    const std::span<const uint8_t> b = *fb;
    const auto bad = [&](uint64_t rel, const std::string& m) {
      add(c::kUnitFrames, at(f_entry, rel), "UFRM: " + m);
      return std::nullopt;
    };
    if (b.size() < 8) return bad(0, "raw_length " + to_string(b.size()) + " is shorter than the 8-byte head");
    const uint64_t per = load_u32le(b.data());
    if (load_u32le(b.data() + 4)) return bad(4, "reserved field at byte 4 is not 0");
    if (per < 1 || per > d.units)
      return bad(0, "units_per_frame is " + to_string(per) + ", expected 1.." + to_string(d.units));
    const uint64_t frames = (d.units + per - 1) / per;
    if (b.size() != 8 + 16 * frames)
      return bad(0, "raw_length is " + to_string(b.size()) + ", " + to_string(frames) + " frames need " +
                        to_string(8 + 16 * frames));
    std::vector<uint64_t> starts(size_t(frames) + 1);
    for (uint64_t f = 0; f < frames; ++f) {
      const uint8_t* r = b.data() + 8 + 16 * f;
      starts[size_t(f)] = load_u64le(r);
      if (load_u32le(r + 12)) return bad(8 + 16 * f + 12, "frame " + to_string(f) + ": reserved field is not 0");
      if ((f == 0 && starts[0] != 0) || (f > 0 && starts[size_t(f)] <= starts[size_t(f - 1)]) ||
          starts[size_t(f)] >= e.stored)
        return bad(8 + 16 * f, "frame " + to_string(f) + ": stored_offset " + to_string(starts[size_t(f)]) +
                                   " (offsets start at 0, increase and stay below UDAT's stored_length " +
                                   to_string(e.stored) + ")");
    }
    starts[size_t(frames)] = e.stored;
    if (e.coding == 1) {
      if (e.raw > limits_.max_chunk_bytes || e.raw > limits_.max_memory_bytes - std::min(decoded_, limits_.max_memory_bytes)) {
        add(c::kChunkLimit, e.entry_offset + 32, "chunk 'UDAT': raw_length " + to_string(e.raw) + " exceeds the limits: contents not checked");
        return std::nullopt;
      }
      decoded_ += e.raw;  // counted as held; decoded frame by frame into a small buffer
    }
    // Without coding a frame's stored range is its raw range: placement first, then CRCs.
    for (uint64_t f = 0; e.coding == 0 && f < frames; ++f) {
      const uint64_t raw_begin = load_u64le(index.data() + 16 * (f * per));
      if (starts[size_t(f)] != raw_begin)
        return bad(8 + 16 * f, "frame " + to_string(f) + ": stored_offset " + to_string(starts[size_t(f)]) +
                                   ", without coding it must be unit " + to_string(f * per) + "'s data_offset " +
                                   to_string(raw_begin));
    }
    return FramePlan{b, per, frames, std::move(starts)};
  }

  // Where a zstd frame's raw bytes go: into `direct` when they belong at unit data offset
  // direct_at and fit in direct_cap bytes (the stream's block: no copy), else into *buffer.
  struct FrameOut {
    std::vector<uint8_t>* buffer = nullptr;
    uint8_t* direct = nullptr;
    size_t direct_cap = 0;
    uint64_t direct_at = 0;
    size_t direct_length = 0;  // bytes decoded into direct
    uint64_t raw_begin = 0;    // where the frame's bytes belong in the unit data
  };
  // Frame f's CRC and (zstd) decoding into *out; false when it fails.
  bool check_frame(const Entry& e, const FramePlan& plan, std::span<const uint8_t> index, const Description& d,
                   uint64_t f, FrameOut* out) {
    const uint8_t* src = file_ + e.offset + plan.starts[size_t(f)];
    const uint64_t n = plan.starts[size_t(f) + 1] - plan.starts[size_t(f)];
    const auto label = [&] { return "'UDAT' frame " + to_string(f); };
    const uint64_t first = f * plan.per, next = first + plan.per;
    const uint64_t raw_begin = load_u64le(index.data() + 16 * first);
    const uint64_t raw_end = next < d.units ? load_u64le(index.data() + 16 * next) : e.raw;
    const uint32_t crc = crc32c(src, size_t(n));
    const uint32_t stored_crc = load_u32le(plan.ufrm.data() + 8 + 16 * f + 8);
    if (crc != stored_crc) {
      add(c::kUnitFrameCrc, e.offset + plan.starts[size_t(f)],
          label() + ": UFRM says crc " + hex32(stored_crc) + ", its " + to_string(n) + " stored bytes give " + hex32(crc));
      return false;
    }
    if (e.coding == 0) return true;
    if (raw_end < raw_begin || raw_end > e.raw) return false;  // reported by check_index
    const uint64_t raw_n = raw_end - raw_begin;
    out->raw_begin = raw_begin;
    uint8_t* dst;
    if (out->direct && raw_begin == out->direct_at && raw_n <= out->direct_cap) {
      dst = out->direct;
      out->direct_length = size_t(raw_n);
    } else {
      out->buffer->resize(size_t(raw_n));
      dst = out->buffer->data();
    }
    const DecodeResult r = decode_zstd_exact(src, size_t(n), dst, raw_n, kZstdWindowLogMax);
    if (r.outcome != DecodeOutcome::kOk) {
      const uint64_t where = e.offset + plan.starts[size_t(f)];
      const std::string m = label() + ": does not decode to its " + to_string(raw_end - raw_begin) + " bytes (units " +
                            to_string(first) + ".." + to_string(std::min(next, d.units) - 1) + ")" +
                            (r.detail.empty() ? std::string() : ": " + r.detail);
      if (r.outcome == DecodeOutcome::kCorrupt)
        add(c::kZstdCorrupt, where, m);
      else if (r.outcome == DecodeOutcome::kTrailing)
        add(c::kZstdTrailing, where, m + " (bytes after the frame)");
      else
        add(c::kZstdLength, where, m + " (wrong length)");
      return false;
    }
    return true;
  }

  // UDAT's units (section 8). Uncompressed data is checked in place (split between the
  // threads); zstd data is streamed through UnitStream, decoded by a thread of its own while
  // the units are checked. The passes' order of issues is kept: the decoding's own issues first
  // (in the order of its frames), and the units' only when all of the data decoded.
  void check_unit_data(const Entry& e, const Entry* ufrm, std::span<const uint8_t> index, const Description& d,
                       const std::vector<int>& table_entries, std::optional<UnitData>& admitted) {
    if (!framed_units_) {
      if (!admitted->stream) {
        if (auto data = decode(admitted->p)) check_units_in_place(e, *data, index, d, table_entries);
        return;
      }
      IssueBuffer units(limits_.max_issues_per_code);
      stream_units(e, admitted->stream->stream, index, d, table_entries, units);
      const DecodeResult& r = admitted->stream->reader.result();
      if (r.outcome == DecodeOutcome::kOk)
        replay(units);
      else
        report_decode(e, r);
      return;
    }
    if (!ufrm) return;
    std::optional<FramePlan> plan = plan_frames(e, *ufrm, index, d);
    if (!plan) return;
    if (e.coding == 0) {
      bool ok = true;
      for (uint64_t f = 0; f < plan->frames; ++f) ok = check_frame(e, *plan, index, d, f, nullptr) && ok;
      if (ok) check_units_in_place(e, std::span<const uint8_t>(file_ + e.offset, size_t(e.stored)), index, d, table_entries);
      return;
    }
    // Frames in order into the stream: zeros before the first frame's raw_begin (none in a
    // valid file), then each frame's bytes; after a failed frame nothing more is streamed, but
    // every later frame is still checked, as the sequential pass does.
    IssueBuffer frame_issues(limits_.max_issues_per_code), units(limits_.max_issues_per_code);
    std::vector<uint8_t> frame;
    uint64_t next_frame = 0, pos = 0, frame_begin = 0, frame_used = 0, gap = 0;
    bool ok = true;
    const auto fill = [&](uint8_t* out, size_t n) -> size_t {
      SinkScope scope(&frame_issues);
      for (;;) {
        if (ok && gap > 0) {  // before the first frame's raw_begin (none in a valid file): zeros
          const size_t k = size_t(std::min<uint64_t>(n, gap));
          std::memset(out, 0, k);
          gap -= k;
          pos += k;
          return k;
        }
        if (ok && frame_used < frame.size()) {
          const size_t k = std::min<size_t>(n, frame.size() - size_t(frame_used));
          std::memcpy(out, frame.data() + frame_used, k);
          frame_used += k;
          pos += k;
          return k;
        }
        if (next_frame == plan->frames) return 0;
        frame_used = 0;
        frame.clear();
        FrameOut o;
        o.buffer = &frame;
        if (ok) {  // straight into the block when the frame follows on and fits
          o.direct = out;
          o.direct_cap = n;
          o.direct_at = pos;
        }
        if (!check_frame(e, *plan, index, d, next_frame++, &o)) ok = false;
        if (!ok) {
          frame.clear();
          continue;
        }
        if (o.direct_length > 0) {
          pos += o.direct_length;
          return o.direct_length;
        }
        frame_begin = o.raw_begin;
        if (frame_begin > pos) gap = frame_begin - pos;
      }
    };
    UnitStream stream(unit_block(), fill, threads_ > 1);
    stream_units(e, stream, index, d, table_entries, units);
    replay(frame_issues);
    if (ok) replay(units);
  }

  void report_decode(const Entry& e, const DecodeResult& r) {
    switch (r.outcome) {
      case DecodeOutcome::kOk: break;
      case DecodeOutcome::kCorrupt:
        add(c::kZstdCorrupt, e.offset, "chunk '" + e.name() + "': zstd frame does not decode: " + r.detail);
        break;
      case DecodeOutcome::kTooLong:
        add(c::kZstdLength, e.offset, "chunk '" + e.name() + "': zstd frame decodes to more than raw_length " + to_string(e.raw));
        break;
      case DecodeOutcome::kTooShort:
        add(c::kZstdLength, e.offset,
            "chunk '" + e.name() + "': zstd frame decodes to " + to_string(r.produced) + " bytes, raw_length is " +
                to_string(e.raw));
        break;
      case DecodeOutcome::kTrailing:
        add(c::kZstdTrailing, e.offset + r.consumed,
            "chunk '" + e.name() + "': " + to_string(e.stored - r.consumed) + " bytes after the zstd frame");
        break;
    }
  }

  // The units read from a stream of the unit data's raw_length bytes; their issues into `units`.
  void stream_units(const Entry& e, UnitStream& stream, std::span<const uint8_t> index, const Description& d,
                    const std::vector<int>& table_entries, IssueBuffer& units) {
    {
      SinkScope scope(&units);
      check_units(e, e.raw, index, d, table_entries,
                  [&](uint64_t off, size_t n) { return stream.get(off, n); }, 0, d.units, 0);
    }
    stream.finish();
  }

  // Data in place: the units in `threads_` contiguous ranges at once, each range's issues
  // apart, merged in unit order.
  void check_units_in_place(const Entry& e, std::span<const uint8_t> data, std::span<const uint8_t> index,
                            const Description& d, const std::vector<int>& table_entries) {
    const auto bytes = [&](uint64_t off, size_t) { return data.data() + off; };
    const uint64_t parts = std::min<uint64_t>(uint64_t(threads_), d.units / 128 + 1);
    if (parts <= 1) {
      check_units(e, data.size(), index, d, table_entries, bytes, 0, d.units, 0);
      return;
    }
    const uint64_t b = d.vq ? 1 : d.channels;
    std::vector<uint64_t> begin(size_t(parts) + 1), offset(size_t(parts) + 1);
    uint64_t running = 0;
    for (uint64_t k = 0, u = 0; k <= parts; ++k) {
      const uint64_t until = d.units * k / parts;
      for (; u < until; ++u) {
        const uint8_t* r = index.data() + 16 * u;
        running += 256 + 10 * uint64_t(load_u16le(r + 12)) + uint64_t(load_u32le(r + 8)) * b;
      }
      begin[size_t(k)] = until;
      offset[size_t(k)] = running;
    }
    std::vector<IssueBuffer> issues(size_t(parts), IssueBuffer(limits_.max_issues_per_code));
    std::vector<std::thread> workers;
    std::vector<std::exception_ptr> errors(static_cast<size_t>(parts));
    for (uint64_t k = 1; k < parts; ++k)
      workers.emplace_back([&, k] {
        try {
          SinkScope scope(&issues[size_t(k)]);
          check_units(e, data.size(), index, d, table_entries, bytes, begin[size_t(k)], begin[size_t(k) + 1],
                      offset[size_t(k)]);
        } catch (...) {
          errors[size_t(k)] = std::current_exception();
        }
      });
    try {
      SinkScope scope(&issues[0]);
      check_units(e, data.size(), index, d, table_entries, bytes, 0, begin[1], 0);
    } catch (...) {
      errors[0] = std::current_exception();
    }
    for (std::thread& t : workers) t.join();
    for (std::exception_ptr& x : errors)
      if (x) std::rethrow_exception(x);
    for (IssueBuffer& b : issues) replay(b);
  }

  void check_description(const Entry& e, Description& d) {
    namespace f = fdsc;
    auto bytes = content(e);
    if (!bytes) return;
    const uint64_t n = bytes->size();
    if (n < f::kSize || (version_minor_ == 0 && n != f::kSize)) {
      add(c::kFdscLength, e.entry_offset + 32,
          "FDSC raw_length is " + to_string(n) + ", expected " + to_string(f::kSize) + (version_minor_ ? " or more" : ""));
      if (n < f::kSize) return;
    }
    const uint8_t* b = bytes->data();
    d.present = true;
    d.kind = b[f::kPositionalKind];
    d.base = b[f::kPositionalBase];
    d.level = b[f::kPositionalLevel];
    d.dir_level = b[f::kDirectionalLevel];
    d.group_size = b[f::kGroupSize];
    d.vq = b[f::kVq];
    d.channels = b[f::kChannels];
    bool ok = true;
    const auto field = [&](CataloguedCode code, uint64_t rel, bool good, const std::string& msg) {
      if (!good) {
        add(code, at(e, rel), where(e, rel) + ": " + msg);
        ok = false;
      }
    };
    field(c::kPositionalKind, f::kPositionalKind, d.kind <= 1, "positional_kind is " + to_string(d.kind) + ", expected 0 or 1");
    field(c::kPositionalBase, f::kPositionalBase, d.kind == 0 ? d.base <= 2 : d.base == 0,
          "positional_base is " + to_string(d.base) + (d.kind == 0 ? ", expected 0..2" : ", expected 0 for an explicit mesh"));
    field(c::kPositionalLevel, f::kPositionalLevel, d.kind == 0 ? d.level <= kMaxPositionalLevel : d.level == 0,
          "positional_level is " + to_string(d.level) + (d.kind == 0 ? ", expected 0..10" : ", expected 0 for an explicit mesh"));
    d.generated_valid = d.kind == 0 && d.base <= 2 && d.level <= kMaxPositionalLevel;
    field(c::kDirectionalLevel, f::kDirectionalLevel, d.dir_level <= 8, "directional_level is " + to_string(d.dir_level) + ", expected 0..8");
    field(c::kDirectionalMap, f::kDirectionalMap, b[f::kDirectionalMap] <= 1,
          "directional_map is " + to_string(b[f::kDirectionalMap]) + ", expected 0 or 1");
    field(c::kUnitPlacement, f::kUnitPlacement, b[f::kUnitPlacement] == 0,
          "unit_placement is " + to_string(b[f::kUnitPlacement]) + ", expected 0");
    field(c::kGroupSize, f::kGroupSize, d.group_size >= 1 && d.group_size <= 8, "group_size is " + to_string(d.group_size) + ", expected 1..8");
    field(c::kVqFlag, f::kVq, d.vq <= 1, "vq is " + to_string(d.vq) + ", expected 0 or 1");
    field(c::kChannels, f::kChannels, d.channels == 3 || d.channels == 4, "channels is " + to_string(d.channels) + ", expected 3 or 4");
    field(c::kColourSpace, f::kColourSpace, b[f::kColourSpace] <= 1,
          "colour_space is " + to_string(b[f::kColourSpace]) + ", expected 0 or 1");
    if (d.channels == 3 || d.channels == 4)
      field(c::kAlphaMode, f::kAlphaMode,
            d.channels == 3 ? b[f::kAlphaMode] == 0 : (b[f::kAlphaMode] == 1 || b[f::kAlphaMode] == 2),
            "alpha_mode is " + to_string(b[f::kAlphaMode]) + (d.channels == 3 ? ", expected 0 for RGB" : ", expected 1 or 2 for RGBA"));
    for (uint64_t rel = f::kReserved0; rel < f::kReserved0End; ++rel)
      if (b[rel]) { field(c::kFdscReserved, rel, false, "reserved byte is " + to_string(b[rel])); break; }
    for (uint64_t rel = f::kReserved1; rel < f::kSize; ++rel)
      if (b[rel]) { field(c::kFdscReserved, rel, false, "reserved byte is " + to_string(b[rel])); break; }

    d.vertices = load_u64le(b + f::kVertexCount);
    d.units = load_u64le(b + f::kUnitCount);
    bool counts_ok = true;
    if (d.vertices == 0) {
      field(c::kVertexCount, f::kVertexCount, false, "vertex_count is 0");
      counts_ok = false;
    } else if (d.generated_valid) {
      const uint64_t expected = uint64_t(positional_vertex_count(PositionalBase(d.base), d.level));
      if (d.vertices != expected) {
        field(c::kVertexCount, f::kVertexCount, false,
              "vertex_count is " + to_string(d.vertices) + ", the generated sphere has " + to_string(expected));
        counts_ok = false;
      }
    }
    if (counts_ok && d.dir_level <= 8) {
      std::optional<uint64_t> expected_units;
      if (d.dir_level <= 5) {
        const uint64_t k = uint64_t(1) << (11 - 2 * d.dir_level);
        expected_units = d.vertices / k + (d.vertices % k != 0);
      } else {
        expected_units = checked_mul(d.vertices, (uint64_t(1) << (2 * (d.dir_level - 5))) / 2);
      }
      if (!expected_units || d.units != *expected_units) {
        field(c::kUnitCount, f::kUnitCount, false,
              "unit_count is " + to_string(d.units) + ", placement 0 gives " +
                  (expected_units ? to_string(*expected_units) : std::string("more than 2^64")));
        counts_ok = false;
      }
    } else {
      counts_ok = false;
    }
    if (counts_ok && (d.vertices > limits_.max_vertices || d.units > limits_.max_units)) {
      add(c::kFieldLimit, at(e, f::kVertexCount),
          where(e, f::kVertexCount) + ": vertex_count " + to_string(d.vertices) + " / unit_count " + to_string(d.units) +
              " exceed the limits (" + to_string(limits_.max_vertices) + " / " + to_string(limits_.max_units) +
              "): units not checked");
      counts_ok = false;
    }

    const auto finite_at = [&](uint64_t rel) { return std::isfinite(load_f64le(b + rel)); };
    // Bounds of spec/slf.md: every model- and world-frame distance and its square stay finite.
    constexpr double kMaxCoordinate = 1e15, kMinRadius = 1e-15;
    const auto bounded_at = [&](uint64_t rel) { return std::fabs(load_f64le(b + rel)) <= kMaxCoordinate; };
    if (!(finite_at(f::kCentre) && finite_at(f::kCentre + 8) && finite_at(f::kCentre + 16)))
      field(c::kCentre, f::kCentre, false, "centre is not finite");
    else
      field(c::kCentre, f::kCentre, bounded_at(f::kCentre) && bounded_at(f::kCentre + 8) && bounded_at(f::kCentre + 16),
            "centre has a component outside [-1e15, 1e15]");
    const double radius = load_f64le(b + f::kRadius);
    field(c::kRadius, f::kRadius, radius >= kMinRadius && radius <= kMaxCoordinate,
          "radius is " + format_double(radius) + ", expected in [1e-15, 1e15]");
    double m[16];
    bool finite = true;
    for (int i = 0; i < 16; ++i) {
      m[i] = load_f64le(b + f::world_transform_element(i / 4, i % 4));
      finite = finite && std::isfinite(m[i]);
    }
    const bool bounded = std::all_of(m, m + 16, [&](double v) { return std::fabs(v) <= kMaxCoordinate; });
    if (!finite) {
      field(c::kWorldTransform, f::kWorldTransform, false, "world_transform has a non-finite element");
    } else if (!bounded) {
      field(c::kWorldTransform, f::kWorldTransform, false, "world_transform has an element outside [-1e15, 1e15]");
    } else if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1) {
      field(c::kWorldTransform, f::world_transform_element(3, 0), false, "world_transform's last row is not 0 0 0 1 (not affine)");
    } else {
      const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                         m[2] * (m[4] * m[9] - m[5] * m[8]);
      field(c::kWorldTransform, f::kWorldTransform, std::isfinite(det) && std::fabs(det) > 1e-300,
            "world_transform's 3 x 3 block is singular");
    }
    d.alpha = load_f64le(b + f::kStatedAlpha);
    d.beta = load_f64le(b + f::kStatedBeta);
    d.ratio = load_f64le(b + f::kStatedRatio);
    d.stated_finite = std::isfinite(d.alpha) && std::isfinite(d.beta) && std::isfinite(d.ratio);
    if (!d.stated_finite) {
      const uint64_t rel = !std::isfinite(d.alpha) ? f::kStatedAlpha : !std::isfinite(d.beta) ? f::kStatedBeta : f::kStatedRatio;
      add(c::kStatedNotFinite, at(e, rel), where(e, rel) + ": a stated figure is not finite");
    }
    d.coefficient_total = load_u64le(b + f::kCoefficientTotal);
    d.nonnull_total = load_u64le(b + f::kNonnullTotal);
    d.usable = counts_ok && d.dir_level <= 8 && d.group_size >= 1 && d.group_size <= 8 && d.vq <= 1 &&
               (d.channels == 3 || d.channels == 4);
    (void)ok;
  }

  uint64_t group_count(const Description& d) const { return d.units / d.group_size + (d.units % d.group_size != 0); }

  bool check_colour_tables(const Entry& e, Pending& admitted, const Description& d, std::vector<int>& entries,
                           uint64_t& colour_bytes) {
    auto bytes = decode(admitted);
    if (!bytes) return false;
    const uint64_t stride = 4 + 256 * uint64_t(d.channels);
    const uint64_t groups = group_count(d);
    const auto expected = checked_mul(groups, stride);
    if (!expected || bytes->size() != *expected) {
      add(c::kCtabLength, e.entry_offset + 32,
          "CTAB raw_length is " + to_string(bytes->size()) + ", " + to_string(groups) + " groups need " +
              (expected ? to_string(*expected) : std::string("more than 2^64")));
      return false;
    }
    bool ok = true;
    entries.assign(size_t(groups), 0);
    for (uint64_t j = 0; j < groups; ++j) {
      const uint64_t base = j * stride;
      const uint8_t* t = bytes->data() + base;
      const uint16_t n = load_u16le(t);
      // Built only for an issue: one per table would cost more than the checks.
      const auto label = [&] { return "colour table " + to_string(j) + " (" + where(e, base) + ")"; };
      if (n < 1 || n > 256) {
        add(c::kTableEntries, at(e, base), label() + ": entries is " + to_string(n) + ", expected 1..256");
        ok = false;
        continue;
      }
      if (load_u16le(t + 2)) add(c::kTableReserved, at(e, base + 2), label() + ": reserved field is not 0");
      const uint64_t used = uint64_t(n) * d.channels;
      for (uint64_t k = 4 + used; k < stride; ++k)
        if (t[k]) {
          add(c::kUnusedEntry, at(e, base + k),
              label() + ": unused entry " + to_string((k - 4) / d.channels) + " is not 0");
          break;
        }
      entries[size_t(j)] = n;
      colour_bytes += used;
    }
    return ok;
  }

  IndexSummary check_index(const Entry& e, std::span<const uint8_t> bytes, const Description& d, const Entry* udat) {
    IndexSummary s;
    const auto expected = checked_mul(d.units, 16);
    if (!expected || bytes.size() != *expected) {
      add(c::kUidxLength, e.entry_offset + 32,
          "UIDX raw_length is " + to_string(bytes.size()) + ", " + to_string(d.units) + " units need " +
              (expected ? to_string(*expected) : std::string("more than 2^64")));
      return s;
    }
    const uint64_t b = d.vq ? 1 : d.channels;
    uint64_t running = 0;
    for (uint64_t u = 0; u < d.units; ++u) {
      const uint8_t* r = bytes.data() + 16 * u;
      const uint64_t off = load_u64le(r);
      const uint32_t nc = load_u32le(r + 8);
      const uint16_t ns = load_u16le(r + 12);
      const auto label = [&] { return "unit record " + to_string(u); };
      if (load_u16le(r + 14)) add(c::kUnitRecordReserved, at(e, 16 * u + 14), label() + ": reserved field is not 0");
      if (nc > 16384)
        add(c::kCoefficientCount, at(e, 16 * u + 8), label() + ": coefficient_count is " + to_string(nc) + ", at most 16384");
      if (ns > 256)
        add(c::kNonnullCount, at(e, 16 * u + 12), label() + ": nonnull_subblocks is " + to_string(ns) + ", at most 256");
      if (off != running)
        add(c::kDataOffset, at(e, 16 * u),
            label() + ": data_offset is " + to_string(off) + ", the previous units end at " + to_string(running));
      running += 256 + 10 * uint64_t(ns) + uint64_t(nc) * b;  // < 2^26 * 2^20: no overflow
      s.coefficient_total += nc;
      s.nonnull_total += ns;
    }
    s.payload_total = running;
    if (udat && udat->raw != running)
      add(c::kUdatLength, udat->entry_offset + 32,
          "UDAT raw_length is " + to_string(udat->raw) + ", the unit records add up to " + to_string(running));
    s.usable = true;
    return s;
  }

  // Units [u_begin, u_end) of data_size bytes of unit data, the earlier units' payloads
  // adding up to expected_offset; bytes(off, n) gives the data [off, off + n), at
  // non-decreasing offsets, or nullptr when it ended (then the pass stops).
  template <class Bytes>
  void check_units(const Entry& e, uint64_t data_size, std::span<const uint8_t> index, const Description& d,
                   const std::vector<int>& table_entries, Bytes&& bytes, uint64_t u_begin, uint64_t u_end,
                   uint64_t expected_offset) {
    const uint64_t b = d.vq ? 1 : d.channels;
    for (uint64_t u = u_begin; u < u_end; ++u) {
      const uint8_t* r = index.data() + 16 * u;
      const uint64_t off = load_u64le(r);
      const uint32_t nc = load_u32le(r + 8);
      const uint16_t ns = load_u16le(r + 12);
      const uint64_t length = 256 + 10 * uint64_t(ns) + uint64_t(nc) * b;
      const bool placed = off == expected_offset;
      expected_offset += length;
      // A unit whose record is wrong was reported by the index pass: its bytes are unknown.
      if (nc > 16384 || ns > 256 || !placed || !range_within(off, length, data_size)) continue;
      const uint8_t* unit = bytes(off, size_t(length));
      if (!unit) return;
      const auto label = [&] { return "unit " + to_string(u); };
      const auto rel = [&](uint64_t k) { return at(e, off + k); };

      const bool all = ns == 256;
      int seen = 0;
      for (int sb = 0; sb < 256; ++sb) {
        const int tag = unit[sb];
        if (all) {
          if (tag != ((sb + 1) & 0xFF)) {
            add(c::kTagOrder, rel(sb),
                label() + " tag " + to_string(sb) + " is " + to_string(tag) + ", expected " +
                    to_string((sb + 1) & 0xFF) + " (all 256 subblocks non-null)");
            break;
          }
          continue;
        }
        if (tag == 0) continue;
        if (tag != seen + 1) {
          add(c::kTagOrder, rel(sb),
              label() + " tag " + to_string(sb) + " is " + to_string(tag) + ", expected 0 or " + to_string(seen + 1));
          seen = -1;
          break;
        }
        ++seen;
      }
      if (!all && seen >= 0 && seen != ns)
        add(c::kTagCount, rel(0), label() + ": " + to_string(seen) + " non-zero tags, nonnull_subblocks is " + to_string(ns));

      uint32_t running = 0;
      bool flags_ok = true;
      for (int slot = 0; slot < ns; ++slot) {
        const uint64_t flags = load_u64le(unit + 256 + 8 * slot);
        if (flags == 0) {
          add(c::kEmptyFlagBlock, rel(256 + 8 * slot), label() + " flag block " + to_string(slot) + " has no bit set");
          flags_ok = false;
        }
        const uint16_t o = load_u16le(unit + 256 + 8 * uint64_t(ns) + 2 * slot);
        if (o != running) {
          add(c::kSubblockOffset, rel(256 + 8 * uint64_t(ns) + 2 * slot),
              label() + " offset " + to_string(slot) + " is " + to_string(o) + ", the running popcount is " + to_string(running));
        }
        running += popcount64(flags);
      }
      if (flags_ok && running != nc)
        add(c::kStreamLength, rel(256),
            label() + ": the flag blocks mark " + to_string(running) + " coefficients, coefficient_count is " + to_string(nc));

      if (d.vq && !table_entries.empty()) {
        const int entries = table_entries[size_t(u / d.group_size)];
        if (entries == 0) continue;
        const uint8_t* stream = unit + 256 + 10 * uint64_t(ns);
        uint8_t top = 0;  // a vectorised pass first; the scan only where an index is too large
        for (uint32_t i = 0; i < nc; ++i) top = std::max(top, stream[i]);
        if (top < entries) continue;
        for (uint32_t i = 0; i < nc; ++i)
          if (stream[i] >= entries) {
            add(c::kColourIndex, rel(256 + 10 * uint64_t(ns) + i),
                label() + " stream entry " + to_string(i) + " is colour index " + to_string(stream[i]) + ", table " +
                    to_string(u / d.group_size) + " has " + to_string(entries) + " entries");
            break;
          }
      }
    }
  }

  // PMSH and prxy (sections 6 and 11) store a mesh the same way; each reports under its own codes.
  struct MeshCodes {
    CataloguedCode raw_length, draco_decode, draco_counts, limit;
    uint64_t max_vertices, max_triangles;
  };
  struct MeshPayload {
    std::vector<std::array<float, 3>> vertices;
    std::vector<std::array<uint32_t, 3>> triangles;
  };
  // File offsets of vertex i and triangle i: their record when raw, the Draco bitstream's start.
  uint64_t vertex_at(const Entry& e, bool raw, uint64_t i) const { return raw ? at(e, 24 + 12 * i) : at(e, 24); }
  uint64_t triangle_at(const Entry& e, bool raw, uint64_t v, uint64_t i) const {
    return raw ? at(e, 24 + 12 * v + 12 * i) : at(e, 24);
  }

  // The payload after a 24-byte head whose fields passed their checks; nothing when it cannot
  // be read (reported).
  std::optional<MeshPayload> read_mesh_payload(const Entry& e, std::span<const uint8_t> bytes, uint8_t encoding,
                                               uint64_t v, uint64_t t, const MeshCodes& codes) {
    if (v > codes.max_vertices || t > codes.max_triangles) {
      add(codes.limit, at(e, 8),
          where(e, 8) + ": " + to_string(v) + " vertices, " + to_string(t) + " triangles exceed the limits (" +
              to_string(codes.max_vertices) + ", " + to_string(codes.max_triangles) + "): not checked");
      return std::nullopt;
    }
    const uint8_t* b = bytes.data();
    MeshPayload out;
    if (encoding == 0) {
      // The limits are the caller's: they need not keep 24 + 12 (V + T) from overflowing.
      const auto sum = checked_add(v, t);
      const auto payload = sum ? checked_mul(12, *sum) : std::nullopt;
      const auto expected = payload ? checked_add(24, *payload) : std::nullopt;
      if (!expected || bytes.size() != *expected) {
        add(codes.raw_length, e.entry_offset + 32,
            e.name() + " raw_length is " + to_string(bytes.size()) + ", a raw mesh of " + to_string(v) +
                " vertices and " + to_string(t) + " triangles needs " +
                (expected ? to_string(*expected) : std::string("more than 2^64")));
        return std::nullopt;
      }
      out.vertices.resize(size_t(v));
      out.triangles.resize(size_t(t));
      for (uint64_t i = 0; i < v; ++i)
        for (int k = 0; k < 3; ++k) out.vertices[i][k] = load_f32le(b + 24 + 12 * i + 4 * k);
      for (uint64_t i = 0; i < t; ++i)
        for (int k = 0; k < 3; ++k) out.triangles[i][k] = load_u32le(b + 24 + 12 * v + 12 * i + 4 * k);
      return out;
    }
    MeshLimits ml;
    ml.max_vertices = codes.max_vertices;
    ml.max_triangles = codes.max_triangles;
    StatusOr<Mesh> mesh = decode_draco(b + 24, bytes.size() - 24, ml);
    if (!mesh.ok()) {
      add(codes.draco_decode, at(e, 24), where(e, 24) + ": Draco mesh does not decode: " + mesh.status().message());
      return std::nullopt;
    }
    if (mesh->positions.size() != v || mesh->triangles.size() != t) {
      add(codes.draco_counts, at(e, 24),
          where(e, 24) + ": Draco mesh has " + to_string(mesh->positions.size()) + " vertices and " +
              to_string(mesh->triangles.size()) + " triangles, the header says " + to_string(v) + " and " + to_string(t));
      return std::nullopt;
    }
    out.vertices.resize(size_t(v));
    for (uint64_t i = 0; i < v; ++i) out.vertices[i] = {mesh->positions[i].x, mesh->positions[i].y, mesh->positions[i].z};
    out.triangles = std::move(mesh->triangles);
    return out;
  }

  struct MeshHead {
    uint8_t encoding = 0;
    uint64_t vertices = 0, triangles = 0;
    bool encoding_ok = true;
  };
  // The 24-byte head both chunks share: encoding (byte 0), reserved bytes from
  // `first_reserved` to 7, counts at 8 and 16. Nothing when the chunk is shorter (reported).
  std::optional<MeshHead> read_mesh_head(const Entry& e, std::span<const uint8_t> bytes,
                                         CataloguedCode truncated_code, CataloguedCode encoding_code,
                                         CataloguedCode reserved_code, int first_reserved) {
    if (bytes.size() < 24) {
      add(truncated_code, e.entry_offset + 32, e.name() + " raw_length is " + to_string(bytes.size()) + ", below 24");
      return std::nullopt;
    }
    const uint8_t* b = bytes.data();
    MeshHead h;
    h.encoding = b[0];
    h.vertices = load_u64le(b + 8);
    h.triangles = load_u64le(b + 16);
    if (h.encoding > 1) {
      add(encoding_code, at(e, 0), where(e, 0) + ": encoding is " + to_string(h.encoding) + ", expected 0 or 1");
      h.encoding_ok = false;
    }
    for (int k = first_reserved; k < 8; ++k)
      if (b[k]) {
        add(reserved_code, at(e, uint64_t(k)), where(e, uint64_t(k)) + ": reserved byte is not 0");
        break;
      }
    return h;
  }

  // Reports each triangle with an index >= V or a repeated index; false when there was one.
  bool check_indices(const Entry& e, CataloguedCode code, bool raw, uint64_t v, const std::vector<std::array<uint32_t, 3>>& ts) {
    bool ok = true;
    for (uint64_t i = 0; i < ts.size(); ++i) {
      const auto& tri = ts[i];
      if (tri[0] >= v || tri[1] >= v || tri[2] >= v || tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
        add(code, triangle_at(e, raw, v, i),
            e.name() + " triangle " + to_string(i) + " (" + to_string(tri[0]) + ", " + to_string(tri[1]) + ", " +
                to_string(tri[2]) + ") has an index >= " + to_string(v) + " or a repeated index");
        ok = false;
      }
    }
    return ok;
  }

  void check_proxy(const Entry& e, Pending& pending) {
    auto bytes = decode(pending);
    if (!bytes) return;
    const auto head = read_mesh_head(e, *bytes, c::kProxyTruncated, c::kProxyEncoding, c::kProxyReserved, 2);
    if (!head) return;
    const uint8_t encoding = head->encoding, origin = (*bytes)[1];
    const uint64_t v = head->vertices, t = head->triangles;
    bool ok = head->encoding_ok;
    if (origin > 4) add(c::kProxyOrigin, at(e, 1), where(e, 1) + ": origin is " + to_string(origin) + ", expected 0..4");
    if (v < 3) {
      add(c::kProxyVertexCount, at(e, 8), where(e, 8) + ": vertex_count is " + to_string(v) + ", at least 3");
      ok = false;
    }
    if (t < 1) {
      add(c::kProxyTriangleCount, at(e, 16), where(e, 16) + ": triangle_count is 0, at least 1");
      ok = false;
    }
    if (!ok) return;
    const MeshCodes codes{c::kProxyRawLength, c::kProxyDracoDecode, c::kProxyDracoCounts, c::kProxyLimit,
                          limits_.max_proxy_vertices, limits_.max_proxy_triangles};
    std::optional<MeshPayload> mesh = read_mesh_payload(e, *bytes, encoding, v, t, codes);
    if (!mesh) return;
    const bool raw = encoding == 0;
    // Model-frame points, bounded like FDSC's centre (section 5.1).
    constexpr double kMaxCoordinate = 1e15;
    for (uint64_t i = 0; i < v; ++i) {
      const auto& p = mesh->vertices[i];
      if (!std::all_of(p.begin(), p.end(), [](float x) { return std::isfinite(x) && std::fabs(x) <= kMaxCoordinate; }))
        add(c::kProxyVertex, vertex_at(e, raw, i),
            "prxy vertex " + to_string(i) + " is not finite or has a component beyond 1e15 in magnitude");
    }
    check_indices(e, c::kProxyIndex, raw, v, mesh->triangles);
  }

  void check_mesh(const Entry& e, const Description& d, Pending& pending) {
    auto bytes = decode(pending);
    if (!bytes) return;
    const auto head = read_mesh_head(e, *bytes, c::kMeshTruncated, c::kMeshEncoding, c::kMeshReserved, 1);
    if (!head) return;
    const uint8_t encoding = head->encoding;
    const uint64_t v = head->vertices, t = head->triangles;
    bool ok = head->encoding_ok;
    if (v != d.vertices) {
      add(c::kMeshVertexCount, at(e, 8),
          where(e, 8) + ": vertex_count is " + to_string(v) + ", FDSC says " + to_string(d.vertices));
      ok = false;
    }
    if (t < 4) {
      add(c::kMeshTriangleCount, at(e, 16), where(e, 16) + ": triangle_count is " + to_string(t) + ", at least 4");
      ok = false;
    }
    if (!ok) return;
    const MeshCodes codes{c::kMeshRawLength, c::kDracoDecode, c::kDracoCounts, c::kMeshLimit,
                          limits_.max_vertices, limits_.max_triangles};
    std::optional<MeshPayload> mesh = read_mesh_payload(e, *bytes, encoding, v, t, codes);
    if (!mesh) return;
    check_mesh_geometry(e, d, encoding == 0, mesh->vertices, mesh->triangles);
  }

  // The sphere built beside (check_contents), or built here.
  StatusOr<std::vector<glm::dvec3>> generated_sphere(const Description& d) {
    if (!sphere_) return positional_sphere_vertices(PositionalBase(d.base), d.level);
    if (sphere_->thread->joinable()) sphere_->thread->join();
    if (sphere_->error) std::rethrow_exception(std::exchange(sphere_->error, nullptr));
    return std::move(*sphere_->vertices);
  }

  void check_mesh_geometry(const Entry& e, const Description& d, bool raw, const std::vector<std::array<float, 3>>& vs,
                           const std::vector<std::array<uint32_t, 3>>& ts) {
    const uint64_t v = vs.size();
    const auto vertex_at = [&](uint64_t i) { return this->vertex_at(e, raw, i); };
    const auto triangle_at = [&](uint64_t i) { return this->triangle_at(e, raw, v, i); };
    bool vertices_ok = true;
    for (uint64_t i = 0; i < v; ++i) {
      const auto& p = vs[i];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]) ||
          (p[0] == 0 && p[1] == 0 && p[2] == 0)) {
        add(c::kMeshVertex, vertex_at(i), "PMSH vertex " + to_string(i) + " is not finite or is zero");
        vertices_ok = false;
      }
    }
    const bool indices_ok = check_indices(e, c::kMeshIndex, raw, v, ts);
    if (d.generated_valid && vertices_ok) {
      StatusOr<std::vector<glm::dvec3>> generated = generated_sphere(d);
      if (generated.ok() && generated->size() == v) {
        for (uint64_t i = 0; i < v; ++i) {
          const glm::dvec3& g = (*generated)[i];
          if (vs[i][0] != float(g.x) || vs[i][1] != float(g.y) || vs[i][2] != float(g.z)) {
            add(c::kMeshNotGenerated, vertex_at(i),
                "PMSH vertex " + to_string(i) + " is not the generated sphere's vertex rounded to f32");
            break;
          }
        }
      }
    }
    if (!indices_ok) return;

    // Closed and consistently wound, outward and star-shaped: the rules of spec/slf.md
    // section 6, checked by the same function the reader uses.
    std::vector<glm::dvec3> points(vs.size());
    for (uint64_t i = 0; i < v; ++i) points[i] = {vs[i][0], vs[i][1], vs[i][2]};
    if (!vertices_ok) {
      // Zero or non-finite vertices: only the topology can be checked.
      for (auto& p : points) p = {1, 0, 0};
    }
    const MeshShapeFault f = find_mesh_shape_fault(points, ts);
    switch (f.kind) {
      case MeshShapeFault::kNone: break;
      case MeshShapeFault::kRepeatedEdge:
      case MeshShapeFault::kOpenEdge:
        add(c::kMeshNotClosed, at(e, 16),
            "PMSH edge " + to_string(f.from) + " -> " + to_string(f.to) +
                (f.kind == MeshShapeFault::kRepeatedEdge ? " is used by two triangles with the same winding"
                                                         : " has no opposite edge (open mesh)"));
        break;
      case MeshShapeFault::kInward:
        if (vertices_ok)
          add(c::kMeshOrientation, triangle_at(f.triangle),
              "PMSH triangle " + to_string(f.triangle) + " is clockwise or flat seen from outside");
        break;
      case MeshShapeFault::kNotStarShaped:
        if (vertices_ok)
          add(c::kMeshOrientation, at(e, 16),
              "PMSH triangles cover the sphere " + std::to_string(f.coverings) +
                  " times seen from the origin (not star-shaped)");
        break;
    }
  }

  void check_metadata(const Entry& e) {
    auto bytes = content(e);
    if (!bytes) return;
    const uint8_t* b = bytes->data();
    const uint64_t n = bytes->size();
    if (n < 8) {
      add(c::kMetaOverrun, at(e, 0), "meta raw_length is " + to_string(n) + ", below its 8-byte header");
      return;
    }
    const uint32_t count = load_u32le(b);
    if (load_u32le(b + 4)) add(c::kMetaReserved, at(e, 4), where(e, 4) + ": reserved field is not 0");
    if (count > limits_.max_metadata_entries) {
      add(c::kMetaLimit, at(e, 0),
          where(e, 0) + ": count " + to_string(count) + " exceeds the limit " + to_string(limits_.max_metadata_entries));
      return;
    }
    uint64_t pos = 8;
    std::string_view previous;
    for (uint32_t i = 0; i < count; ++i) {
      const std::string label = "metadata record " + to_string(i) + " (" + where(e, pos) + ")";
      if (n - pos < 8) {
        add(c::kMetaOverrun, at(e, pos), label + ": record header runs past the chunk");
        return;
      }
      const uint64_t kl = load_u32le(b + pos), vl = load_u32le(b + pos + 4);
      if (kl + vl > n - pos - 8) {
        add(c::kMetaOverrun, at(e, pos), label + ": key of " + to_string(kl) + " and value of " + to_string(vl) +
                                              " bytes run past the chunk");
        return;
      }
      const std::string_view key(reinterpret_cast<const char*>(b + pos + 8), size_t(kl));
      const std::string_view value(reinterpret_cast<const char*>(b + pos + 8 + kl), size_t(vl));
      if (key.empty()) add(c::kMetaEmptyKey, at(e, pos), label + ": key is empty");
      for (const auto& [what, text, rel] : {std::tuple{"key", key, pos + 8}, std::tuple{"value", value, pos + 8 + kl}}) {
        if (text.find('\0') != std::string_view::npos)
          add(c::kMetaNul, at(e, rel), label + ": " + what + " contains the byte 0");
        else if (!valid_utf8(text))
          add(c::kMetaUtf8, at(e, rel), label + ": " + what + " is not valid UTF-8");
      }
      if (i > 0 && !key.empty()) {
        const int order = previous.compare(key);
        if (order == 0)
          add(c::kMetaDuplicate, at(e, pos), label + ": key '" + std::string(key) + "' appears twice");
        else if (order > 0)
          add(c::kMetaOrder, at(e, pos), label + ": key '" + std::string(key) + "' sorts before the previous key");
      }
      previous = key;
      pos += 8 + kl + vl;
    }
    if (pos != n)
      add(c::kMetaTrailing, at(e, pos), where(e, pos) + ": " + to_string(n - pos) + " bytes after the last record");
  }

  // ---- pass 4: cross-checks
  void cross_check(const Entry& fdsc, const Description& d, const IndexSummary& s, const Entry* udat, bool tables_ok,
                   uint64_t colour_bytes) {
    if (s.coefficient_total != d.coefficient_total)
      add(c::kCoefficientTotal, at(fdsc, 216),
          where(fdsc, 216) + ": coefficient_total is " + to_string(d.coefficient_total) + ", the units have " +
              to_string(s.coefficient_total));
    if (s.nonnull_total != d.nonnull_total)
      add(c::kNonnullTotal, at(fdsc, 224),
          where(fdsc, 224) + ": nonnull_total is " + to_string(d.nonnull_total) + ", the units have " +
              to_string(s.nonnull_total));
    if (!d.stated_finite) return;
    const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
    const double alpha = double(s.coefficient_total) / double(16384 * d.units);
    const double beta = double(s.nonnull_total) / double(256 * d.units);
    if (!same(alpha, d.alpha))
      add(c::kStatedAlpha, at(fdsc, 192),
          where(fdsc, 192) + ": stated_alpha is " + format_double(d.alpha) + ", measured " + format_double(alpha));
    if (!same(beta, d.beta))
      add(c::kStatedBeta, at(fdsc, 200),
          where(fdsc, 200) + ": stated_beta is " + format_double(d.beta) + ", measured " + format_double(beta));
    if (udat && tables_ok && udat->raw == s.payload_total) {
      const uint64_t samples = uint64_t(8) << (2 * d.dir_level);
      const double ratio = double(d.vertices * samples * d.channels) / double(udat->raw + colour_bytes);
      if (!same(ratio, d.ratio))
        add(c::kStatedRatio, at(fdsc, 208),
            where(fdsc, 208) + ": stated_ratio is " + format_double(d.ratio) + ", measured " + format_double(ratio));
    }
  }

  const uint8_t* file_;
  uint64_t actual_size_;
  const Limits& limits_;
  Report& report_;
  std::map<int, size_t> per_code_;
  uint16_t version_minor_ = 0;
  bool framed_units_ = false;  // required feature bit 0
  bool mesh_omitted_ = false;  // required feature bit 1: no PMSH, the mesh is regenerated
  uint64_t end_ = 0;
  uint64_t table_offset_ = 0;
  uint32_t chunk_count_ = 0;
  std::vector<Entry> entries_;
  uint64_t decoded_ = 0;
  std::vector<PageBuffer> decoded_buffers_;
  std::mutex buffers_mutex_;
  int threads_ = 1;
  std::optional<SphereJob> sphere_;
  std::function<void()>* beside_units_ = nullptr;  // check_contents's threads, not yet started
  void start_beside_units() {
    if (std::function<void()>* f = std::exchange(beside_units_, nullptr)) (*f)();
  }
};

}  // namespace

Report validate_bytes(std::span<const uint8_t> bytes, const Limits& limits, std::string path) {
  Report report;
  report.path = std::move(path);
  Checker(bytes, limits, report).run();
  return report;
}

namespace {

// A file of up to this size is read into memory (a PageBuffer) rather than mapped.
constexpr uint64_t kReadWholeMax = uint64_t(1) << 30;

}  // namespace

StatusOr<Report> validate_file(const std::string& path, const Limits& limits) {
  static const uint8_t kEmpty = 0;
  {
    SLF_ASSIGN_OR_RETURN(auto file, RandomAccessFile::Open(path, RandomAccessFile::Mode::kPread));
    const uint64_t n = file->size();
    if (n <= kReadWholeMax) {
      PageBuffer buffer{size_t(n)};
      if (buffer.data()) {
        // In two halves at once when there are threads (the copy is memory-bound per core).
        const uint64_t half = resolve_thread_count(limits.threads) > 1 && n >= (uint64_t(8) << 20) ? n / 2 : 0;
        Status second;
        std::thread t;
        if (half) t = std::thread([&] { second = file->read(half, size_t(n - half), buffer.data() + half); });
        const Status first = file->read(0, size_t(half ? half : n), buffer.data());
        if (t.joinable()) t.join();
        SLF_RETURN_IF_ERROR(first);
        SLF_RETURN_IF_ERROR(second);
        return validate_bytes(std::span<const uint8_t>(n ? buffer.data() : &kEmpty, size_t(n)), limits, path);
      }
    }
  }
  SLF_ASSIGN_OR_RETURN(auto file, RandomAccessFile::Open(path, RandomAccessFile::Mode::kMmap));
  const uint8_t* data = file->mapped();
  return validate_bytes(std::span<const uint8_t>(data ? data : &kEmpty, size_t(file->size())), limits, path);
}

}  // namespace slf::validator
