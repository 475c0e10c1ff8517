#include "converters/lif.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>

#include "converters/slab_geometry.h"
#include "converters/text_tokens.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/file_io.h"

namespace slf {
namespace {

struct Channel {
  bool present = false;
  std::string name, type;
  uint64_t offset = 0, size = 0;
  int line = 0;
};

struct SlabSegment {
  SlabDescription desc;
  int line = 0;
  int vq = -1;  // codebook id, -1 = uncompressed
  std::string format;
  Channel channel;
  bool has_uv = false, has_st = false, has_suv = false, has_sst = false, has_compression = false;
};

struct VqSegment {
  int id = 0, line = 0, channels = 0;
  Channel channel;
  uint64_t tiles = 0;
  int tile[4] = {0, 0, 0, 0};
};

std::string quoted(const std::string& p) { return "'" + p + "'"; }

StatusOr<int64_t> next_integer(TokenStream& ts, int line, const std::string& field, int64_t lo, int64_t hi) {
  const Token* t = ts.peek();
  int at = t ? t->line : line;
  return ts.integer(at, field, "a number", lo, hi);
}

StatusOr<Channel> parse_channel(TokenStream& ts, int line) {
  Channel c;
  c.present = true;
  c.line = line;
  SLF_ASSIGN_OR_RETURN(c.name, ts.word(line, "bgnchannel", "a channel name (rgb, rgba or index)"));
  while (true) {
    if (ts.done()) return FormatError(ts.where(line) + "bgnchannel: no endchannel before the end of the header");
    const Token& t = ts.next();
    if (t.text == "endchannel") break;
    if (t.text == "type") {
      SLF_ASSIGN_OR_RETURN(c.type, ts.word(t.line, "type", "a channel type"));
    } else if (t.text == "offset") {
      SLF_ASSIGN_OR_RETURN(int64_t v, next_integer(ts, t.line, "offset", 0, INT64_MAX));
      c.offset = uint64_t(v);
    } else if (t.text == "size") {
      SLF_ASSIGN_OR_RETURN(int64_t v, next_integer(ts, t.line, "size", 0, INT64_MAX));
      c.size = uint64_t(v);
    } else {
      return FormatError(ts.where(t.line) + "bgnchannel: unexpected \"" + t.text + "\"");
    }
  }
  return c;
}

int type_bytes(const std::string& type) {
  if (type == "int8") return 1;
  if (type == "int16") return 2;
  if (type == "int32") return 4;
  if (type == "int8x3") return 3;
  if (type == "int8x4") return 4;
  return 0;
}

// ---- Stage 1: the header text, up to its NUL byte.
struct LifHeaderText {
  std::vector<uint8_t> head;  // the file's first bytes; the text is head[0, data_base - 1)
  uint64_t data_base = 0;     // where the data starts: after the NUL
  std::string_view text() const { return {reinterpret_cast<const char*>(head.data()), size_t(data_base - 1)}; }
};

StatusOr<LifHeaderText> read_header_text(const RandomAccessFile& file, const std::string& path,
                                         const LifReadOptions& options) {
  LifHeaderText h;
  const uint64_t head_len = std::min<uint64_t>(file.size(), options.max_header_bytes);
  h.head.resize(head_len);
  SLF_RETURN_IF_ERROR(file.read(0, head_len, h.head.data()));
  if (head_len == 0) return FormatError(quoted(path) + ": empty file (expected a LIF1.0 header)");
  if (head_len >= 2 && h.head[0] == 0x1f && h.head[1] == 0x8b)
    return Unsupported(quoted(path) + ": gzip-compressed .lif (the original distribution form): gunzip it first");
  const uint8_t* nul = static_cast<const uint8_t*>(std::memchr(h.head.data(), 0, h.head.size()));
  if (!nul)
    return FormatError(quoted(path) + ": no NUL byte ending the header in the first " + std::to_string(head_len) +
                       " bytes");
  h.data_base = uint64_t(nul - h.head.data()) + 1;
  return h;
}

// ---- Stage 2: the header's segments.
StatusOr<SlabSegment> parse_slab_segment(TokenStream& ts, const Token& t, int64_t id, const LifReadOptions& options) {
  SlabSegment s;
  s.line = t.line;
  s.desc.id = int(id);
  s.desc.basename = std::string("slab").append(std::to_string(id));
  while (true) {
    if (ts.done()) return FormatError(ts.where(t.line) + "slab segment: no endsegment");
    const Token& k = ts.next();
    if (k.text == "endsegment") break;
    if (k.text == "compression") {
      SLF_ASSIGN_OR_RETURN(std::string c, ts.word(k.line, "compression", "none or vq <id>"));
      s.has_compression = true;
      if (c == "vq") {
        SLF_ASSIGN_OR_RETURN(int64_t v, ts.integer(k.line, "compression vq", "a codebook id", 0, options.max_slabs - 1));
        s.vq = int(v);
      } else if (c != "none") {
        return FormatError(ts.where(k.line) + "compression: expected none or vq, got \"" + c + "\"");
      }
    } else if (k.text == "format") {
      SLF_ASSIGN_OR_RETURN(s.format, ts.word(k.line, "format", "rgb, rgba or index"));
    } else if (k.text == "bgnchannel") {
      if (s.channel.present) return FormatError(ts.where(k.line) + "slab segment: a second channel");
      SLF_ASSIGN_OR_RETURN(s.channel, parse_channel(ts, k.line));
    } else if (k.text == "samples_uv" || k.text == "samples_st") {
      bool uv = k.text == "samples_uv";
      SLF_ASSIGN_OR_RETURN(auto pair, ts.integer_pair(k.line, k.text, 1, 1 << 20));
      (uv ? s.desc.nu : s.desc.ns) = int(pair.first);
      (uv ? s.desc.nv : s.desc.nt) = int(pair.second);
      (uv ? s.has_suv : s.has_sst) = true;
    } else if (k.text == "geometry_uv" || k.text == "geometry_st") {
      bool uv = k.text == "geometry_uv";
      SLF_RETURN_IF_ERROR(read_quad(ts, k.line, k.text, uv ? &s.desc.uv : &s.desc.st));
      (uv ? s.has_uv : s.has_st) = true;
    } else {
      return FormatError(ts.where(k.line) + "slab segment: unexpected \"" + k.text + "\"");
    }
  }
  const char* missing = !s.channel.present ? "bgnchannel" : !s.has_suv ? "samples_uv" : !s.has_sst ? "samples_st"
                        : !s.has_uv ? "geometry_uv" : !s.has_st ? "geometry_st" : nullptr;
  if (missing) return FormatError(ts.where(s.line) + "slab " + std::to_string(id) + ": missing " + missing);
  return s;
}

StatusOr<VqSegment> parse_vq_segment(TokenStream& ts, const Token& t, int64_t id) {
  VqSegment v;
  v.id = int(id);
  v.line = t.line;
  while (true) {
    if (ts.done()) return FormatError(ts.where(t.line) + "vq segment: no endsegment");
    const Token& k = ts.next();
    if (k.text == "endsegment") break;
    if (k.text == "format") {
      SLF_ASSIGN_OR_RETURN(std::string f, ts.word(k.line, "format", "rgb or rgba"));
      if (f != "rgb" && f != "rgba") return FormatError(ts.where(k.line) + "format: expected rgb or rgba, got \"" + f + "\"");
      v.channels = f == "rgb" ? 3 : 4;
    } else if (k.text == "bgnchannel") {
      SLF_ASSIGN_OR_RETURN(v.channel, parse_channel(ts, k.line));
    } else if (k.text == "tiles") {
      SLF_ASSIGN_OR_RETURN(int64_t n, ts.integer(k.line, "tiles", "the codebook size", 1, 1 << 24));
      v.tiles = uint64_t(n);
    } else if (k.text == "tilesize") {
      for (int i = 0; i < 4; ++i) {
        SLF_ASSIGN_OR_RETURN(int64_t n, ts.integer(k.line, "tilesize", "4 powers of two tu tv ts tt", 1, 1 << 12));
        if (n & (n - 1)) return FormatError(ts.where(k.line) + "tilesize: " + std::to_string(n) + " is not a power of two");
        v.tile[i] = int(n);
      }
    } else {
      return FormatError(ts.where(k.line) + "vq segment: unexpected \"" + k.text + "\"");
    }
  }
  if (!v.channel.present || v.tiles == 0 || v.tile[0] == 0 || v.channels == 0)
    return FormatError(ts.where(v.line) + "vq " + std::to_string(id) + ": needs format, bgnchannel, tiles and tilesize");
  return v;
}

struct LifLayout {
  uint64_t datasize = 0;
  std::vector<SlabSegment> slabs;
  std::map<int, VqSegment> vqs;
};

StatusOr<LifLayout> parse_header(TokenStream& ts, const std::string& path, const LifReadOptions& options) {
  if (ts.done() || ts.peek()->text != "LIF1.0")
    return FormatError(quoted(path) + " line 1: expected the signature \"LIF1.0\"");
  ts.next();
  LifLayout layout;
  bool have_datasize = false, in_field = false, ended = false;
  while (!ts.done() && !ended) {
    const Token& t = ts.next();
    if (t.text == "datasize") {
      SLF_ASSIGN_OR_RETURN(int64_t v, next_integer(ts, t.line, "datasize", 0, INT64_MAX));
      layout.datasize = uint64_t(v);
      have_datasize = true;
    } else if (t.text == "bgnlightfield") {
      if (ts.peek() && ts.peek()->line == t.line) ts.next();  // the light field's number
      in_field = true;
    } else if (t.text == "endlightfield") {
      in_field = false;
    } else if (t.text == "endheader") {
      ended = true;
    } else if (t.text == "bgnsegment") {
      if (!in_field) return FormatError(ts.where(t.line) + "bgnsegment outside bgnlightfield ... endlightfield");
      SLF_ASSIGN_OR_RETURN(std::string kind, ts.word(t.line, "bgnsegment", "slab or vq"));
      SLF_ASSIGN_OR_RETURN(int64_t id, ts.integer(t.line, "bgnsegment", "a segment id", 0, options.max_slabs - 1));
      if (kind == "slab") {
        for (const auto& o : layout.slabs)
          if (o.desc.id == int(id)) return FormatError(ts.where(t.line) + "bgnsegment: slab " + std::to_string(id) + " given twice");
        SLF_ASSIGN_OR_RETURN(SlabSegment s, parse_slab_segment(ts, t, id, options));
        layout.slabs.push_back(std::move(s));
      } else if (kind == "vq") {
        if (layout.vqs.count(int(id))) return FormatError(ts.where(t.line) + "bgnsegment: vq " + std::to_string(id) + " given twice");
        SLF_ASSIGN_OR_RETURN(VqSegment v, parse_vq_segment(ts, t, id));
        layout.vqs[v.id] = v;
      } else {
        return FormatError(ts.where(t.line) + "bgnsegment: expected slab or vq, got \"" + kind + "\"");
      }
    } else {
      return FormatError(ts.where(t.line) + "unexpected \"" + t.text + "\"");
    }
  }
  if (!ended) return FormatError(quoted(path) + ": the header has no endheader before its NUL byte");
  if (!have_datasize) return FormatError(quoted(path) + ": the header has no datasize");
  if (layout.slabs.empty()) return FormatError(quoted(path) + ": no slab segment");
  return layout;
}

// ---- Stage 3: each slab's samples, raw or VQ-decoded.
struct LifData {
  const RandomAccessFile& file;
  const TokenStream& ts;  // for messages naming the header line
  const std::string& path;
  const LifReadOptions& options;
  uint64_t data_base, datasize;
};

Status check_channel(const LifData& in, const Channel& c, uint64_t want, const std::string& what) {
  const TokenStream& ts = in.ts;
  if (c.size != want)
    return FormatError(ts.where(c.line) + "bgnchannel: size " + std::to_string(c.size) + " != " + what);
  if (!range_within(c.offset, c.size, in.datasize))
    return FormatError(ts.where(c.line) + "bgnchannel: offset " + std::to_string(c.offset) + " + size " +
                       std::to_string(c.size) + " exceeds datasize " + std::to_string(in.datasize));
  return Status::Ok();
}

StatusOr<LightSlab> decode_raw_slab(const LifData& in, SlabSegment& s, uint64_t sample_count) {
  const TokenStream& ts = in.ts;
  const LifReadOptions& options = in.options;
  const SlabDescription& d = s.desc;
  const std::string sid = "slab " + std::to_string(d.id);
  if (s.format != "rgb" && s.format != "rgba")
    return FormatError(ts.where(s.line) + sid + ": uncompressed slabs need format rgb or rgba, got \"" + s.format + "\"");
  s.desc.format = s.format == "rgb" ? SlabFormat::kRgb : SlabFormat::kRgba;
  const int ch = s.desc.channels();
  if (s.channel.type != (ch == 3 ? "int8x3" : "int8x4"))
    return FormatError(ts.where(s.channel.line) + "type: " + s.format + " samples need " + (ch == 3 ? "int8x3" : "int8x4") +
                       ", got \"" + s.channel.type + "\"");
  SLF_RETURN_IF_ERROR(check_channel(in, s.channel, sample_count * ch, std::to_string(ch) + " * " + std::to_string(d.nu) + "*" +
                                                              std::to_string(d.nv) + "*" + std::to_string(d.ns) + "*" +
                                                              std::to_string(d.nt) + " samples"));
  SLF_ASSIGN_OR_RETURN(LightSlab slab, LightSlab::Create(s.desc, SampleStorage::kU8, options.max_samples));
  const uint64_t image_bytes = uint64_t(d.ns) * d.nt * ch;
  std::vector<uint8_t> buf(image_bytes);
  for (int u = 0; u < d.nu; ++u)
    for (int v = 0; v < d.nv; ++v) {
      uint64_t off = in.data_base + s.channel.offset + (uint64_t(u) * d.nv + v) * image_bytes;
      SLF_RETURN_IF_ERROR(in.file.read(off, image_bytes, buf.data()));
      for (int a = 0; a < d.ns; ++a)
        for (int b = 0; b < d.nt; ++b) {
          size_t i = options.order == LifSampleOrder::kTFastest ? (size_t(a) * d.nt + b) : (size_t(b) * d.ns + a);
          float px[4];
          for (int c = 0; c < ch; ++c) px[c] = buf[i * ch + c] / 255.0f;
          slab.set_sample(u, v, a, b, px);
        }
    }
  return slab;
}

StatusOr<LightSlab> decode_vq_slab(const LifData& in, SlabSegment& s, const std::map<int, VqSegment>& vqs,
                                   std::map<int, std::vector<uint8_t>>& codebooks) {
  const TokenStream& ts = in.ts;
  const LifReadOptions& options = in.options;
  const std::string& path = in.path;
  const SlabDescription& d = s.desc;
  const std::string sid = "slab " + std::to_string(d.id);
  auto it = vqs.find(s.vq);
  if (it == vqs.end()) return FormatError(ts.where(s.line) + sid + ": compression vq " + std::to_string(s.vq) + " names no vq segment");
  const VqSegment& vq = it->second;
  if (s.format != "index" || s.channel.name != "index")
    return FormatError(ts.where(s.line) + sid + ": a VQ slab needs format index and an index channel");
  int ib = type_bytes(s.channel.type);
  if (ib != 1 && ib != 2 && ib != 4)
    return FormatError(ts.where(s.channel.line) + "type: index channels are int8, int16 or int32, got \"" + s.channel.type + "\"");
  const int n[4] = {d.nu, d.nv, d.ns, d.nt};
  for (int k = 0; k < 4; ++k)
    if (n[k] % vq.tile[k] != 0)
      return FormatError(ts.where(s.line) + sid + ": samples (" + std::to_string(n[k]) +
                         ") are not a multiple of tilesize " + std::to_string(vq.tile[k]) + " of vq " + std::to_string(vq.id));
  s.desc.format = vq.channels == 3 ? SlabFormat::kRgb : SlabFormat::kRgba;
  const int ch = vq.channels;
  const uint64_t tile_samples = uint64_t(vq.tile[0]) * vq.tile[1] * vq.tile[2] * vq.tile[3];
  auto book_bytes = checked_mul3(vq.tiles, tile_samples, uint64_t(ch));
  if (!book_bytes || *book_bytes > (uint64_t(1) << 32)) return LimitExceeded(ts.where(vq.line) + "vq: codebook too large");
  if (vq.channel.type != (ch == 3 ? "int8x3" : "int8x4"))
    return FormatError(ts.where(vq.channel.line) + "type: codebook of " + std::to_string(ch) + " channels needs " +
                       (ch == 3 ? "int8x3" : "int8x4") + ", got \"" + vq.channel.type + "\"");
  SLF_RETURN_IF_ERROR(check_channel(in, vq.channel, *book_bytes, "tiles * tile samples * channels = " + std::to_string(*book_bytes)));
  auto& book = codebooks[vq.id];
  if (book.empty()) {
    book.resize(*book_bytes);
    SLF_RETURN_IF_ERROR(in.file.read(in.data_base + vq.channel.offset, book.size(), book.data()));
  }
  const uint64_t nb[4] = {uint64_t(d.nu / vq.tile[0]), uint64_t(d.nv / vq.tile[1]), uint64_t(d.ns / vq.tile[2]),
                          uint64_t(d.nt / vq.tile[3])};
  const uint64_t indices = nb[0] * nb[1] * nb[2] * nb[3];
  SLF_RETURN_IF_ERROR(check_channel(in, s.channel, indices * ib, std::to_string(indices) + " indices * " + std::to_string(ib) + " bytes"));
  std::vector<uint8_t> idx(indices * ib);
  SLF_RETURN_IF_ERROR(in.file.read(in.data_base + s.channel.offset, idx.size(), idx.data()));
  SLF_ASSIGN_OR_RETURN(LightSlab slab, LightSlab::Create(s.desc, SampleStorage::kU8, options.max_samples));
  uint64_t i = 0;
  for (uint64_t ub = 0; ub < nb[0]; ++ub)
    for (uint64_t vb = 0; vb < nb[1]; ++vb)
      for (uint64_t sb = 0; sb < nb[2]; ++sb)
        for (uint64_t tb = 0; tb < nb[3]; ++tb, ++i) {
          const uint8_t* p = &idx[i * ib];
          uint64_t code = ib == 1 ? p[0] : ib == 2 ? load_u16le(p) : load_u32le(p);
          if (code >= vq.tiles)
            return FormatError(quoted(path) + ": " + sid + ": VQ index " + std::to_string(code) + " at data offset " +
                               std::to_string(s.channel.offset + i * ib) + " is not below tiles " + std::to_string(vq.tiles));
          const uint8_t* word = &book[code * tile_samples * ch];
          size_t w = 0;
          for (int du = 0; du < vq.tile[0]; ++du)
            for (int dv = 0; dv < vq.tile[1]; ++dv)
              for (int ds = 0; ds < vq.tile[2]; ++ds)
                for (int dt = 0; dt < vq.tile[3]; ++dt, ++w) {
                  float px[4];
                  for (int c = 0; c < ch; ++c) px[c] = word[w * ch + c] / 255.0f;
                  slab.set_sample(int(ub * vq.tile[0] + du), int(vb * vq.tile[1] + dv), int(sb * vq.tile[2] + ds),
                                  int(tb * vq.tile[3] + dt), px);
                }
        }
  return slab;
}

}  // namespace

StatusOr<LightPack> read_lif(const std::string& path, const LifReadOptions& options) {
  SLF_ASSIGN_OR_RETURN(auto file, RandomAccessFile::Open(path, RandomAccessFile::Mode::kPread));
  if (file->size() > options.max_file_bytes)
    return LimitExceeded(quoted(path) + ": " + std::to_string(file->size()) + " bytes exceed the limit");
  SLF_ASSIGN_OR_RETURN(const LifHeaderText header, read_header_text(*file, path, options));
  TokenStream ts(header.text(), path);
  SLF_ASSIGN_OR_RETURN(LifLayout layout, parse_header(ts, path, options));
  if (!range_within(header.data_base, layout.datasize, file->size()))
    return Truncated(quoted(path) + ": datasize " + std::to_string(layout.datasize) + " from offset " +
                     std::to_string(header.data_base) + " runs past the end of the file (" + std::to_string(file->size()) +
                     " bytes)");
  const LifData in{*file, ts, path, options, header.data_base, layout.datasize};
  LightPack pack;
  pack.conventions = options.conventions;
  pack.origin = path;
  std::map<int, std::vector<uint8_t>> codebooks;
  for (auto& s : layout.slabs) {
    auto geometry = SlabGeometry::Create(s.desc, options.conventions);
    if (!geometry.ok()) return FormatError(ts.where(s.line) + "slab " + std::to_string(s.desc.id) + ": " + geometry.status().message());
    const SlabDescription& d = s.desc;
    auto count = checked_mul(uint64_t(d.nu) * uint64_t(d.nv), uint64_t(d.ns) * uint64_t(d.nt));
    if (!count || *count > options.max_samples)
      return LimitExceeded(ts.where(s.line) + "slab " + std::to_string(d.id) + ": too many samples");
    SLF_ASSIGN_OR_RETURN(LightSlab slab, s.vq < 0 ? decode_raw_slab(in, s, *count) : decode_vq_slab(in, s, layout.vqs, codebooks));
    pack.slabs.push_back(std::move(slab));
  }
  return pack;
}

Status write_lif(const std::string& path, const LightPack& pack, const LifWriteOptions& options) {
  if (pack.slabs.empty()) return InvalidArgument("write_lif: the pack has no slabs");
  std::string text = "LIF1.0\n";
  uint64_t offset = 0;
  std::string body;
  std::vector<uint64_t> sizes;
  auto geometry = [&](const char* key, const SlabQuad& q) {
    for (int c = 0; c < 4; ++c) {
      body += c == 0 ? std::string("\t\t") + key : std::string("\t\t           ");
      for (double v : {q[c].x, q[c].y, q[c].z, q[c].w, q[c].s, q[c].t}) {
        body += ' ';
        body += format_number(v);
      }
      body += '\n';
    }
  };
  for (const auto& slab : pack.slabs) {
    const auto& d = slab.description();
    const int ch = d.channels();
    const uint64_t size = uint64_t(d.nu) * d.nv * d.ns * d.nt * ch;
    const char* f = ch == 3 ? "rgb" : "rgba";
    body += "\tbgnsegment slab " + std::to_string(d.id) + "\n";
    body += "\t\tcompression none\n";
    body += std::string("\t\tformat ") + f + "\n";
    body += std::string("\t\tbgnchannel ") + f + "\n";
    body += std::string("\t\t\ttype ") + (ch == 3 ? "int8x3" : "int8x4") + "\n";
    body += "\t\t\toffset " + std::to_string(offset) + "\n";
    body += "\t\t\tsize " + std::to_string(size) + "\n";
    body += "\t\tendchannel\n";
    body += "\t\tsamples_uv " + std::to_string(d.nu) + " " + std::to_string(d.nv) + "\n";
    body += "\t\tsamples_st " + std::to_string(d.ns) + " " + std::to_string(d.nt) + "\n";
    geometry("geometry_uv", d.uv);
    geometry("geometry_st", d.st);
    body += "\tendsegment # " + std::to_string(d.id) + "\n";
    offset += size;
    sizes.push_back(size);
  }
  text += "datasize " + std::to_string(offset) + "\n\n";
  text += "bgnlightfield 1\n" + body + "endlightfield # 1\nendheader\n";
  uint64_t header = options.header_bytes ? options.header_bytes
                                         : std::max<uint64_t>(4096, 2000 * uint64_t(pack.slabs.size()));
  if (text.size() + 1 > header)
    return InvalidArgument("write_lif: the header needs " + std::to_string(text.size() + 1) + " bytes, " +
                           std::to_string(header) + " reserved");
  text.resize(header - 1, ' ');
  text.push_back('\0');
  SLF_ASSIGN_OR_RETURN(auto out, AtomicFile::Create(path));
  SLF_RETURN_IF_ERROR(out->write(text.data(), text.size()));
  for (const auto& slab : pack.slabs) {
    const auto& d = slab.description();
    const int ch = d.channels();
    std::vector<uint8_t> buf(size_t(d.ns) * d.nt * ch);
    for (int u = 0; u < d.nu; ++u)
      for (int v = 0; v < d.nv; ++v) {
        for (int a = 0; a < d.ns; ++a)
          for (int b = 0; b < d.nt; ++b) {
            size_t i = options.order == LifSampleOrder::kTFastest ? (size_t(a) * d.nt + b) : (size_t(b) * d.ns + a);
            for (int c = 0; c < ch; ++c) buf[i * ch + c] = to_u8(slab.sample(u, v, a, b, c));
          }
        SLF_RETURN_IF_ERROR(out->write(buf.data(), buf.size()));
      }
  }
  return out->commit();
}

}  // namespace slf
