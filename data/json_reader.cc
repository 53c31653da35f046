#include "data/json_reader.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <vector>

namespace ivory {

std::string JoinKey(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string JoinIndex(const std::string& path, size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

std::string ShortDump(const Json& value) {
  std::string s = value.dump();
  constexpr size_t kMax = 80;
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

void LineAndColumn(const std::string& text, size_t offset, int* line, int* column) {
  if (offset > text.size()) offset = text.size();
  int l = 1;
  size_t line_start = 0;
  for (size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++l;
      line_start = i + 1;
    }
  }
  *line = l;
  *column = static_cast<int>(offset - line_start) + 1;
}

namespace {

// nlohmann's what() is "[json.exception.parse_error.101] parse error at line 3, column 8:
// syntax error ..."; keep only the description, the position is computed by us.
std::string ParseErrorDescription(const std::string& what) {
  const size_t at = what.find("parse error");
  if (at == std::string::npos) return what;
  const size_t colon = what.find(": ", at);
  if (colon == std::string::npos) return what.substr(at);
  return what.substr(colon + 2);
}

// Tracks the key path during a callback parse so that a duplicate key can be named.
class DuplicateKeyFinder {
 public:
  bool OnEvent(nlohmann::json::parse_event_t event, const Json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        CountArrayElement();
        frames_.push_back(Frame{event == E::array_start, -1, "", {}});
        break;
      case E::object_end:
      case E::array_end:
        if (!frames_.empty()) frames_.pop_back();
        break;
      case E::key: {
        if (frames_.empty()) break;
        const std::string key = parsed.get<std::string>();
        Frame& top = frames_.back();
        if (!top.keys.insert(key).second && duplicate_.empty()) {
          duplicate_ = JoinKey(PathOfParent(), key);
        }
        top.key = key;
        break;
      }
      case E::value:
        CountArrayElement();
        break;
    }
    return true;
  }
  const std::string& duplicate() const { return duplicate_; }

 private:
  struct Frame {
    bool array;
    long index;
    std::string key;
    std::set<std::string> keys;
  };
  void CountArrayElement() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
  }
  // Path of the innermost object (the one receiving the key).
  std::string PathOfParent() const {
    std::string path;
    for (size_t i = 0; i + 1 < frames_.size(); ++i) {
      path = frames_[i].array ? JoinIndex(path, static_cast<size_t>(frames_[i].index))
                              : JoinKey(path, frames_[i].key);
    }
    return path;
  }
  std::vector<Frame> frames_;
  std::string duplicate_;
};

}  // namespace

bool ParseJsonText(const std::string& text, const std::string& source, Json* out,
                   std::string* error) {
  DuplicateKeyFinder finder;
  try {
    *out = Json::parse(
        text,
        [&finder](int, nlohmann::json::parse_event_t e, Json& p) { return finder.OnEvent(e, p); },
        /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte counts the characters read, so the offending one is at e.byte - 1.
    int line = 0, column = 0;
    LineAndColumn(text, e.byte > 0 ? e.byte - 1 : 0, &line, &column);
    *error = source + ": line " + std::to_string(line) + ", column " + std::to_string(column) +
             ": malformed JSON: " + ParseErrorDescription(e.what());
    return false;
  } catch (const nlohmann::json::exception& e) {
    // E.g. a number too large for a double (1e400): no position is available.
    *error = source + ": malformed JSON: " + e.what();
    return false;
  }
  if (!finder.duplicate().empty()) {
    *error = source + ": " + finder.duplicate() + ": duplicate key";
    return false;
  }
  return true;
}

bool Interval::Contains(double v) const {
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

namespace {
std::string FormatBound(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}
}  // namespace

std::string Interval::ToString() const {
  return std::string(lo_open ? "(" : "[") + FormatBound(lo) + ", " + FormatBound(hi) +
         (hi_open ? ")" : "]");
}

bool JsonReader::Fail(const std::string& path, const std::string& message) {
  if (error_.empty()) error_ = source_ + ": " + path + ": " + message;
  return false;
}

bool JsonReader::FailValue(const std::string& path, const Json& value, const std::string& message) {
  if (error_.empty()) error_ = source_ + ": " + path + " = " + ShortDump(value) + ": " + message;
  return false;
}

bool JsonReader::CheckObject(const Json& value, const std::string& path,
                             std::initializer_list<const char*> allowed) {
  if (!value.is_object()) {
    return FailValue(path.empty() ? "(top level)" : path, value, "expected an object");
  }
  for (auto it = value.begin(); it != value.end(); ++it) {
    bool known = false;
    for (const char* a : allowed) known = known || it.key() == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      return Fail(JoinKey(path, it.key()), "unknown key (allowed: " + list + ")");
    }
  }
  return true;
}

const Json* JsonReader::Require(const Json& object, const std::string& path, const char* key) {
  const Json* v = Optional(object, key);
  if (v == nullptr) Fail(JoinKey(path, key), "missing");
  return v;
}

const Json* JsonReader::Optional(const Json& object, const char* key) {
  auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

bool JsonReader::ReadString(const Json& value, const std::string& path, std::string* out) {
  if (!value.is_string()) return FailValue(path, value, "expected a string");
  *out = value.get<std::string>();
  return true;
}

bool JsonReader::ReadName(const Json& value, const std::string& path, std::string* out) {
  if (!ReadString(value, path, out)) return false;
  if (out->empty()) return FailValue(path, value, "must not be empty");
  return true;
}

bool JsonReader::ReadNumber(const Json& value, const std::string& path, const Interval& range,
                            double* out) {
  if (!value.is_number()) return FailValue(path, value, "expected a number");
  const double v = value.get<double>();
  if (!std::isfinite(v)) return FailValue(path, value, "not a finite number");
  if (!range.Contains(v)) return FailValue(path, value, "out of range " + range.ToString());
  *out = v;
  return true;
}

bool JsonReader::ReadInteger(const Json& value, const std::string& path, int64_t lo, int64_t hi,
                             int64_t* out) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (value.is_number_unsigned()) {
    const uint64_t u = value.get<uint64_t>();
    if (u > static_cast<uint64_t>(hi)) return FailValue(path, value, "out of range " + range);
    *out = static_cast<int64_t>(u);
  } else if (value.is_number_integer()) {
    *out = value.get<int64_t>();
  } else if (value.is_number_float()) {
    const double d = value.get<double>();
    // 2^63 bounds what an int64 holds; an integral double within it converts exactly.
    if (!std::isfinite(d) || d != std::floor(d)) {
      return FailValue(path, value, "expected an integer");
    }
    if (d < -9.2233720368547758e18 || d >= 9.2233720368547758e18) {
      return FailValue(path, value, "out of range " + range);
    }
    *out = static_cast<int64_t>(d);
  } else {
    return FailValue(path, value, "expected an integer");
  }
  if (*out < lo || *out > hi) return FailValue(path, value, "out of range " + range);
  return true;
}

bool JsonReader::ReadUnsigned(const Json& value, const std::string& path, uint64_t* out) {
  if (value.is_number_unsigned()) {
    *out = value.get<uint64_t>();
    return true;
  }
  if (value.is_number_integer()) {
    return FailValue(path, value, "out of range [0, 18446744073709551615]");
  }
  if (value.is_number_float()) {
    const double d = value.get<double>();
    if (!std::isfinite(d) || d != std::floor(d)) {
      return FailValue(path, value, "expected an integer");
    }
    if (d < 0 || d >= 1.8446744073709552e19) {
      return FailValue(path, value, "out of range [0, 18446744073709551615]");
    }
    *out = static_cast<uint64_t>(d);
    return true;
  }
  return FailValue(path, value, "expected an integer");
}

bool JsonReader::ReadVector(const Json& value, const std::string& path, int n,
                            const Interval& range, const char* what, double* out) {
  const std::string expected =
      std::string("expected ") + what + " (an array of " + std::to_string(n) + " numbers)";
  if (value.is_number()) {
    return FailValue(path, value, expected + "; a single number is not accepted");
  }
  if (!value.is_array()) return FailValue(path, value, expected);
  if (value.size() != static_cast<size_t>(n)) {
    return FailValue(path, value,
                     expected + ", got " + std::to_string(value.size()) +
                         (value.size() == 1 ? " element" : " elements"));
  }
  for (int i = 0; i < n; ++i) {
    if (!ReadNumber(value[static_cast<size_t>(i)], JoinIndex(path, i), range, &out[i])) {
      return false;
    }
  }
  return true;
}

bool JsonReader::CheckArray(const Json& value, const std::string& path) {
  if (!value.is_array()) return FailValue(path, value, "expected an array");
  return true;
}

}  // namespace ivory
