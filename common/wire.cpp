#include "common/wire.hpp"

#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>

namespace gleb::wire {
namespace {

const char kSchema[] =
#include "gleb/lcm_schema.inc"
    ;

/// The .lcm text without comments.
std::string StripComments(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "//") == 0) {
      while (i < s.size() && s[i] != '\n') ++i;
      out += '\n';
    } else if (s.compare(i, 2, "/*") == 0) {
      const size_t e = s.find("*/", i + 2);
      i = e == std::string::npos ? s.size() : e + 1;
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

int ScalarSize(const std::string& t) {
  if (t == "int8_t" || t == "boolean" || t == "byte") return 1;
  if (t == "int16_t") return 2;
  if (t == "int32_t" || t == "float") return 4;
  if (t == "int64_t" || t == "double") return 8;
  return 0;
}

/// One field statement "type name[d1][d2]" of struct `st`.
Field ParseField(const std::string& st, const std::string& stmt) {
  Field f;
  size_t i = 0;
  auto word = [&] {
    while (i < stmt.size() && std::isspace(static_cast<unsigned char>(stmt[i]))) ++i;
    const size_t a = i;
    while (i < stmt.size() &&
           (std::isalnum(static_cast<unsigned char>(stmt[i])) || stmt[i] == '_' || stmt[i] == '.'))
      ++i;
    return stmt.substr(a, i - a);
  };
  f.type = word();
  f.name = word();
  for (;;) {
    while (i < stmt.size() && std::isspace(static_cast<unsigned char>(stmt[i]))) ++i;
    if (i >= stmt.size()) break;
    if (stmt[i] != '[') throw std::logic_error(st + ": cannot read field '" + stmt + "'");
    ++i;
    f.dims.push_back(Trim(word()));
    while (i < stmt.size() && std::isspace(static_cast<unsigned char>(stmt[i]))) ++i;
    if (i >= stmt.size() || stmt[i] != ']')
      throw std::logic_error(st + ": cannot read field '" + stmt + "'");
    ++i;
  }
  if (f.type != "string" && ScalarSize(f.type) == 0)
    throw std::logic_error(st + "." + f.name + ": type '" + f.type +
                           "' is not supported by the wire check (nested struct?)");
  return f;
}

/// (struct, field) pairs whose line carries the comment "NaN allowed".
std::map<std::string, std::vector<std::string>> NanAllowed(const std::string& text) {
  std::map<std::string, std::vector<std::string>> out;
  std::string current;
  size_t a = 0;
  while (a < text.size()) {
    size_t e = text.find('\n', a);
    if (e == std::string::npos) e = text.size();
    const std::string line = text.substr(a, e - a);
    a = e + 1;
    const size_t c = line.find("//");
    const std::string code = Trim(line.substr(0, c));
    if (code.rfind("struct", 0) == 0) current = Trim(code.substr(6));
    if (c == std::string::npos || line.find("NaN allowed", c) == std::string::npos) continue;
    const size_t sp = code.find_first_of(" \t");
    if (sp == std::string::npos) continue;
    std::string name = Trim(code.substr(sp));
    name = name.substr(0, name.find_first_of("[; \t"));
    out[current].push_back(name);
  }
  return out;
}

std::map<std::string, std::vector<Field>> ParseAll() {
  const auto nan_ok = NanAllowed(kSchema);
  const std::string s = StripComments(kSchema);
  std::map<std::string, std::vector<Field>> out;
  size_t pos = 0;
  for (int guard = 0; guard < 10000; ++guard) {
    const size_t k = s.find("struct", pos);
    if (k == std::string::npos) break;
    const size_t open = s.find('{', k), close = s.find('}', k);
    if (open == std::string::npos || close == std::string::npos || close < open)
      throw std::logic_error("lcmtypes: unbalanced struct");
    const std::string name = Trim(s.substr(k + 6, open - k - 6));
    std::vector<Field>& fields = out[name];
    const std::string body = s.substr(open + 1, close - open - 1);
    size_t a = 0;
    while (a < body.size()) {
      size_t e = body.find(';', a);
      if (e == std::string::npos) e = body.size();
      const std::string stmt = Trim(body.substr(a, e - a));
      a = e + 1;
      if (stmt.empty() || stmt.rfind("const ", 0) == 0) continue;
      fields.push_back(ParseField(name, stmt));
      const auto it = nan_ok.find(name);
      if (it != nan_ok.end())
        for (const auto& n : it->second) fields.back().nan_allowed |= n == fields.back().name;
    }
    pos = close + 1;
  }
  return out;
}

const std::map<std::string, std::vector<Field>>& All() {
  static const std::map<std::string, std::vector<Field>> all = ParseAll();
  return all;
}

int64_t BigEndian(const uint8_t* p, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  // Sign-extend n-byte values.
  if (n < 8 && (v >> (8 * n - 1)) & 1u) v |= ~uint64_t{0} << (8 * n);
  return static_cast<int64_t>(v);
}

bool FiniteDouble(const uint8_t* p, bool nan_ok) {
  const uint64_t bits = static_cast<uint64_t>(BigEndian(p, 8));
  double d;
  std::memcpy(&d, &bits, 8);
  return std::isfinite(d) || (nan_ok && std::isnan(d));
}

bool FiniteFloat(const uint8_t* p, bool nan_ok) {
  const uint32_t bits = static_cast<uint32_t>(BigEndian(p, 4));
  float d;
  std::memcpy(&d, &bits, 4);
  return std::isfinite(d) || (nan_ok && std::isnan(d));
}

}  // namespace

const char* EmbeddedSchema() { return kSchema; }

const std::vector<Field>& Layout(const std::string& type) {
  const auto& all = All();
  const auto it = all.find(type);
  if (it == all.end()) throw std::logic_error("no message type '" + type + "' in lcmtypes/");
  return it->second;
}

std::string Check(const std::string& type, int64_t hash, const uint8_t* data, size_t size) {
  const std::vector<Field>* fields = nullptr;
  try {
    fields = &Layout(type);
  } catch (const std::exception& e) {
    return e.what();
  }
  if (size < 8) return std::to_string(size) + " bytes: shorter than a fingerprint";
  if (BigEndian(data, 8) != hash) return "not a " + type + " (fingerprint)";
  size_t pos = 8;
  std::map<std::string, int64_t> ints;  // integer fields read so far (the array sizes)
  for (const Field& f : *fields) {
    int64_t count = 1;
    for (const std::string& d : f.dims) {
      int64_t n = 0;
      if (!d.empty() && std::isdigit(static_cast<unsigned char>(d[0]))) {
        n = std::strtoll(d.c_str(), nullptr, 10);
      } else {
        const auto it = ints.find(d);
        if (it == ints.end()) return "field '" + f.name + "': size '" + d + "' is not a field";
        n = it->second;
      }
      if (n < 0) return "array '" + f.name + "' has size " + d + " = " + std::to_string(n) + " < 0";
      if (n > static_cast<int64_t>(size)) {
        return "array '" + f.name + "' has size " + d + " = " + std::to_string(n) + " but only " +
               std::to_string(size - pos) + " bytes are left";
      }
      count *= n;
      if (count > static_cast<int64_t>(size))
        return "array '" + f.name + "' has " + std::to_string(count) +
               " elements: more than the datagram's bytes";
    }
    const size_t left = size - pos;
    if (f.type == "string") {
      for (int64_t k = 0; k < count; ++k) {
        if (size - pos < 4) return "string '" + f.name + "': datagram ends in its length";
        const int64_t len = BigEndian(data + pos, 4);
        pos += 4;
        if (len < 1 || len > static_cast<int64_t>(size - pos))
          return "string '" + f.name + "' has length " + std::to_string(len) + " but " +
                 std::to_string(size - pos) + " bytes are left";
        if (data[pos + len - 1] != 0) return "string '" + f.name + "' does not end in NUL";
        if (std::memchr(data + pos, 0, static_cast<size_t>(len - 1)) != nullptr)
          return "string '" + f.name + "' has a NUL before its end";
        pos += static_cast<size_t>(len);
      }
      continue;
    }
    const int es = ScalarSize(f.type);
    if (static_cast<uint64_t>(count) * es > left)
      return "field '" + f.name + "' needs " + std::to_string(count * es) + " bytes but " +
             std::to_string(left) + " are left";
    if (f.type == "double" || f.type == "float") {
      for (int64_t k = 0; k < count; ++k)
        if (!(es == 8 ? FiniteDouble(data + pos + k * es, f.nan_allowed)
                      : FiniteFloat(data + pos + k * es, f.nan_allowed))) {
          std::string why = "field '" + f.name;
          if (!f.dims.empty()) {
            why += '[';
            why += std::to_string(k);
            why += ']';
          }
          why += "' is not finite";
          return why;
        }
    } else if (f.dims.empty() && f.type != "boolean" && f.type != "byte") {
      ints[f.name] = BigEndian(data + pos, es);
    }
    pos += static_cast<size_t>(count * es);
  }
  if (pos != size)
    return std::to_string(size - pos) + " bytes after the last field ('" + fields->back().name +
           "')";
  return "";
}

}  // namespace gleb::wire
