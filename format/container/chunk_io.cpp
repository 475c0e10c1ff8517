#include "format/container/chunk_io.h"

#include <cerrno>
#include <cstring>

#include <zstd.h>

#include "format/core/checked.h"
#include "format/core/crc32c.h"

namespace slf::container {

namespace {
constexpr size_t kBufferSize = size_t(1) << 20;

std::string zstd_error(size_t code) { return ZSTD_getErrorName(code); }
}  // namespace

struct ChunkSink::Impl {
  AtomicFile* file = nullptr;
  ChunkEntry entry;
  ZSTD_CCtx* cctx = nullptr;
  std::vector<uint8_t> buffer;  // stored bytes not yet written to the file
  bool closed = false;
  bool frame_open = false;       // bytes written since the last end_frame()
  uint64_t frame_start = 0;      // stored offset of the current frame
  uint32_t frame_crc = 0;        // CRC-32C of its stored bytes so far

  void count_stored(const uint8_t* p, size_t n) {
    entry.crc = crc32c(p, n, entry.crc);
    frame_crc = crc32c(p, n, frame_crc);
    entry.stored_length += n;
  }

  Status flush_buffer() {
    if (buffer.empty()) return Status::Ok();
    count_stored(buffer.data(), buffer.size());
    Status s = file->write(buffer.data(), buffer.size());
    buffer.clear();
    return s;
  }

  Status compress(const void* data, size_t n, ZSTD_EndDirective mode) {
    ZSTD_inBuffer in{data, n, 0};
    for (;;) {
      const size_t old = buffer.size();
      buffer.resize(old + ZSTD_CStreamOutSize());
      ZSTD_outBuffer out{buffer.data() + old, ZSTD_CStreamOutSize(), 0};
      const size_t left = ZSTD_compressStream2(cctx, &out, &in, mode);
      buffer.resize(old + out.pos);
      if (ZSTD_isError(left))
        return Internal("zstd compression of '" + type_name(entry.type) + "': " + zstd_error(left));
      if (buffer.size() >= kBufferSize) SLF_RETURN_IF_ERROR(flush_buffer());
      const bool done = mode == ZSTD_e_end ? left == 0 : in.pos == in.size;
      if (done) return Status::Ok();
    }
  }
};

ChunkSink::ChunkSink(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ChunkSink::~ChunkSink() {
  if (impl_->cctx) ZSTD_freeCCtx(impl_->cctx);
}

StatusOr<std::unique_ptr<ChunkSink>> ChunkSink::Create(AtomicFile* file, ChunkType type, bool zstd,
                                                       int level, int64_t pledged) {
  if (file->size() % 8 != 0) return Internal("chunk start is not 8-byte aligned");
  auto impl = std::make_unique<Impl>();
  impl->file = file;
  impl->entry.type = type;
  impl->entry.offset = file->size();
  impl->entry.coding = zstd ? ChunkCoding::kZstd : ChunkCoding::kNone;
  impl->buffer.reserve(kBufferSize + ZSTD_CStreamOutSize());
  if (zstd) {
    if (level < ZSTD_minCLevel() || level > ZSTD_maxCLevel())
      return InvalidArgument("zstd level " + std::to_string(level) + " outside " +
                             std::to_string(ZSTD_minCLevel()) + ".." + std::to_string(ZSTD_maxCLevel()));
    impl->cctx = ZSTD_createCCtx();
    if (!impl->cctx) return Internal("ZSTD_createCCtx failed");
    size_t r = ZSTD_CCtx_setParameter(impl->cctx, ZSTD_c_compressionLevel, level);
    if (!ZSTD_isError(r)) r = ZSTD_CCtx_setParameter(impl->cctx, ZSTD_c_checksumFlag, 0);
    if (!ZSTD_isError(r) && pledged >= 0) r = ZSTD_CCtx_setPledgedSrcSize(impl->cctx, uint64_t(pledged));
    if (ZSTD_isError(r)) return Internal("zstd set-up: " + zstd_error(r));
  }
  return std::unique_ptr<ChunkSink>(new ChunkSink(std::move(impl)));
}

Status ChunkSink::write(const void* data, size_t n) {
  Impl& m = *impl_;
  if (m.closed) return Internal("write to a closed chunk");
  m.entry.raw_length += n;
  if (n) m.frame_open = true;
  if (m.cctx) return m.compress(data, n, ZSTD_e_continue);
  const auto* p = static_cast<const uint8_t*>(data);
  if (n >= kBufferSize) {
    SLF_RETURN_IF_ERROR(m.flush_buffer());
    m.count_stored(p, n);
    return m.file->write(p, n);
  }
  m.buffer.insert(m.buffer.end(), p, p + n);
  if (m.buffer.size() >= kBufferSize) return m.flush_buffer();
  return Status::Ok();
}

StatusOr<UnitFrame> ChunkSink::end_frame() {
  Impl& m = *impl_;
  if (m.closed) return Internal("end_frame on a closed chunk");
  if (!m.frame_open) return Internal("end_frame: empty frame");
  if (m.cctx) SLF_RETURN_IF_ERROR(m.compress(nullptr, 0, ZSTD_e_end));
  SLF_RETURN_IF_ERROR(m.flush_buffer());
  const UnitFrame f{m.frame_start, m.frame_crc};
  m.frame_start = m.entry.stored_length;
  m.frame_crc = 0;
  m.frame_open = false;
  return f;
}

StatusOr<ChunkEntry> ChunkSink::close() {
  Impl& m = *impl_;
  if (m.closed) return Internal("chunk closed twice");
  m.closed = true;
  // After end_frame() the frames are complete: ending again would add an empty zstd frame.
  if (m.cctx && (m.frame_open || m.entry.stored_length == 0))
    SLF_RETURN_IF_ERROR(m.compress(nullptr, 0, ZSTD_e_end));
  SLF_RETURN_IF_ERROR(m.flush_buffer());
  static constexpr uint8_t kZeros[8] = {};
  const uint64_t pad = align_up(m.file->size(), 8) - m.file->size();
  if (pad) SLF_RETURN_IF_ERROR(m.file->write(kZeros, pad));
  return m.entry;
}

StatusOr<std::unique_ptr<SpoolFile>> SpoolFile::Create() {
  std::FILE* f = std::tmpfile();
  if (!f) return IoError(std::string("cannot create a temporary spool file: ") + std::strerror(errno));
  return std::unique_ptr<SpoolFile>(new SpoolFile(f));
}

SpoolFile::~SpoolFile() { std::fclose(file_); }

Status SpoolFile::write(const void* data, size_t n) {
  if (n && std::fwrite(data, 1, n, file_) != n)
    return IoError(std::string("writing the temporary spool file: ") + std::strerror(errno));
  size_ += n;
  return Status::Ok();
}

Status SpoolFile::replay(ChunkSink& sink) {
  if (std::fflush(file_) != 0 || std::fseek(file_, 0, SEEK_SET) != 0)
    return IoError(std::string("rewinding the temporary spool file: ") + std::strerror(errno));
  std::vector<uint8_t> buf(std::min<uint64_t>(size_, kBufferSize));
  uint64_t left = size_;
  while (left > 0) {
    const size_t n = size_t(std::min<uint64_t>(left, buf.size()));
    if (std::fread(buf.data(), 1, n, file_) != n)
      return IoError("reading back the temporary spool file: short read");
    SLF_RETURN_IF_ERROR(sink.write(buf.data(), n));
    left -= n;
  }
  return Status::Ok();
}

Status zstd_decode_exact(const uint8_t* src, size_t src_size, uint8_t* out, uint64_t raw_length) {
  const size_t frame = ZSTD_findFrameCompressedSize(src, src_size);
  if (ZSTD_isError(frame)) return FormatError("not a complete zstd frame: " + zstd_error(frame));
  if (frame != src_size)
    return FormatError(std::to_string(src_size - frame) + " bytes after the zstd frame");
  const unsigned long long declared = ZSTD_getFrameContentSize(src, src_size);
  if (declared == ZSTD_CONTENTSIZE_ERROR) return FormatError("zstd frame header is invalid");
  if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != raw_length)
    return FormatError("zstd frame declares " + std::to_string(declared) +
                       " bytes but the chunk table says raw_length " + std::to_string(raw_length));
  ZSTD_DCtx* d = ZSTD_createDCtx();
  if (!d) return Internal("ZSTD_createDCtx failed");
  // Bound the window so a hostile frame cannot make the decoder allocate more than the output.
  ZSTD_DCtx_setParameter(d, ZSTD_d_windowLogMax, 27);
  ZSTD_inBuffer in{src, src_size, 0};
  ZSTD_outBuffer o{out, size_t(raw_length), 0};
  Status status = Status::Ok();
  for (;;) {
    const size_t r = ZSTD_decompressStream(d, &o, &in);
    if (ZSTD_isError(r)) { status = FormatError(std::string("zstd: ") + ZSTD_getErrorName(r)); break; }
    if (r == 0) {
      if (o.pos != raw_length)
        status = FormatError("zstd frame decodes to " + std::to_string(o.pos) +
                             " bytes, raw_length says " + std::to_string(raw_length));
      break;
    }
    if (o.pos == o.size) {
      // Output full but the frame goes on: it may only have its epilogue left. Feed it a
      // one-byte buffer; any byte produced means the frame is longer than raw_length.
      uint8_t extra;
      for (;;) {
        ZSTD_outBuffer probe{&extra, 1, 0};
        const size_t before = in.pos;
        const size_t r2 = ZSTD_decompressStream(d, &probe, &in);
        if (ZSTD_isError(r2)) { status = FormatError(std::string("zstd: ") + ZSTD_getErrorName(r2)); break; }
        if (probe.pos > 0) {
          status = FormatError("zstd frame decodes to more than raw_length " + std::to_string(raw_length) + " bytes");
          break;
        }
        if (r2 == 0) break;
        if (in.pos == before) { status = Truncated("zstd frame ends early"); break; }
      }
      break;
    }
    if (in.pos == in.size) { status = Truncated("zstd frame ends early"); break; }
  }
  ZSTD_freeDCtx(d);
  return status;
}

}  // namespace slf::container
