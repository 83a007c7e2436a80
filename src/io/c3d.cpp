// C3D (https://www.c3d.org/HTML/default.htm): 512-byte header block, parameter
// section, then frames of points (and analog samples, skipped here).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <filesystem>
#include <map>
#include <numeric>
#include <optional>

#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/input.h"
#include "fingertrack/core/rigid.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/io/part_file.h"

namespace ft {

namespace {

enum class Proc { Intel = 84, Dec = 85, Mips = 86 };

struct Param {
  std::string name;               // "GROUP:NAME", for errors
  int8_t type = 0;                // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::vector<uint8_t> data;      // raw bytes in file order
  uint64_t offset = 0;            // byte where the data starts, for errors
};

// Bytes [base, base + size) of a file of file_size bytes; offsets are the file's, so errors
// name the byte in the file. The data section is read in chunks, never the whole file at once.
class Reader {
 public:
  Reader(std::string path, std::vector<uint8_t> bytes, uint64_t base, uint64_t file_size)
      : path_(std::move(path)), b_(std::move(bytes)), base_(base), file_size_(file_size) {}

  void need(uint64_t at, uint64_t n, const char* what) const {
    if (at + n > file_size_)
      fail_at_byte(path_, at, std::string("file ends (at byte ") + std::to_string(file_size_) + ") inside " + what);
    if (at < base_ || at + n > base_ + b_.size())
      fail_at_byte(path_, at, std::string(what) + " lies outside the header and parameter blocks (bytes 0-" +
                                  std::to_string(base_ + b_.size()) + ") that the header declares");
  }
  uint8_t u8(uint64_t at) const {
    need(at, 1, "a byte");
    return b_[at - base_];
  }
  int16_t i16(uint64_t at) const {
    need(at, 2, "a 16-bit word");
    return i16_unchecked(at);
  }
  float f32(uint64_t at) const {
    need(at, 4, "a float");
    return f32_unchecked(at);
  }
  /// For loops over a range that need() has checked once.
  int16_t i16_unchecked(uint64_t at) const {
    const uint8_t* c = &b_[at - base_];
    uint16_t v = proc_ == Proc::Mips ? static_cast<uint16_t>(c[0] << 8 | c[1]) : static_cast<uint16_t>(c[1] << 8 | c[0]);
    return static_cast<int16_t>(v);
  }
  float f32_unchecked(uint64_t at) const {
    const uint8_t* c = &b_[at - base_];
    uint32_t bits;
    if (proc_ == Proc::Mips) {
      bits = uint32_t(c[0]) << 24 | uint32_t(c[1]) << 16 | uint32_t(c[2]) << 8 | c[3];
    } else if (proc_ == Proc::Dec) {
      // VAX F-float: swap the 16-bit halves into IEEE layout; the exponent bias differs by 2.
      bits = uint32_t(c[1]) << 24 | uint32_t(c[0]) << 16 | uint32_t(c[3]) << 8 | c[2];
      float f;
      std::memcpy(&f, &bits, 4);
      return f / 4.0f;
    } else {
      bits = uint32_t(c[3]) << 24 | uint32_t(c[2]) << 16 | uint32_t(c[1]) << 8 | c[0];
    }
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }
  void set_proc(Proc p) { proc_ = p; }
  Proc proc() const { return proc_; }
  /// Size of the whole file.
  uint64_t size() const { return file_size_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<uint8_t> b_;
  uint64_t base_ = 0, file_size_ = 0;
  Proc proc_ = Proc::Intel;
};

// Bytes [at, at + n) of the file (n clamped to its end).
std::vector<uint8_t> read_bytes(std::ifstream& in, const std::string& path, uint64_t at, uint64_t n) {
  std::vector<uint8_t> b(n);
  in.clear();
  in.seekg(static_cast<std::streamoff>(at));
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(n));
  if (static_cast<uint64_t>(in.gcount()) != n) fail_at_byte(path, at + static_cast<uint64_t>(in.gcount()), "read failed");
  return b;
}

std::string to_upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string rtrim(std::string s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

struct Params {
  std::map<std::string, Param> p;  // "GROUP:NAME"
  const Param* get(const std::string& g, const std::string& n) const {
    auto it = p.find(g + ":" + n);
    return it == p.end() ? nullptr : &it->second;
  }
};

std::vector<std::string> strings(const Param& p) {
  std::vector<std::string> out;
  if (p.type != -1) return out;
  if (p.dims.empty()) {
    out.push_back(rtrim(std::string(p.data.begin(), p.data.end())));
    return out;
  }
  const size_t len = static_cast<size_t>(p.dims[0]);
  size_t count = 1;
  for (size_t i = 1; i < p.dims.size(); ++i) count *= static_cast<size_t>(p.dims[i]);
  // read_params stored exactly len * count bytes; a zero-length string array has no entries.
  if (len == 0 || len * count > p.data.size()) return out;
  for (size_t i = 0; i < count; ++i)
    out.push_back(rtrim(std::string(p.data.begin() + i * len, p.data.begin() + (i + 1) * len)));
  return out;
}

size_t count(const Param& p);

// Value i of a numeric parameter: one with fewer values is an error, never the bytes of the
// parameter after it.
double number(const Reader& r, const Param& p, size_t i = 0) {
  if (p.type != -1 && i >= count(p))
    fail_at_byte(r.path(), p.offset, "parameter " + p.name + " holds " + std::to_string(count(p)) + " values, value " + std::to_string(i + 1) + " is needed");
  switch (p.type) {
    case 1: return p.data.at(i);
    case 2: return r.i16(p.offset + 2 * i);
    case 4: return r.f32(p.offset + 4 * i);
    default: fail_at_byte(r.path(), p.offset, "parameter is text where a number was expected");
  }
}

// A parameter used as a 16-bit unsigned count or block number: C3D stores them in signed
// words, and values above 32767 wrap, as every reader takes them. A float must hold a whole
// number from 0 to 65535 (converting anything else to an integer is undefined).
uint16_t word(const Reader& r, const Param& p, size_t i = 0) {
  const double v = number(r, p, i);
  if (p.type == 2) return static_cast<uint16_t>(static_cast<int>(v));
  if (!(v >= 0 && v <= 65535) || v != std::floor(v))
    fail_at_byte(r.path(), p.offset, "parameter " + p.name + " is " + std::to_string(v) + ", not a whole number from 0 to 65535");
  return static_cast<uint16_t>(v);
}

size_t count(const Param& p) {
  size_t c = 1;
  for (int d : p.dims) c *= static_cast<size_t>(d);
  return c;
}

// The parameter section from start to its end marker. Its block count is one byte, so a long
// section (thousands of point labels) says 255 or less: the section may run on to data_end,
// where the data section starts.
Params read_params(const Reader& r, uint64_t start, uint64_t data_end) {
  Params out;
  r.need(start, 4, "the parameter section header");
  const int nblocks = r.u8(start + 2);
  const uint64_t end = std::max(start + static_cast<uint64_t>(std::max(nblocks, 1)) * 512, data_end);
  std::map<int, std::string> groups;
  struct Pending {
    int gid;
    std::string name;
    Param p;
  };
  std::vector<Pending> pending;
  uint64_t at = start + 4;
  while (at + 2 <= std::min<uint64_t>(end, r.size())) {
    const int8_t nlen_raw = static_cast<int8_t>(r.u8(at));
    const int8_t id = static_cast<int8_t>(r.u8(at + 1));
    const int nlen = std::abs(nlen_raw);
    if (nlen == 0) break;
    r.need(at + 2, static_cast<uint64_t>(nlen) + 2, "a parameter name");
    std::string name;
    for (int i = 0; i < nlen; ++i) name.push_back(static_cast<char>(r.u8(at + 2 + i)));
    name = to_upper(rtrim(name));
    const uint64_t off_at = at + 2 + nlen;
    const int next = static_cast<uint16_t>(r.i16(off_at));
    uint64_t q = off_at + 2;
    if (id < 0) {
      groups[-id] = name;
    } else {
      Param p;
      p.type = static_cast<int8_t>(r.u8(q++));
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4)
        fail_at_byte(r.path(), q - 1, "parameter '" + name + "' has unknown data type " + std::to_string(p.type));
      // The C3D manual allows at most 7 dimensions; more, with each up to 255, would overflow
      // the element count and leave it disagreeing with the bytes read.
      const int nd = r.u8(q++);
      if (nd > 7)
        fail_at_byte(r.path(), q - 1, "parameter '" + name + "' has " + std::to_string(nd) + " dimensions, at most 7 are allowed");
      size_t n = 1;
      for (int i = 0; i < nd; ++i) {
        p.dims.push_back(r.u8(q++));
        n *= static_cast<size_t>(p.dims.back());
      }
      const size_t bytes = n * static_cast<size_t>(std::abs(p.type));
      r.need(q, bytes, ("the data of parameter '" + name + "'").c_str());
      p.offset = q;
      for (size_t i = 0; i < bytes; ++i) p.data.push_back(r.u8(q + i));
      pending.push_back({id, name, std::move(p)});
    }
    if (next == 0) break;
    at = off_at + static_cast<uint64_t>(next);
  }
  for (auto& pd : pending) {
    auto g = groups.find(pd.gid);
    const std::string gname = g == groups.end() ? "GROUP" + std::to_string(pd.gid) : g->second;
    pd.p.name = gname + ":" + pd.name;
    out.p[pd.p.name] = std::move(pd.p);
  }
  return out;
}

double unit_scale(const std::string& file, const std::string& u) {
  const std::string s = to_upper(u);
  if (s == "MM" || s.empty()) return 0.001;
  if (s == "M") return 1.0;
  if (s == "CM") return 0.01;
  fail_file(file, "POINT:UNITS is '" + u + "', expected mm, cm or m");
}

}  // namespace

struct C3dReader::Impl {
  std::string path;
  std::ifstream in;
  uint64_t file_size = 0;
  Proc proc = Proc::Intel;
  bool is_float = true;
  uint64_t word = 4, frame_bytes = 0, dstart = 0;
  double point_scale = 1, to_m = 0.001;
  Take layout;
  // The frames last read from the file: about 8 MB of them, so that reading a long take point
  // by point, or block by block, reads each byte of the file once.
  std::optional<Reader> chunk;
  size_t chunk_f0 = 0, chunk_n = 0;
  size_t chunk_frames = 1;
};

C3dReader::C3dReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  const uint64_t file_size = check_input_file(path, kMaxBinaryTakeBytes, "a C3D file");
  m.file_size = file_size;
  m.in.open(path, std::ios::binary);
  std::ifstream& in = m.in;
  if (!in) fail_file(path, "cannot open file");
  if (file_size < 512) fail_at_byte(path, file_size, "file is shorter than the 512-byte C3D header");
  // The header and parameter blocks stay in memory; the frames are read chunk by chunk.
  Reader r(path, read_bytes(in, path, 0, 512), 0, file_size);
  if (r.u8(1) != 0x50)
    fail_at_byte(path, 1, "not a C3D file: header byte 1 is " + std::to_string(r.u8(1)) + ", expected 80 (0x50)");
  const uint64_t pstart = (static_cast<uint64_t>(r.u8(0)) - 1) * 512;
  if (r.u8(0) == 0) fail_at_byte(path, 0, "parameter block pointer is 0");
  if (pstart + 4 > file_size) r.need(pstart, 4, "the parameter section header");
  uint64_t header_data_start = 0;
  {
    const auto ph = read_bytes(in, path, pstart + 2, 2);  // block count, processor type
    const uint64_t nblocks = ph[0];
    if (ph[1] >= 84 && ph[1] <= 86) r.set_proc(static_cast<Proc>(ph[1]));  // the header's byte order
    header_data_start = (std::max<uint64_t>(static_cast<uint16_t>(r.i16(16)), 1) - 1) * 512;
    const uint64_t head = std::min(file_size, std::max({pstart + std::max<uint64_t>(nblocks, 1) * 512, header_data_start, uint64_t{512}}));
    r = Reader(path, read_bytes(in, path, 0, head), 0, file_size);
  }
  const int proc = r.u8(pstart + 3);
  if (proc < 84 || proc > 86)
    fail_at_byte(path, pstart + 3, "unknown processor type " + std::to_string(proc) + " (expected 84 Intel, 85 DEC or 86 MIPS)");
  r.set_proc(static_cast<Proc>(proc));
  m.proc = static_cast<Proc>(proc);
  const Params P = read_params(r, pstart, std::min<uint64_t>(header_data_start, r.size()));

  const int npoints = static_cast<uint16_t>(r.i16(2));
  const int analog_per_frame = static_cast<uint16_t>(r.i16(4));
  int64_t first = static_cast<uint16_t>(r.i16(6));  // 64 bits: TRIAL's 32-bit frame numbers never overflow
  int64_t last = static_cast<uint16_t>(r.i16(8));
  double scale = r.f32(12);
  int data_start = static_cast<uint16_t>(r.i16(16));
  double rate = r.f32(20);
  if (auto p = P.get("POINT", "SCALE")) scale = number(r, *p);
  if (auto p = P.get("POINT", "RATE")) rate = number(r, *p);
  if (auto p = P.get("POINT", "DATA_START")) data_start = word(r, *p);
  if (auto p = P.get("POINT", "USED"); p && word(r, *p) != npoints)
    fail_at_byte(path, p->offset, "POINT:USED (" + std::to_string(word(r, *p)) +
                                      ") disagrees with the header's point count (" + std::to_string(npoints) + ")");
  // Long takes overflow the header's 16-bit frame numbers; TRIAL holds 32-bit ones, else the
  // count is POINT:LONG_FRAMES (Vicon) or a floating-point POINT:FRAMES (c3d.org's advice). A
  // count the file is too short for is caught below, before anything is allocated.
  if (auto s = P.get("TRIAL", "ACTUAL_START_FIELD"), e = P.get("TRIAL", "ACTUAL_END_FIELD");
      s && e && count(*s) >= 2 && count(*e) >= 2 && s->type == 2 && e->type == 2) {
    first = word(r, *s, 0) | static_cast<int64_t>(word(r, *s, 1)) << 16;
    last = word(r, *e, 0) | static_cast<int64_t>(word(r, *e, 1)) << 16;
  } else {
    const auto* lf = P.get("POINT", "LONG_FRAMES");
    const auto* pf = P.get("POINT", "FRAMES");
    const auto* n = lf && count(*lf) >= 1 ? lf : pf && pf->type == 4 && count(*pf) >= 1 ? pf : nullptr;
    if (n) {
      const double v = number(r, *n);
      if (!(v >= 1) || !(v < 4294967296.0) || v != std::floor(v))
        fail_at_byte(path, n->offset, std::string("POINT:") + (n == lf ? "LONG_FRAMES" : "FRAMES") + " is " + std::to_string(v) + ", not a frame count");
      if (v > 65535) last = first + static_cast<int64_t>(v) - 1;
    }
  }
  if (!(rate > 0) || !std::isfinite(rate)) fail_at_byte(path, 20, "point rate is " + std::to_string(rate) + ", not positive");
  if (scale == 0 || !std::isfinite(scale)) fail_at_byte(path, 12, "point scale factor is 0 or not finite");
  if (last < first) fail_at_byte(path, 8, "last frame " + std::to_string(last) + " precedes first frame " + std::to_string(first));
  if (data_start < 1) fail_at_byte(path, 16, "data start block is " + std::to_string(data_start));

  std::string units = "mm";
  if (auto p = P.get("POINT", "UNITS")) {
    auto s = strings(*p);
    if (!s.empty()) units = s[0];
  }
  m.to_m = unit_scale(path, units);

  std::vector<std::string> labels;
  // More than 255 points: LABELS, LABELS2, LABELS3, ... (C3D's dimension limit).
  for (int k = 1;; ++k) {
    const auto* p = P.get("POINT", k == 1 ? std::string("LABELS") : "LABELS" + std::to_string(k));
    if (!p) break;
    for (auto& s : strings(*p)) labels.push_back(s);
  }
  labels.resize(static_cast<size_t>(std::max<int>(npoints, static_cast<int>(labels.size()))));
  for (int i = 0; i < npoints; ++i)
    if (labels[i].empty()) labels[i] = "Point" + std::to_string(i + 1);

  m.is_float = scale < 0;
  m.word = m.is_float ? 4 : 2;
  m.point_scale = std::abs(scale);
  const size_t frames = static_cast<size_t>(last - first + 1);
  m.frame_bytes = (static_cast<uint64_t>(npoints) * 4 + analog_per_frame) * m.word;
  m.dstart = (static_cast<uint64_t>(data_start) - 1) * 512;
  const uint64_t need_end = m.dstart + m.frame_bytes * frames;
  if (need_end > r.size()) {
    const uint64_t whole = r.size() > m.dstart ? (r.size() - m.dstart) / std::max<uint64_t>(m.frame_bytes, 1) : 0;
    fail_at_byte(path, r.size(),
                 "file is truncated: " + std::to_string(frames) + " frames need " + std::to_string(need_end) +
                     " bytes, the file has " + std::to_string(r.size()) + " (frame " + std::to_string(whole) +
                     " is incomplete)");
  }
  m.chunk_frames = std::max<size_t>(1, (8u << 20) / std::max<uint64_t>(m.frame_bytes, 1));

  Take& t = m.layout;
  t.source = path;
  t.format = std::string("c3d (") + (proc == 84 ? "Intel" : proc == 85 ? "DEC" : "MIPS") + ", " +
             (m.is_float ? "float" : "integer") + ")";
  t.rate = rate;
  t.frames = frames;
  t.start_time = static_cast<double>(first - 1) / rate;
  t.meta["units"] = units;
  t.meta["first_frame"] = std::to_string(first);
  // Which axes a viewer puts across and up the screen (kept, so that a take written back says the same).
  for (const char* axis : {"X_SCREEN", "Y_SCREEN"})
    if (auto p = P.get("POINT", axis)) {
      auto v = strings(*p);
      if (!v.empty() && !v[0].empty()) t.meta[std::string("c3d.") + axis] = v[0];
    }
  if (analog_per_frame) t.meta["analog_values_per_frame"] = std::to_string(analog_per_frame);
  for (int i = 0; i < npoints; ++i) {
    MarkerTrack mt;
    mt.name = labels[i];
    mt.labelled = !(iequals(mt.name.substr(0, std::min<size_t>(mt.name.size(), 9)), "Unlabeled"));
    mt.p.resize(frames);
    t.markers.push_back(std::move(mt));
  }

  // Rigid bodies this project wrote: definitions in the FINGERTRACK group (their poses are
  // solved from the markers once those are read: read_c3d).
  if (auto names = P.get("FINGERTRACK", "RIGID_BODIES")) {
    const auto bodies = strings(*names);
    for (size_t b = 0; b < bodies.size(); ++b) {
      const std::string k = "BODY" + std::to_string(b + 1);
      const Param* mk = P.get("FINGERTRACK", k + "_MARKERS");
      const Param* df = P.get("FINGERTRACK", k + "_DEF");
      if (!mk || !df) fail_file(path, "FINGERTRACK:" + k + "_MARKERS or _DEF missing for rigid body '" + bodies[b] + "'");
      const auto ms = strings(*mk);
      if (count(*df) != 3 * ms.size())
        fail_at_byte(path, df->offset, "FINGERTRACK:" + k + "_DEF holds " + std::to_string(count(*df)) + " values for " +
                                           std::to_string(ms.size()) + " markers");
      RigidBodyTrack body;
      body.name = bodies[b];
      body.origin = "file";
      for (size_t i = 0; i < ms.size(); ++i) {
        const std::string label = ms[i];
        const auto pos = label.rfind(':');
        body.definition.push_back({pos == std::string::npos ? label : label.substr(pos + 1),
                                   Vec3(number(r, *df, 3 * i), number(r, *df, 3 * i + 1), number(r, *df, 3 * i + 2))});
      }
      t.rigid_bodies.push_back(std::move(body));
    }
    if (auto mkeys = P.get("FINGERTRACK", "META_KEYS"), mvals = P.get("FINGERTRACK", "META_VALUES"); mkeys && mvals) {
      const auto ks = strings(*mkeys), vs = strings(*mvals);
      for (size_t i = 0; i < std::min(ks.size(), vs.size()); ++i) t.meta[ks[i]] = vs[i];
    }
  }
}

C3dReader::~C3dReader() = default;
C3dReader::C3dReader(C3dReader&&) noexcept = default;

const Take& C3dReader::layout() const noexcept { return impl_->layout; }

size_t C3dReader::chunk_frames() const noexcept { return impl_->chunk_frames; }

void C3dReader::read(size_t f0, size_t n, std::span<const size_t> points, Vec3* out) {
  Impl& m = *impl_;
  const size_t frames = m.layout.frames, npoints = m.layout.markers.size();
  if (f0 > frames || n > frames - f0)
    throw std::out_of_range(m.path + ": frames " + std::to_string(f0) + " to " + std::to_string(f0 + n) + " asked of a take of " + std::to_string(frames));
  for (const size_t i : points)
    if (i >= npoints) throw std::out_of_range(m.path + ": point " + std::to_string(i) + " asked of a take of " + std::to_string(npoints) + " points");
  for (size_t done = 0; done < n;) {
    const size_t f = f0 + done;
    if (!m.chunk || f < m.chunk_f0 || f >= m.chunk_f0 + m.chunk_n) {
      m.chunk_f0 = f;
      m.chunk_n = std::min(m.chunk_frames, frames - f);
      const uint64_t base = m.dstart + f * m.frame_bytes;
      m.chunk.reset();  // the old chunk's bytes go before the new ones come
      m.chunk.emplace(m.path, read_bytes(m.in, m.path, base, m.chunk_n * m.frame_bytes), base, m.file_size);
      m.chunk->need(base, m.chunk_n * m.frame_bytes, "the frames");
      m.chunk->set_proc(m.proc);
    }
    const Reader& d = *m.chunk;
    const size_t nf = std::min(n - done, m.chunk_f0 + m.chunk_n - f);
    for (size_t k = 0; k < points.size(); ++k) {
      const size_t i = points[k];
      Vec3* o = out + k * n + done;
      for (size_t j = 0; j < nf; ++j) {
        const uint64_t at = m.dstart + (f + j) * m.frame_bytes + static_cast<uint64_t>(i) * 4 * m.word;
        double x, y, z, res;
        if (m.is_float) {
          x = d.f32_unchecked(at), y = d.f32_unchecked(at + 4), z = d.f32_unchecked(at + 8), res = d.f32_unchecked(at + 12);
          if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
            fail_at_byte(m.path, at, "frame " + std::to_string(f + j) + ", point '" + m.layout.markers[i].name + "' is not a finite number");
        } else {
          const double ps = m.point_scale;
          x = d.i16_unchecked(at) * ps, y = d.i16_unchecked(at + 2) * ps, z = d.i16_unchecked(at + 4) * ps, res = d.i16_unchecked(at + 6);
        }
        // A negative residual word marks a point as not seen in this frame.
        o[j] = res >= 0 ? Vec3(Vec3(x, y, z) * m.to_m) : nan_vec();
      }
    }
    done += nf;
  }
}

Take read_c3d(const std::string& path, const ReadProgress& progress) {
  C3dReader reader(path);
  Take t = reader.layout();
  const size_t frames = t.frames, npoints = t.markers.size();
  std::vector<size_t> all(npoints);
  std::iota(all.begin(), all.end(), size_t{0});
  // Blocks of 64 frames, point by point: each track is appended to in order (writing thousands
  // of tracks a frame at a time thrashes the TLB).
  constexpr size_t kBlock = 64;
  std::vector<Vec3> buf(npoints * kBlock);
  const uint64_t bytes = progress ? std::filesystem::file_size(path) : 0;
  for (size_t f0 = 0; f0 < frames; f0 += kBlock) {
    if (progress) progress(static_cast<uint64_t>(static_cast<double>(bytes) * static_cast<double>(f0) / static_cast<double>(frames)), bytes);
    const size_t nb = std::min(kBlock, frames - f0);
    reader.read(f0, nb, all, buf.data());
    for (size_t i = 0; i < npoints; ++i) {
      auto& track = t.markers[i].p;
      const Vec3* b = buf.data() + i * nb;
      for (size_t j = 0; j < nb; ++j)
        if (finite(b[j])) track.set(f0 + j, b[j]);
    }
  }
  for (auto& m : t.markers) m.p.shrink_to_fit();  // tracks grew by doubling
  for (auto& body : t.rigid_bodies) try {
      resolve_from_definition(t, body);
    } catch (const std::invalid_argument& e) {
      fail_file(path, e.what());
    }
  return t;
}

namespace {

// Encodes 16-bit words and floats in Intel (little-endian) or MIPS (big-endian) order.
class Writer {
 public:
  explicit Writer(bool big = false) : big_(big) {}
  void u8(uint8_t v) { b.push_back(v); }
  void i16(int v) {
    const uint8_t lo = static_cast<uint8_t>(v & 0xff), hi = static_cast<uint8_t>((v >> 8) & 0xff);
    if (big_) b.push_back(hi), b.push_back(lo);
    else b.push_back(lo), b.push_back(hi);
  }
  void put16(size_t pos, int v) {
    const uint8_t lo = static_cast<uint8_t>(v & 0xff), hi = static_cast<uint8_t>((v >> 8) & 0xff);
    b[pos] = big_ ? hi : lo;
    b[pos + 1] = big_ ? lo : hi;
  }
  void f32(float f) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(bits >> (8 * (big_ ? 3 - i : i))));
  }
  void put32(size_t pos, float f) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    for (int i = 0; i < 4; ++i) b[pos + i] = static_cast<uint8_t>(bits >> (8 * (big_ ? 3 - i : i)));
  }
  void pad_to(size_t n) { b.resize(n, 0); }
  bool big() const { return big_; }
  std::vector<uint8_t> b;

 private:
  bool big_;
};

struct PDef {
  std::string name;
  int8_t type;
  std::vector<int> dims;
  std::vector<uint8_t> data;
};

PDef p_int(bool big, const std::string& n, std::vector<int> vals, bool scalar = true) {
  PDef p{n, 2, {}, {}};
  if (!scalar || vals.size() != 1) p.dims = {static_cast<int>(vals.size())};
  Writer w(big);
  for (int v : vals) w.i16(v);
  p.data = w.b;
  return p;
}
PDef p_float(bool big, const std::string& n, const std::vector<float>& vals, std::vector<int> dims = {}) {
  PDef p{n, 4, std::move(dims), {}};
  if (p.dims.empty() && vals.size() != 1) p.dims = {static_cast<int>(vals.size())};
  Writer w(big);
  for (float v : vals) w.f32(v);
  p.data = w.b;
  return p;
}
PDef p_strings(const std::string& n, const std::vector<std::string>& vals) {
  size_t len = 1;
  for (const auto& s : vals) len = std::max(len, s.size());
  PDef p{n, -1, {static_cast<int>(len), static_cast<int>(vals.size())}, {}};
  for (const auto& s : vals) {
    std::string c = s;
    c.resize(len, ' ');
    p.data.insert(p.data.end(), c.begin(), c.end());
  }
  return p;
}

void check_param(const std::string& path, const PDef& p) {
  for (int d : p.dims)
    if (d > 255) fail_file(path, "cannot write C3D parameter " + p.name + ": dimension " + std::to_string(d) + " exceeds 255");
  if (p.data.size() > 32000) fail_file(path, "cannot write C3D parameter " + p.name + ": too large");
}

// Splits a list into chunks of 255 for LABELS, LABELS2, ... (C3D's dimension limit).
void add_chunked(std::vector<PDef>& ps, const std::string& base, const std::vector<std::string>& v) {
  for (size_t c = 0; c * 255 < std::max<size_t>(v.size(), 1); ++c) {
    std::vector<std::string> chunk(v.begin() + static_cast<long>(c * 255),
                                   v.begin() + static_cast<long>(std::min(v.size(), (c + 1) * 255)));
    ps.push_back(p_strings(c == 0 ? base : base + std::to_string(c + 1), chunk));
  }
}

}  // namespace

namespace {

// C3D's header and parameters from the layout, then the frames as they come, in blocks.
class C3dWriter final : public TakeWriter {
 public:
  C3dWriter(const std::string& path, const Take& take, const C3dWriteOptions& opt)
      : file_(path, std::ios::binary), big_(opt.big_endian), integer_(opt.integer), iscale_(opt.integer_scale_mm), frames_(take.frames) {
    const bool big = opt.big_endian;
    const bool integer = opt.integer;
    const double iscale = opt.integer_scale_mm;
    if (integer && !(iscale > 0)) fail_file(path, "integer C3D needs a positive scale");
    const size_t npts = take.markers.size();
    if (npts > 65535) fail_file(path, "cannot write more than 65535 points to C3D");
    std::vector<std::string> labels;
    for (const auto& m : take.markers) labels.push_back(m.name);

    std::vector<std::pair<std::string, std::vector<PDef>>> groups;
    const float scale = integer ? static_cast<float>(iscale) : -1.0f;
    {
      std::vector<PDef> pt;
      pt.push_back(p_int(big, "USED", {static_cast<int>(npts)}));
      pt.push_back(p_float(big, "SCALE", {scale}));
      pt.push_back(p_float(big, "RATE", {static_cast<float>(take.rate)}));
      pt.push_back(p_int(big, "DATA_START", {0}));  // patched below
      if (take.frames <= 65535)
        pt.push_back(p_int(big, "FRAMES", {static_cast<int>(take.frames)}));
      else
        pt.push_back(p_float(big, "FRAMES", {static_cast<float>(take.frames)}));
      // LONG_FRAMES too beyond 65,535 frames (Vicon's readers look there, others at TRIAL).
      if (take.frames > 65535) pt.push_back(p_float(big, "LONG_FRAMES", {static_cast<float>(take.frames)}));
      pt.push_back(p_strings("UNITS", {"mm"}));
      // The screen axes: Motive's world is y up (Mokka and Visual3D otherwise lay it on its side);
      // a take read from a C3D keeps what its file said.
      auto meta_or = [&](const char* key, const char* dflt) {
        auto it = take.meta.find(key);
        return it != take.meta.end() && (it->second == "+X" || it->second == "-X" || it->second == "+Y" || it->second == "-Y" || it->second == "+Z" || it->second == "-Z")
                   ? it->second
                   : std::string(dflt);
      };
      pt.push_back(p_strings("X_SCREEN", {meta_or("c3d.X_SCREEN", "+X")}));
      pt.push_back(p_strings("Y_SCREEN", {meta_or("c3d.Y_SCREEN", "+Y")}));
      add_chunked(pt, "LABELS", labels);
      std::vector<std::string> desc;
      for (const auto& m : take.markers) desc.push_back(m.labelled ? "labelled marker" : "unlabelled marker");
      add_chunked(pt, "DESCRIPTIONS", desc);
      groups.push_back({"POINT", std::move(pt)});
    }
    groups.push_back({"ANALOG", {p_int(big, "USED", {0}), p_float(big, "RATE", {static_cast<float>(take.rate)})}});
    {
      const uint32_t first = 1, last = static_cast<uint32_t>(take.frames);
      groups.push_back({"TRIAL",
                        {p_int(big, "ACTUAL_START_FIELD", {static_cast<int>(first & 0xffff), static_cast<int>(first >> 16)}, false),
                         p_int(big, "ACTUAL_END_FIELD", {static_cast<int>(last & 0xffff), static_cast<int>(last >> 16)}, false)}});
    }
    groups.push_back({"MANUFACTURER", {p_strings("COMPANY", {"fingertrack"}), p_strings("SOFTWARE", {"fingertrack 0.1.0"})}});
    {
      std::vector<PDef> ft;
      if (!take.rigid_bodies.empty()) {
        std::vector<std::string> names;
        for (const auto& b : take.rigid_bodies) names.push_back(b.name);
        ft.push_back(p_strings("RIGID_BODIES", names));
        for (size_t b = 0; b < take.rigid_bodies.size(); ++b) {
          const auto& body = take.rigid_bodies[b];
          std::vector<std::string> ms;
          std::vector<float> def;
          for (const auto& d : body.definition) {
            // The marker column that carries this body marker, so reading re-solves the same pose.
            std::string label = body.name + ":" + d.name;
            bool found = false;
            for (const auto& m : take.markers) found = found || iequals(m.name, label);
            if (!found) {
              if (!take.find_marker(d.name))
                fail_file(path, "rigid body '" + body.name + "' marker '" + d.name + "' has no marker track to store");
              label = take.markers[*take.find_marker(d.name)].name;
            }
            ms.push_back(label);
            def.insert(def.end(), {static_cast<float>(d.p_body.x()), static_cast<float>(d.p_body.y()), static_cast<float>(d.p_body.z())});
          }
          if (ms.size() < 3) fail_file(path, "rigid body '" + body.name + "' has fewer than 3 definition markers");
          ft.push_back(p_strings("BODY" + std::to_string(b + 1) + "_MARKERS", ms));
          ft.push_back(p_float(big, "BODY" + std::to_string(b + 1) + "_DEF", def, {3, static_cast<int>(ms.size())}));
        }
      }
      if (!take.meta.empty()) {
        std::vector<std::string> ks, vs;
        for (const auto& [k, v] : take.meta) {
          if (ks.size() == 255) break;
          ks.push_back(k), vs.push_back(v);
        }
        ft.push_back(p_strings("META_KEYS", ks));
        ft.push_back(p_strings("META_VALUES", vs));
      }
      if (!ft.empty()) groups.push_back({"FINGERTRACK", std::move(ft)});
    }

    // Parameter section.
    Writer ps(big);
    ps.u8(1);
    ps.u8(0x50);
    ps.u8(0);  // block count, patched
    ps.u8(big ? 86 : 84);
    size_t data_start_pos = 0;
    for (size_t g = 0; g < groups.size(); ++g) {
      const int gid = static_cast<int>(g + 1);
      const std::string& gname = groups[g].first;
      ps.u8(static_cast<uint8_t>(gname.size()));
      ps.u8(static_cast<uint8_t>(-gid));
      for (char c : gname) ps.u8(static_cast<uint8_t>(c));
      ps.i16(3);  // offset to next: this word (2) + desc length byte (1) + no description
      ps.u8(0);
      for (const auto& p : groups[g].second) {
        check_param(path, p);
        ps.u8(static_cast<uint8_t>(p.name.size()));
        ps.u8(static_cast<uint8_t>(gid));
        for (char c : p.name) ps.u8(static_cast<uint8_t>(c));
        const size_t off_pos = ps.b.size();
        ps.i16(0);
        ps.u8(static_cast<uint8_t>(p.type));
        ps.u8(static_cast<uint8_t>(p.dims.size()));
        for (int d : p.dims) ps.u8(static_cast<uint8_t>(d));
        if (gname == "POINT" && p.name == "DATA_START") data_start_pos = ps.b.size();
        ps.b.insert(ps.b.end(), p.data.begin(), p.data.end());
        ps.u8(0);  // description length
        ps.put16(off_pos, static_cast<int>(ps.b.size() - off_pos));
      }
    }
    ps.u8(0);  // end marker: a zero-length name
    ps.u8(0);
    const size_t pblocks = (ps.b.size() + 511) / 512;
    ps.pad_to(pblocks * 512);
    // One byte: a longer section says 255 and runs on to the data start (read_params).
    ps.b[2] = static_cast<uint8_t>(std::min<size_t>(pblocks, 255));
    const int data_start = static_cast<int>(2 + pblocks);
    ps.put16(data_start_pos, data_start);

    Writer h(big);
    h.u8(2);
    h.u8(0x50);
    h.i16(static_cast<int>(npts));
    h.i16(0);
    h.i16(1);
    h.i16(static_cast<int>(std::min<size_t>(take.frames, 65535)));
    h.i16(10);
    h.f32(scale);
    h.i16(data_start);
    h.i16(0);
    h.f32(static_cast<float>(take.rate));
    h.pad_to(512);


    std::ofstream& out = file_.out();
    out.write(reinterpret_cast<const char*>(h.b.data()), static_cast<std::streamsize>(h.b.size()));
    out.write(reinterpret_cast<const char*>(ps.b.data()), static_cast<std::streamsize>(ps.b.size()));
    npts_ = npts;
    names_ = std::move(labels);
  }

  void write(size_t n, const PointBlock& points) override {
    const std::string& path = file_.path();
    if (n > frames_ - written_) fail_file(path, "writing " + std::to_string(n) + " frames more than the " + std::to_string(frames_) + " declared");
    // Blocks of frames, marker by marker inside a block: each track is read in order (frame by
    // frame across thousands of tracks would thrash the TLB), the bytes land in file order.
    const size_t point_bytes = integer_ ? 8 : 16, frame_bytes = npts_ * point_bytes;
    const size_t block = std::max<size_t>(1, std::min<size_t>(256, (4u << 20) / std::max<size_t>(frame_bytes, 1)));
    Writer d(big_);
    std::vector<Vec3> p(block);
    for (size_t done = 0; done < n;) {
      const size_t f0 = written_ + done, nb = std::min(block, n - done);
      d.b.assign(nb * frame_bytes, 0);
      for (size_t i = 0; i < npts_; ++i) {
        points(i, f0, nb, p.data());
        for (size_t j = 0; j < nb; ++j) {
          const size_t at = j * frame_bytes + i * point_bytes;
          if (integer_) {
            const Vec3 q = p[j] * 1000 / iscale_;
            if (finite(p[j]) && q.cwiseAbs().maxCoeff() > 32767)
              fail_file(path, "marker '" + names_[i] + "' at frame " + std::to_string(f0 + j) + " does not fit integer storage at scale " +
                                  std::to_string(iscale_) + " mm");
            if (finite(p[j])) {
              d.put16(at, static_cast<int>(std::lround(q.x()))), d.put16(at + 2, static_cast<int>(std::lround(q.y())));
              d.put16(at + 4, static_cast<int>(std::lround(q.z()))), d.put16(at + 6, 0);
            } else {
              d.put16(at + 6, -1);
            }
          } else if (finite(p[j])) {
            d.put32(at, static_cast<float>(p[j].x() * 1000)), d.put32(at + 4, static_cast<float>(p[j].y() * 1000));
            d.put32(at + 8, static_cast<float>(p[j].z() * 1000)), d.put32(at + 12, 0.0f);
          } else {
            d.put32(at + 12, -1.0f);
          }
        }
      }
      file_.out().write(reinterpret_cast<const char*>(d.b.data()), static_cast<std::streamsize>(d.b.size()));
      done += nb;
    }
    written_ += n;
    if (!file_.out()) fail_file(path, "write failed");
  }

  void close() override {
    if (written_ != frames_)
      fail_file(file_.path(), std::to_string(written_) + " of the " + std::to_string(frames_) + " frames declared were written");
    // Pad the data section to whole 512-byte blocks, as other writers do.
    const size_t data_bytes = frames_ * npts_ * (integer_ ? 8 : 16);
    const std::vector<char> pad((512 - data_bytes % 512) % 512, 0);
    file_.out().write(pad.data(), static_cast<std::streamsize>(pad.size()));
    file_.commit();
  }

 private:
  io::PartFile file_;
  bool big_, integer_;
  double iscale_;
  size_t frames_, npts_ = 0;
  std::vector<std::string> names_;
};

}  // namespace

std::unique_ptr<TakeWriter> open_c3d_writer(const std::string& path, const Take& layout, const C3dWriteOptions& opt) {
  return std::make_unique<C3dWriter>(path, layout, opt);
}

void write_c3d(const std::string& path, const Take& take) { write_c3d(path, take, C3dWriteOptions{}); }

void write_c3d(const std::string& path, const Take& take, const C3dWriteOptions& opt) {
  write_all(*open_c3d_writer(path, take, opt), take);
}

}  // namespace ft
