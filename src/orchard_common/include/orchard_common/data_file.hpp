// Validating reader for the stack's YAML data files (maps, scenarios, missions, models).
// Every error names the file, the field (as a path such as rows[2].tree_spacing), the
// offending value and the line, so a user can fix the file without reading code.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <initializer_list>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace orchard_common {

/// Thrown for any invalid data file. what() = "<file>:<line>: <field>: <value>: <reason>".
class DataFileError : public std::runtime_error {
 public:
  DataFileError(std::string file, int line, std::string field, std::string value,
                std::string reason);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  ///< 1-based, 0 if unknown
  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, field_, value_, reason_;
  int line_;
};

/// A node of a YAML document that knows where it came from. Accessors validate and throw
/// DataFileError; nothing returns a silently defaulted value unless asked for (get(key, def)).
class DataNode {
 public:
  /// Parses a file; a missing file or a syntax error is a DataFileError.
  static DataNode loadFile(const std::string& path);
  /// Parses text; `source` is the name used in errors (e.g. the file it came from).
  static DataNode loadString(const std::string& text, const std::string& source);

  DataNode(const DataNode&);
  DataNode& operator=(const DataNode&);
  ~DataNode();

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }  ///< e.g. "rows[2].start"
  int line() const;

  bool isMap() const;
  bool isSequence() const;
  bool isScalar() const;
  bool isNull() const;
  bool has(const std::string& key) const;  ///< map has a non-null child `key`

  /// Required child of a map.
  DataNode operator[](const std::string& key) const;
  /// Optional child of a map (absent or null -> nullopt).
  std::optional<DataNode> optional(const std::string& key) const;
  /// Element of a sequence.
  DataNode at(std::size_t i) const;
  /// Number of elements of a sequence (error if not a sequence). Bounds are checked.
  std::size_t size(std::size_t min_size = 0,
                   std::size_t max_size = static_cast<std::size_t>(-1)) const;
  /// Keys of a map, in file order.
  std::vector<std::string> keys() const;
  /// Rejects keys not in `allowed` (typos must not be ignored silently).
  void allowOnly(std::initializer_list<const char*> allowed) const;

  std::string asString() const;                   ///< non-empty scalar
  double asDouble() const;                        ///< finite number
  double asDouble(double min, double max) const;  ///< finite, min <= x <= max
  long asInt() const;                             ///< integer (no fraction)
  long asInt(long min, long max) const;
  bool asBool() const;
  Eigen::Vector2d asPoint2() const;  ///< [x, y], finite
  std::vector<Eigen::Vector2d> asPoints2(std::size_t min_points) const;
  std::vector<double> asDoubles(std::size_t min_size, std::size_t max_size) const;
  std::vector<std::string> asStrings() const;

  double get(const std::string& key, double default_value) const;
  long get(const std::string& key, long default_value) const;
  int get(const std::string& key, int default_value) const;
  bool get(const std::string& key, bool default_value) const;
  std::string get(const std::string& key, const char* default_value) const;

  /// Text of the value for error messages (scalars as written, collections abbreviated).
  std::string valueText() const;
  /// Throws a DataFileError for this node.
  [[noreturn]] void fail(const std::string& reason) const;

 private:
  DataNode(std::shared_ptr<const YAML::Node> node, std::string file, std::string path);
  std::string childPath(const std::string& key) const;
  std::string childPath(std::size_t i) const;

  std::shared_ptr<const YAML::Node> node_;
  std::string file_;
  std::string path_;
};

/// Resolves `path` relative to the directory of `relative_to_file` unless it is absolute.
std::string resolvePath(const std::string& path, const std::string& relative_to_file);

}  // namespace orchard_common
