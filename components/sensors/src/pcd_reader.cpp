#include "pcd_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <vector>

namespace palpate::sensors {
namespace {

// The largest cloud palpate reads: a 4K depth image of xyz + rgb + normals is ~300 MB, and a
// header may not make the reader allocate more than that bound before the bytes are checked.
constexpr uint64_t kMaxCloudBytes = uint64_t{1} << 30;

// LZF's worst expansion: a 2-byte back reference makes 8 bytes, a 3-byte one 264.
constexpr uint64_t kMaxLzfRatio = 90;

std::vector<std::string> tokens(const std::string& text) {
  std::istringstream ss(text);
  std::vector<std::string> out;
  for (std::string t; ss >> t;) out.push_back(t);
  return out;
}

struct PcdField {
  std::string name;
  char type = 'F';
  uint32_t size = 4, count = 1, offset = 0;
  uint8_t datatype = perception::FLOAT32;
};

struct PcdHeader {
  std::vector<PcdField> fields;
  uint64_t width = 0, height = 1, point_step = 0, values = 0;
  std::string data;
  size_t body_offset = 0;
};

uint8_t datatype_of(char type, uint64_t size) {
  using namespace perception;
  if (type == 'F') return size == 4 ? FLOAT32 : size == 8 ? FLOAT64 : 0;
  if (type == 'I') return size == 1 ? INT8 : size == 2 ? INT16 : size == 4 ? INT32 : 0;
  if (type == 'U') return size == 1 ? UINT8 : size == 2 ? UINT16 : size == 4 ? UINT32 : 0;
  return 0;
}

// The header: PCD's keys only, one SIZE (1, 2, 4 or 8), TYPE and COUNT per field, up to a
// DATA line it knows, and a declared size the body can hold (binary: every byte; ascii: two
// characters a value at least; binary_compressed: checked against its own two sizes later).
PcdHeader read_header(const std::string& path, const std::string& bytes) {
  static const std::set<std::string> keys = {"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT",
                                             "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  const auto fail = [&](const std::string& what) { throw CloudFileError("cloud file " + path + ": " + what); };
  const auto number = [&](const std::string& t, const std::string& key) {
    if (t.empty() || t.size() > 12 || t.find_first_not_of("0123456789") != std::string::npos)
      fail("PCD " + key + " '" + t.substr(0, 32) + "' is not a count");
    return std::stoull(t);
  };
  std::map<std::string, std::vector<std::string>> header;
  size_t at = 0;
  for (int n = 0; n < 1000 && at < bytes.size(); ++n) {
    const size_t end = std::min(bytes.find('\n', at), bytes.size());
    const std::string line = bytes.substr(at, end - at);
    at = std::min(end + 1, bytes.size());
    if (line.empty() || line[0] == '#') continue;
    const std::string key = line.substr(0, line.find_first_of(" \t\r"));
    if (!keys.count(key))
      fail("not a PCD file (header line " + std::to_string(n + 1) + " has no PCD key: '" + key.substr(0, 32) + "')");
    // Blanks are no value: "FIELDS " names no field (and PCL dereferenced the empty list).
    if (key != "DATA") {
      header[key] = tokens(line.substr(key.size()));
      continue;
    }
    for (const char* needed : {"FIELDS", "SIZE", "TYPE", "WIDTH"})
      if (header[needed].empty()) fail(std::string("PCD header lacks ") + needed);
    PcdHeader h;
    const std::vector<std::string> data = tokens(line.substr(key.size()));
    h.data = data.empty() ? "" : data[0];
    if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
      fail("PCD DATA '" + line.substr(key.size(), 32) + "' is not ascii, binary or binary_compressed");
    const size_t n_fields = header["FIELDS"].size();
    if (header["COUNT"].empty()) header["COUNT"].assign(n_fields, "1");
    for (const char* per_field : {"SIZE", "TYPE", "COUNT"})
      if (header[per_field].size() != n_fields)
        fail("PCD " + std::string(per_field) + " has " + std::to_string(header[per_field].size()) + " entries for " +
             std::to_string(n_fields) + " FIELDS");
    for (size_t i = 0; i < n_fields; ++i) {
      PcdField f;
      f.name = header["FIELDS"][i];
      const uint64_t size = number(header["SIZE"][i], "SIZE"), count = number(header["COUNT"][i], "COUNT");
      if (size != 1 && size != 2 && size != 4 && size != 8) fail("PCD SIZE " + header["SIZE"][i] + " is not 1, 2, 4 or 8");
      if (count == 0) fail("PCD COUNT of field '" + f.name.substr(0, 32) + "' is 0");
      const std::string& type = header["TYPE"][i];
      f.type = type.size() == 1 ? type[0] : '?';
      f.datatype = datatype_of(f.type, size);
      if (f.datatype == 0)
        fail("PCD field '" + f.name.substr(0, 32) + "': TYPE " + type.substr(0, 8) + " SIZE " + std::to_string(size) +
             " has no PointCloud2 datatype (F 4/8, I or U 1/2/4)");
      f.size = static_cast<uint32_t>(size);
      // Each field adds at most 8 × 10^12 bytes: bounding the sum at 2^40 keeps it from wrapping
      // whatever the number of fields (the cloud's total is bounded below).
      if (h.point_step + size * count > (uint64_t{1} << 40))
        fail("PCD fields of " + std::to_string(h.point_step + size * count) + "+ bytes a point: more than palpate reads");
      f.count = static_cast<uint32_t>(count);
      f.offset = static_cast<uint32_t>(h.point_step);
      h.point_step += size * count;
      h.values += count;
      h.fields.push_back(f);
    }
    if (std::all_of(h.fields.begin(), h.fields.end(), [](const PcdField& f) { return f.name == "_"; }))
      fail("PCD FIELDS name no field, only padding ('_')");
    h.width = number(header["WIDTH"][0], "WIDTH");
    h.height = header["HEIGHT"].empty() ? 1 : number(header["HEIGHT"][0], "HEIGHT");
    if (h.width > std::numeric_limits<uint32_t>::max() || h.height > std::numeric_limits<uint32_t>::max())
      fail("PCD WIDTH x HEIGHT " + std::to_string(h.width) + " x " + std::to_string(h.height) +
           " does not fit a PointCloud2 (32 bits each)");
    if (!header["POINTS"].empty() && number(header["POINTS"][0], "POINTS") != h.width * h.height)
      fail("PCD POINTS " + header["POINTS"][0] + " is not WIDTH x HEIGHT (" + std::to_string(h.width) + " x " +
           std::to_string(h.height) + ")");
    h.body_offset = at;
    const long double body = static_cast<long double>(bytes.size() - at);
    const long double points = static_cast<long double>(h.width) * h.height;
    const long double declared = points * h.point_step;
    const bool fits = h.data == "binary" ? declared <= body
                    : h.data == "ascii"  ? points * h.values * 2 <= body + 1
                                         : true;
    if (!fits)
      fail("PCD header declares " + std::to_string(h.width) + " x " + std::to_string(h.height) + " points of " +
           std::to_string(h.point_step) + " bytes, more than its " + std::to_string(static_cast<uint64_t>(body)) +
           "-byte " + h.data + " body holds");
    if (declared > kMaxCloudBytes)
      fail("PCD header declares " + std::to_string(static_cast<uint64_t>(declared)) + " bytes of points: more than " +
           std::to_string(kMaxCloudBytes) + ", the most palpate reads");
    return h;
  }
  fail("not a PCD file (no header ending in a DATA line)");
  return {};
}

// One ascii value into its little-endian place. from_chars: no locale, and the whole token
// must be the number (PCL writes "nan" for no return; strtod would also take "0x1p3").
bool put_value(const std::string& t, const PcdField& f, uint8_t* out) {
  const char* b = t.data() + (t.size() > 1 && t[0] == '+' ? 1 : 0);
  const char* e = t.data() + t.size();
  if (f.type == 'F') {
    if (f.size == 4) {
      float v = 0;
      const auto r = std::from_chars(b, e, v);
      if (r.ec != std::errc() || r.ptr != e) return false;
      std::memcpy(out, &v, 4);
    } else {
      double v = 0;
      const auto r = std::from_chars(b, e, v);
      if (r.ec != std::errc() || r.ptr != e) return false;
      std::memcpy(out, &v, 8);
    }
    return true;
  }
  if (f.type == 'I') {
    int64_t v = 0;
    const auto r = std::from_chars(b, e, v);
    const int64_t lim = int64_t{1} << (8 * f.size - 1);
    if (r.ec != std::errc() || r.ptr != e || v < -lim || v >= lim) return false;
    std::memcpy(out, &v, f.size);  // little-endian: the low bytes first
    return true;
  }
  uint64_t v = 0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e || v >= (uint64_t{1} << (8 * f.size))) return false;
  std::memcpy(out, &v, f.size);
  return true;
}

std::vector<uint8_t> read_ascii(const std::string& path, const std::string& bytes, const PcdHeader& h) {
  const uint64_t points = h.width * h.height;
  std::vector<uint8_t> data(points * h.point_step, 0);  // ≤ 4 × the body: two characters a value
  size_t at = h.body_offset;
  uint64_t point = 0;
  for (size_t line_no = 1; point < points && at < bytes.size(); ++line_no) {
    const size_t end = std::min(bytes.find('\n', at), bytes.size());
    const std::vector<std::string> t = tokens(bytes.substr(at, end - at));
    at = end + 1;
    if (t.empty()) continue;
    if (t.size() != h.values)
      throw CloudFileError("cloud file " + path + ": PCD ascii point " + std::to_string(point + 1) + " has " +
                           std::to_string(t.size()) + " values, the header declares " + std::to_string(h.values));
    uint8_t* out = data.data() + point * h.point_step;
    size_t k = 0;
    for (const PcdField& f : h.fields)
      for (uint32_t c = 0; c < f.count; ++c, ++k)
        if (f.name != "_" && !put_value(t[k], f, out + f.offset + c * f.size))  // padding: any token, no value
          throw CloudFileError("cloud file " + path + ": PCD ascii point " + std::to_string(point + 1) + ": '" +
                               t[k].substr(0, 32) + "' is not a " + std::string(1, f.type) + std::to_string(8 * f.size) +
                               " value for field '" + f.name.substr(0, 32) + "'");
    ++point;
  }
  if (point < points)
    throw CloudFileError("cloud file " + path + ": PCD ascii body has " + std::to_string(point) + " points, the header declares " +
                         std::to_string(points));
  return data;
}

// binary_compressed: two little-endian uint32 (compressed, uncompressed size), then LZF of the
// points field by field (all x, then all y, ...; padding fields left out), which PCL's writer
// makes so that each field compresses on its own.
// Every size is checked before anything is allocated: a 150-byte header may declare 1 GiB.
std::vector<uint8_t> read_compressed(const std::string& path, const std::string& bytes, const PcdHeader& h) {
  const auto fail = [&](const std::string& what) { throw CloudFileError("cloud file " + path + ": PCD binary_compressed " + what); };
  const size_t body = bytes.size() - h.body_offset;
  if (body < 8) fail("body of " + std::to_string(body) + " bytes has no sizes");
  uint32_t compressed = 0, uncompressed = 0;
  std::memcpy(&compressed, bytes.data() + h.body_offset, 4);
  std::memcpy(&uncompressed, bytes.data() + h.body_offset + 4, 4);
  const uint64_t points = h.width * h.height;
  uint64_t packed_step = 0;
  for (const PcdField& f : h.fields)
    if (f.name != "_") packed_step += uint64_t{f.size} * f.count;
  if (uncompressed != points * packed_step)
    fail("body declares " + std::to_string(uncompressed) + " bytes uncompressed; the header's " + std::to_string(points) +
         " points of " + std::to_string(packed_step) + " bytes are " + std::to_string(points * packed_step));
  if (compressed > body - 8)
    fail("body declares " + std::to_string(compressed) + " compressed bytes; it holds " + std::to_string(body - 8));
  if (uncompressed > kMaxLzfRatio * uint64_t{compressed} + 64)
    fail("body declares " + std::to_string(uncompressed) + " bytes from " + std::to_string(compressed) +
         ": more than LZF expands");
  std::vector<uint8_t> soa(uncompressed);
  if (!lzf_decompress(reinterpret_cast<const uint8_t*>(bytes.data()) + h.body_offset + 8, compressed, soa.data(), soa.size()))
    fail("data does not decompress to its " + std::to_string(uncompressed) + " bytes (corrupt LZF)");
  std::vector<uint8_t> data(points * h.point_step, 0);
  uint64_t field_start = 0;
  for (const PcdField& f : h.fields) {
    if (f.name == "_") continue;
    const uint64_t field_bytes = uint64_t{f.size} * f.count;
    for (uint64_t i = 0; i < points; ++i)
      std::memcpy(data.data() + i * h.point_step + f.offset, soa.data() + field_start + i * field_bytes, field_bytes);
    field_start += points * field_bytes;
  }
  return data;
}
}  // namespace

bool lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  size_t i = 0, o = 0;
  while (i < in_size) {
    const unsigned ctrl = in[i++];
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      const size_t len = ctrl + 1;
      if (len > in_size - i || len > out_size - o) return false;
      std::memcpy(out + o, in + i, len);
      i += len;
      o += len;
      continue;
    }
    size_t len = ctrl >> 5;  // a back reference: length - 2, and 13 bits of distance - 1
    if (len == 7) {
      if (i >= in_size) return false;
      len += in[i++];
    }
    len += 2;
    if (i >= in_size) return false;
    const size_t distance = ((ctrl & 0x1f) << 8) + in[i++] + 1;
    if (distance > o || len > out_size - o) return false;
    for (size_t k = 0; k < len; ++k, ++o) out[o] = out[o - distance];  // may overlap: byte by byte
  }
  return o == out_size;
}

RecordedCloud read_pcd(const std::string& path, const std::string& bytes) {
  const PcdHeader h = read_header(path, bytes);
  RecordedCloud r;
  r.file = path;
  r.width = static_cast<uint32_t>(h.width);
  r.height = static_cast<uint32_t>(h.height);
  r.point_step = static_cast<uint32_t>(h.point_step);
  r.row_step = static_cast<uint32_t>(h.point_step * h.width);
  for (const PcdField& f : h.fields)
    if (f.name != "_") r.fields.push_back({f.name, f.offset, f.datatype, f.count});
  if (h.data == "binary") {  // the header check made sure the body holds every point
    const auto* body = reinterpret_cast<const uint8_t*>(bytes.data()) + h.body_offset;
    r.data.assign(body, body + h.width * h.height * h.point_step);  // (no memcpy from a null pointer: finding 14)
  } else if (h.data == "ascii") {
    r.data = read_ascii(path, bytes, h);
  } else {
    r.data = read_compressed(path, bytes, h);
  }
  return r;
}

}  // namespace palpate::sensors
