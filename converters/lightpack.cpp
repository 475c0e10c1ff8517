#include "converters/lightpack.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <mutex>

#include "converters/slab_geometry.h"
#include "converters/text_tokens.h"
#include "format/core/checked.h"
#include "format/core/file_io.h"
#include "format/core/parallel.h"

namespace slf {
namespace fs = std::filesystem;

// ---- LightSlab --------------------------------------------------------------------------

StatusOr<LightSlab> LightSlab::Create(SlabDescription description, SampleStorage storage, uint64_t max_samples) {
  const auto& d = description;
  if (d.nu <= 0 || d.nv <= 0 || d.ns <= 0 || d.nt <= 0)
    return InvalidArgument("slab " + std::to_string(d.id) + ": sample counts must be positive");
  if (d.format != SlabFormat::kRgb && d.format != SlabFormat::kRgba)
    return InvalidArgument("slab " + std::to_string(d.id) + ": FORMAT must be RGB or RGBA");
  auto count = checked_mul(uint64_t(d.nu) * uint64_t(d.nv), uint64_t(d.ns) * uint64_t(d.nt));
  auto values = count ? checked_mul(*count, uint64_t(d.channels())) : std::nullopt;
  if (!values || *count > max_samples)
    return LimitExceeded("slab " + std::to_string(d.id) + ": " + std::to_string(d.nu) + "x" + std::to_string(d.nv) +
                         " images of " + std::to_string(d.ns) + "x" + std::to_string(d.nt) +
                         " exceed the limit of " + std::to_string(max_samples) + " samples");
  LightSlab slab;
  slab.desc_ = std::move(description);
  slab.storage_ = storage;
  switch (storage) {
    case SampleStorage::kU8: slab.u8_.assign(*values, 0); break;
    case SampleStorage::kU16: slab.u16_.assign(*values, 0); break;
    case SampleStorage::kF32: slab.f32_.assign(*values, 0.0f); break;
  }
  return slab;
}

uint64_t LightSlab::sample_bytes() const {
  return u8_.size() + u16_.size() * 2 + f32_.size() * 4;
}

void LightSlab::set_sample(int u, int v, int s, int t, const float* channels) {
  size_t i = index(u, v, s, t);
  for (int c = 0; c < desc_.channels(); ++c) {
    float x = std::isnan(channels[c]) ? 0.0f : channels[c];
    switch (storage_) {
      case SampleStorage::kU8: u8_[i + c] = uint8_t(std::lround(std::clamp(x, 0.0f, 1.0f) * 255.0f)); break;
      case SampleStorage::kU16: u16_[i + c] = uint16_t(std::lround(std::clamp(x, 0.0f, 1.0f) * 65535.0f)); break;
      case SampleStorage::kF32: f32_[i + c] = x; break;
    }
  }
}

Image LightSlab::image(int u, int v, RowOrder rows) const {
  Image img;
  img.width = desc_.ns;
  img.height = desc_.nt;
  img.channels = desc_.channels();
  img.source_bits = storage_ == SampleStorage::kU8 ? 8 : storage_ == SampleStorage::kU16 ? 16 : 32;
  img.source_float = storage_ == SampleStorage::kF32;
  img.data.resize(size_t(img.width) * img.height * img.channels);
  for (int row = 0; row < desc_.nt; ++row) {
    int t = rows == RowOrder::kTopFirst ? desc_.nt - 1 - row : row;
    for (int s = 0; s < desc_.ns; ++s)
      for (int c = 0; c < img.channels; ++c)
        img.data[(size_t(row) * img.width + s) * img.channels + c] = sample(u, v, s, t, c);
  }
  return img;
}

Status LightSlab::set_image(int u, int v, const Image& picture, RowOrder rows) {
  if (u < 0 || u >= desc_.nu || v < 0 || v >= desc_.nv)
    return OutOfRange("image (" + std::to_string(u) + ", " + std::to_string(v) + ") is outside the slab");
  if (picture.width != desc_.ns || picture.height != desc_.nt)
    return InvalidArgument("image is " + std::to_string(picture.width) + "x" + std::to_string(picture.height) +
                           ", SAMPLES_ST says " + std::to_string(desc_.ns) + "x" + std::to_string(desc_.nt));
  if (picture.channels < 1 || picture.channels > 4 ||
      picture.data.size() != size_t(picture.width) * picture.height * picture.channels)
    return InvalidArgument("image has an invalid channel layout");
  for (int row = 0; row < desc_.nt; ++row) {
    int t = rows == RowOrder::kTopFirst ? desc_.nt - 1 - row : row;
    for (int s = 0; s < desc_.ns; ++s) {
      const float* px = &picture.data[(size_t(row) * picture.width + s) * picture.channels];
      float rgba[4];
      if (picture.channels <= 2) {
        rgba[0] = rgba[1] = rgba[2] = px[0];
        rgba[3] = picture.channels == 2 ? px[1] : 1.0f;
      } else {
        rgba[0] = px[0];
        rgba[1] = px[1];
        rgba[2] = px[2];
        rgba[3] = picture.channels == 4 ? px[3] : 1.0f;
      }
      set_sample(u, v, s, t, rgba);
    }
  }
  return Status::Ok();
}

// ---- .lid parsing -------------------------------------------------------------------------

namespace {

std::string upper(std::string s) {
  for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

struct SlabInProgress {
  SlabDescription desc;
  int line = 0;
  bool has_uv = false, has_st = false, has_samples_uv = false, has_samples_st = false, has_format = false;
};

}  // namespace

StatusOr<std::vector<SlabDescription>> parse_lid_text(std::string_view text, const std::string& file_name,
                                                       const LidLimits& limits) {
  TokenStream ts(text, file_name);
  std::vector<SlabInProgress> slabs;

  auto finish = [&](SlabInProgress& s) -> Status {
    const char* missing = !s.has_uv ? "SLAB_UV" : !s.has_st ? "SLAB_ST" : !s.has_samples_uv ? "SAMPLES_UV"
                          : !s.has_samples_st ? "SAMPLES_ST" : nullptr;
    if (missing)
      return FormatError(ts.where(s.line) + "SLAB " + std::to_string(s.desc.id) + ": missing " + missing);
    auto geometry = SlabGeometry::Create(s.desc, SlabConventions{});
    if (!geometry.ok())
      return FormatError(ts.where(s.line) + "SLAB " + std::to_string(s.desc.id) + ": " + geometry.status().message());
    return Status::Ok();
  };

  while (!ts.done()) {
    const Token& key = ts.next();
    std::string k = upper(key.text);
    if (k == "SLAB") {
      if (!slabs.empty()) SLF_RETURN_IF_ERROR(finish(slabs.back()));
      if (int(slabs.size()) >= limits.max_slabs)
        return LimitExceeded(ts.where(key.line) + "SLAB: more than " + std::to_string(limits.max_slabs) + " slabs");
      SlabInProgress s;
      s.line = key.line;
      SLF_ASSIGN_OR_RETURN(int64_t id, ts.integer(key.line, "SLAB", "a slab id and a basename", 0, limits.max_slabs - 1));
      s.desc.id = int(id);
      for (const auto& other : slabs)
        if (other.desc.id == s.desc.id)
          return FormatError(ts.where(key.line) + "SLAB: id " + std::to_string(id) + " is already used on line " +
                             std::to_string(other.line));
      SLF_ASSIGN_OR_RETURN(s.desc.basename, ts.word(key.line, "SLAB", "a basename after the id"));
      slabs.push_back(std::move(s));
      continue;
    }
    if (slabs.empty())
      return FormatError(ts.where(key.line) + "expected SLAB before \"" + key.text + "\"");
    SlabInProgress& s = slabs.back();
    auto duplicate = [&](bool& seen) -> Status {
      if (seen) return FormatError(ts.where(key.line) + k + ": given twice for SLAB " + std::to_string(s.desc.id));
      seen = true;
      return Status::Ok();
    };
    if (k == "SLAB_UV" || k == "SLAB_ST") {
      SLF_RETURN_IF_ERROR(duplicate(k == "SLAB_UV" ? s.has_uv : s.has_st));
      SLF_RETURN_IF_ERROR(read_quad(ts, key.line, k, k == "SLAB_UV" ? &s.desc.uv : &s.desc.st));
    } else if (k == "SAMPLES_UV" || k == "SAMPLES_ST") {
      bool uv = k == "SAMPLES_UV";
      SLF_RETURN_IF_ERROR(duplicate(uv ? s.has_samples_uv : s.has_samples_st));
      int limit = uv ? limits.max_samples_uv : limits.max_samples_st;
      SLF_ASSIGN_OR_RETURN(auto pair, ts.integer_pair(key.line, k, 1, limit));
      (uv ? s.desc.nu : s.desc.ns) = int(pair.first);
      (uv ? s.desc.nv : s.desc.nt) = int(pair.second);
    } else if (k == "FORMAT") {
      SLF_RETURN_IF_ERROR(duplicate(s.has_format));
      SLF_ASSIGN_OR_RETURN(std::string f, ts.word(key.line, "FORMAT", "RGB or RGBA"));
      std::string fu = upper(f);
      if (fu == "RGB") s.desc.format = SlabFormat::kRgb;
      else if (fu == "RGBA") s.desc.format = SlabFormat::kRgba;
      else return FormatError(ts.where(key.line) + "FORMAT: expected RGB or RGBA, got \"" + f + "\"");
    } else {
      return FormatError(ts.where(key.line) + "unknown keyword \"" + key.text + "\"");
    }
  }
  if (slabs.empty()) return FormatError("'" + file_name + "': no SLAB in the file");
  SLF_RETURN_IF_ERROR(finish(slabs.back()));
  std::vector<SlabDescription> out;
  for (auto& s : slabs) out.push_back(std::move(s.desc));
  return out;
}

StatusOr<std::vector<SlabDescription>> parse_lid(const std::string& path, const LidLimits& limits) {
  auto bytes = read_file(path, limits.max_file_bytes);
  if (!bytes.ok()) return bytes.status();
  std::string_view text(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  return parse_lid_text(text, path, limits);
}

std::string format_lid(const std::vector<SlabDescription>& slabs) {
  std::string out = "# LIF1.0 lightpack description written by slf\n";
  auto quad = [&](const char* key, const SlabQuad& q) {
    out += key;
    out += '\n';
    for (const auto& c : q) {
      out += '\t';
      for (double v : {c.x, c.y, c.z, c.w}) {
        out += format_number(v);
        out += ' ';
      }
      out += '\t';
      out += format_number(c.s);
      out += ' ';
      out += format_number(c.t);
      out += '\n';
    }
  };
  for (const auto& s : slabs) {
    out += "\nSLAB\t" + std::to_string(s.id) + " " + s.basename + "\n";
    quad("SLAB_UV", s.uv);
    quad("SLAB_ST", s.st);
    out += "SAMPLES_UV\t" + std::to_string(s.nu) + " " + std::to_string(s.nv) + "\n";
    out += "SAMPLES_ST\t" + std::to_string(s.ns) + " " + std::to_string(s.nt) + "\n";
    out += std::string("FORMAT\t") + (s.format == SlabFormat::kRgba ? "RGBA" : "RGB") + "\n";
  }
  return out;
}

// ---- loading and writing packs -------------------------------------------------------------

std::string slab_image_path(const std::string& root, const SlabDescription& slab, int u, int v,
                            const std::string& extension) {
  std::string name = slab.basename + "." + std::to_string(u) + "." + std::to_string(v) + "." + extension;
  if (root.empty() || fs::path(slab.basename).is_absolute()) return name;
  return (fs::path(root) / name).string();
}

namespace {

SampleStorage storage_for(const Image& img) {
  if (img.source_float) return SampleStorage::kF32;
  return img.source_bits > 8 ? SampleStorage::kU16 : SampleStorage::kU8;
}
int storage_rank(SampleStorage s) { return s == SampleStorage::kU8 ? 0 : s == SampleStorage::kU16 ? 1 : 2; }

StatusOr<std::string> find_image(const std::string& root, const SlabDescription& slab, int u, int v,
                                 const std::vector<std::string>& extensions) {
  for (const auto& ext : extensions) {
    std::string p = slab_image_path(root, slab, u, v, ext);
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p;
  }
  std::string tried;
  for (const auto& ext : extensions) tried += (tried.empty() ? "" : ", ") + ext;
  return NotFound("slab " + std::to_string(slab.id) + ": image '" + slab_image_path(root, slab, u, v, "<ext>") +
                  "' not found (tried extensions " + tried + ")");
}

}  // namespace

StatusOr<LightPack> load_lid_slabs(const std::vector<SlabDescription>& slabs, const std::string& root,
                                   const std::string& origin, const LidLoadOptions& options) {
  LightPack pack;
  pack.conventions = options.conventions;
  pack.origin = origin;
  for (const auto& desc : slabs) {
    SLF_ASSIGN_OR_RETURN(std::string first_path, find_image(root, desc, 0, 0, options.extensions));
    auto first = read_image(first_path, options.image_limits);
    if (!first.ok()) return first.status().with_context("slab " + std::to_string(desc.id));
    SampleStorage storage = storage_for(*first);
    SLF_ASSIGN_OR_RETURN(LightSlab slab, LightSlab::Create(desc, storage));
    std::mutex error_mutex;
    Status error;
    std::atomic<bool> failed{false};
    auto load_one = [&](int64_t i) {
      if (failed.load()) return;
      int u = int(i / desc.nv), v = int(i % desc.nv);
      Status st;
      std::string path;
      auto found = find_image(root, desc, u, v, options.extensions);
      if (!found.ok()) {
        st = found.status();
      } else {
        path = *found;
        auto img = i == 0 ? std::move(first) : read_image(path, options.image_limits);
        if (!img.ok()) {
          st = img.status().with_context("slab " + std::to_string(desc.id));
        } else if (storage_rank(storage_for(*img)) > storage_rank(storage)) {
          st = InvalidArgument("'" + path + "': slab " + std::to_string(desc.id) + ": image holds " +
                               std::to_string(img->source_bits) + (img->source_float ? "-bit float" : "-bit") +
                               " samples but image 0.0 fixed a narrower type; use one depth for a slab");
        } else {
          st = slab.set_image(u, v, *img, options.conventions.rows);
          if (!st.ok()) st = InvalidArgument("'" + path + "': slab " + std::to_string(desc.id) + ": " + st.message());
        }
      }
      if (!st.ok()) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!failed.exchange(true)) error = st;
      }
    };
    // Image 0 first: it was read already and moves into place.
    load_one(0);
    parallel_for(1, int64_t(desc.nu) * desc.nv, load_one, options.threads);
    if (failed.load()) return error;
    pack.slabs.push_back(std::move(slab));
  }
  return pack;
}

StatusOr<LightPack> load_lid(const std::string& path, const LidLoadOptions& options) {
  SLF_ASSIGN_OR_RETURN(auto slabs, parse_lid(path, options.limits));
  std::string root = options.image_root;
  if (root.empty()) root = fs::path(path).parent_path().string();
  return load_lid_slabs(slabs, root, path, options);
}

Status write_lid(const std::string& path, const LightPack& pack, const LidWriteOptions& options) {
  if (pack.slabs.empty()) return InvalidArgument("write_lid: the pack has no slabs");
  std::vector<SlabDescription> descs;
  for (const auto& s : pack.slabs) {
    const auto& b = s.description().basename;
    fs::path bp(b);
    bool bad = b.empty() || bp.is_absolute();
    for (const auto& part : bp) bad = bad || part == "..";
    if (bad)
      return InvalidArgument("write_lid: slab " + std::to_string(s.description().id) + ": basename \"" + b +
                             "\" must be a relative path without \"..\"");
    descs.push_back(s.description());
  }
  fs::path root = fs::path(path).parent_path();
  for (const auto& d : descs) {
    fs::path dir = (root / d.basename).parent_path();
    std::error_code ec;
    if (!dir.empty()) fs::create_directories(dir, ec);
    if (ec) return IoError("write_lid: cannot create '" + dir.string() + "': " + ec.message());
  }
  ImageWriteOptions wopt;
  wopt.bits = options.bits;
  for (const auto& slab : pack.slabs) {
    const auto& d = slab.description();
    std::mutex error_mutex;
    Status error;
    parallel_for(0, int64_t(d.nu) * d.nv, [&](int64_t i) {
      int u = int(i / d.nv), v = int(i % d.nv);
      Image img = slab.image(u, v, options.conventions.rows);
      Status st = write_image(slab_image_path(root.string(), d, u, v, options.extension), img, wopt);
      if (!st.ok()) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error.ok()) error = st;
      }
    }, options.threads);
    SLF_RETURN_IF_ERROR(error);
  }
  std::string text = format_lid(descs);
  return write_file_atomic(path, text.data(), text.size());
}

}  // namespace slf

namespace slf {

bool LightPack::is_held_out(int u, int v) const {
  for (const auto& c : held_out)
    if (c[0] == u && c[1] == v) return true;
  return false;
}

Status hold_out_cameras(LightPack& pack, const std::vector<std::array<int, 2>>& cameras) {
  for (const auto& c : cameras) {
    for (const LightSlab& slab : pack.slabs) {
      const SlabDescription& d = slab.description();
      if (c[0] < 0 || c[1] < 0 || c[0] >= d.nu || c[1] >= d.nv)
        return InvalidArgument("hold-out camera " + std::to_string(c[0]) + "," + std::to_string(c[1]) +
                               " is outside slab " + std::to_string(d.id) + " (" + std::to_string(d.nu) + " x " +
                               std::to_string(d.nv) + " cameras)");
    }
    if (!pack.is_held_out(c[0], c[1])) pack.held_out.push_back(c);
  }
  for (LightSlab& slab : pack.slabs) {
    const SlabDescription& d = slab.description();
    for (const auto& c : cameras) {
      const int nb[4][2] = {{c[0] - 1, c[1]}, {c[0] + 1, c[1]}, {c[0], c[1] - 1}, {c[0], c[1] + 1}};
      std::vector<std::array<int, 2>> use;
      for (const auto& n : nb)
        if (n[0] >= 0 && n[1] >= 0 && n[0] < d.nu && n[1] < d.nv && !pack.is_held_out(n[0], n[1]))
          use.push_back({n[0], n[1]});
      if (use.empty())
        return InvalidArgument("hold-out camera " + std::to_string(c[0]) + "," + std::to_string(c[1]) + " of slab " +
                               std::to_string(d.id) + " has no camera left beside it to fill its place");
      const int channels = d.channels();
      for (int t = 0; t < d.nt; ++t)
        for (int s = 0; s < d.ns; ++s) {
          float acc[4] = {0, 0, 0, 0};
          for (const auto& n : use)
            for (int k = 0; k < channels; ++k) acc[k] += slab.sample(n[0], n[1], s, t, k);
          for (int k = 0; k < channels; ++k) acc[k] /= float(use.size());
          slab.set_sample(c[0], c[1], s, t, acc);
        }
    }
  }
  return Status::Ok();
}

}  // namespace slf
