// Strict reading of JSON documents with error messages that name the source, the key path
// (`teeth[0].enamel.albedo[2]`) and the offending value. Used by the scene reader; generic
// enough for any other ivory JSON file (gradient dumps, checkpoints).
#ifndef IVORY_DATA_JSON_READER_H_
#define IVORY_DATA_JSON_READER_H_

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace ivory {

// Insertion-ordered, so that written files keep the documented key order and "the first
// unknown key" is the first one in the file.
using Json = nlohmann::ordered_json;

// Key path composition: JoinKey("", "teeth") == "teeth", JoinIndex("teeth", 0) == "teeth[0]",
// JoinKey("teeth[0]", "enamel") == "teeth[0].enamel".
std::string JoinKey(const std::string& path, const std::string& key);
std::string JoinIndex(const std::string& path, size_t index);

// The value as JSON text, shortened for messages.
std::string ShortDump(const Json& value);

// Line and column (both 1-based) of the byte at `offset` (0-based) in `text`.
void LineAndColumn(const std::string& text, size_t offset, int* line, int* column);

// Parses `text`. Malformed JSON gives "<source>: line L, column C: malformed JSON: ...";
// a key repeated inside one object is an error too (it would silently hide the first value).
bool ParseJsonText(const std::string& text, const std::string& source, Json* out,
                   std::string* error);

// A closed or open interval for range checks; printed as e.g. "[0, 1]" or "(0, inf)".
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true;
  bool hi_open = true;

  static Interval Any() { return {}; }
  static Interval Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, true}; }
  static Interval NonNegative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, true};
  }
  static Interval AtLeast(double v) {
    return {v, std::numeric_limits<double>::infinity(), false, true};
  }
  static Interval Closed(double a, double b) { return {a, b, false, false}; }
  static Interval Open(double a, double b) { return {a, b, true, true}; }
  static Interval LeftOpen(double a, double b) { return {a, b, true, false}; }

  bool Contains(double v) const;
  std::string ToString() const;
};

// Reads typed values out of a parsed document. Every failure sets the message (first failure
// wins) and returns false/nullptr, so callers just propagate.
class JsonReader {
 public:
  explicit JsonReader(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }
  const std::string& error() const { return error_; }

  // "<source>: <path>: <message>"
  bool Fail(const std::string& path, const std::string& message);
  // "<source>: <path> = <value>: <message>"
  bool FailValue(const std::string& path, const Json& value, const std::string& message);

  // `value` must be an object whose keys are all in `allowed`.
  bool CheckObject(const Json& value, const std::string& path,
                   std::initializer_list<const char*> allowed);
  // A member that must exist ("<path>.<key>: missing"), or nullptr with the error set.
  const Json* Require(const Json& object, const std::string& path, const char* key);
  // A member that may be absent (nullptr, no error).
  static const Json* Optional(const Json& object, const char* key);

  bool ReadString(const Json& value, const std::string& path, std::string* out);
  // A string that must not be empty.
  bool ReadName(const Json& value, const std::string& path, std::string* out);
  // A finite number inside `range`.
  bool ReadNumber(const Json& value, const std::string& path, const Interval& range, double* out);
  // An integer (a JSON integer, or a number with an integral value) in [lo, hi].
  bool ReadInteger(const Json& value, const std::string& path, int64_t lo, int64_t hi,
                   int64_t* out);
  bool ReadUnsigned(const Json& value, const std::string& path, uint64_t* out);
  // An array of exactly `n` finite numbers, each inside `range`. `what` describes the
  // expectation in messages ("an RGB triple", "a 3D position").
  bool ReadVector(const Json& value, const std::string& path, int n, const Interval& range,
                  const char* what, double* out);
  // An array (any length).
  bool CheckArray(const Json& value, const std::string& path);

 private:
  std::string source_;
  std::string error_;
};

}  // namespace ivory

#endif  // IVORY_DATA_JSON_READER_H_
