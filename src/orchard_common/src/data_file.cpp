#include "orchard_common/data_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace orchard_common {

namespace {
std::string formatError(const std::string& file, int line, const std::string& field,
                        const std::string& value, const std::string& reason) {
  std::ostringstream os;
  os << file;
  if (line > 0) os << ":" << line;
  os << ": " << (field.empty() ? std::string("<document>") : field);
  if (!value.empty()) os << " = " << value;
  os << ": " << reason;
  return os.str();
}

std::string abbreviate(const std::string& s) {
  constexpr std::size_t kMax = 60;
  return s.size() <= kMax ? s : s.substr(0, kMax - 3) + "...";
}
}  // namespace

DataFileError::DataFileError(std::string file, int line, std::string field, std::string value,
                             std::string reason)
    : std::runtime_error(formatError(file, line, field, value, reason)),
      file_(std::move(file)),
      field_(std::move(field)),
      value_(std::move(value)),
      reason_(std::move(reason)),
      line_(line) {}

DataNode::DataNode(std::shared_ptr<const YAML::Node> node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}
DataNode::DataNode(const DataNode&) = default;
DataNode& DataNode::operator=(const DataNode&) = default;
DataNode::~DataNode() = default;

DataNode DataNode::loadString(const std::string& text, const std::string& source) {
  try {
    auto root = std::make_shared<const YAML::Node>(YAML::Load(text));
    DataNode n(root, source, "");
    if (!n.isMap()) n.fail("the document must be a map of fields");
    return n;
  } catch (const YAML::ParserException& e) {
    throw DataFileError(source, e.mark.line + 1, "", "", "YAML syntax error: " + e.msg);
  }
}

DataNode DataNode::loadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataFileError(path, 0, "", "", "cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return loadString(ss.str(), path);
}

int DataNode::line() const {
  const auto mark = node_->Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;
}

bool DataNode::isMap() const { return node_->IsMap(); }
bool DataNode::isSequence() const { return node_->IsSequence(); }
bool DataNode::isScalar() const { return node_->IsScalar(); }
bool DataNode::isNull() const { return !node_->IsDefined() || node_->IsNull(); }

bool DataNode::has(const std::string& key) const {
  if (!isMap()) return false;
  const YAML::Node child = (*node_)[key];
  return child.IsDefined() && !child.IsNull();
}

std::string DataNode::childPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}
std::string DataNode::childPath(std::size_t i) const {
  return path_ + "[" + std::to_string(i) + "]";
}

DataNode DataNode::operator[](const std::string& key) const {
  if (!isMap()) fail("must be a map (with field '" + key + "')");
  const YAML::Node child = (*node_)[key];
  if (!child.IsDefined() || child.IsNull()) {
    throw DataFileError(file_, line(), childPath(key), "", "required field is missing");
  }
  return DataNode(std::make_shared<const YAML::Node>(child), file_, childPath(key));
}

std::optional<DataNode> DataNode::optional(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return (*this)[key];
}

DataNode DataNode::at(std::size_t i) const {
  const std::size_t n = size();
  if (i >= n) fail("has no element " + std::to_string(i));
  return DataNode(std::make_shared<const YAML::Node>((*node_)[i]), file_, childPath(i));
}

std::size_t DataNode::size(std::size_t min_size, std::size_t max_size) const {
  if (!isSequence()) fail("must be a list");
  const std::size_t n = node_->size();
  if (n < min_size) fail("must have at least " + std::to_string(min_size) + " elements");
  if (n > max_size) fail("must have at most " + std::to_string(max_size) + " elements");
  return n;
}

std::vector<std::string> DataNode::keys() const {
  if (!isMap()) fail("must be a map");
  std::vector<std::string> out;
  for (const auto& kv : *node_) out.push_back(kv.first.as<std::string>());
  return out;
}

void DataNode::allowOnly(std::initializer_list<const char*> allowed) const {
  for (const std::string& k : keys()) {
    const bool ok =
        std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; });
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      const YAML::Node child = (*node_)[k];
      const int l = child.Mark().line >= 0 ? child.Mark().line + 1 : line();
      throw DataFileError(file_, l, childPath(k), "", "unknown field (allowed: " + list + ")");
    }
  }
}

std::string DataNode::valueText() const {
  if (isNull()) return "null";
  if (isScalar()) return "'" + abbreviate(node_->Scalar()) + "'";
  YAML::Emitter e;
  e << YAML::Flow << *node_;
  return abbreviate(e.c_str());
}

void DataNode::fail(const std::string& reason) const {
  throw DataFileError(file_, line(), path_, valueText(), reason);
}

std::string DataNode::asString() const {
  if (!isScalar()) fail("must be a text value");
  const std::string s = node_->Scalar();
  if (s.empty()) fail("must not be empty");
  return s;
}

double DataNode::asDouble() const {
  if (!isScalar()) fail("must be a number");
  const std::string& s = node_->Scalar();
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    fail("must be a number");
  }
  if (used != s.size()) fail("must be a number");
  if (!std::isfinite(v)) fail("must be a finite number");
  return v;
}

double DataNode::asDouble(double min, double max) const {
  const double v = asDouble();
  if (v < min || v > max) {
    std::ostringstream os;
    os << "must be in [" << min << ", " << max << "]";
    fail(os.str());
  }
  return v;
}

long DataNode::asInt() const {
  if (!isScalar()) fail("must be an integer");
  const std::string& s = node_->Scalar();
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(s, &used);
  } catch (const std::exception&) {
    fail("must be an integer");
  }
  if (used != s.size()) fail("must be an integer");
  return v;
}

long DataNode::asInt(long min, long max) const {
  const long v = asInt();
  if (v < min || v > max) {
    fail("must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return v;
}

bool DataNode::asBool() const {
  if (!isScalar()) fail("must be true or false");
  const std::string& s = node_->Scalar();
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  fail("must be true or false");
}

Eigen::Vector2d DataNode::asPoint2() const {
  if (!isSequence() || node_->size() != 2) fail("must be a point [x, y]");
  return Eigen::Vector2d(at(0).asDouble(), at(1).asDouble());
}

std::vector<Eigen::Vector2d> DataNode::asPoints2(std::size_t min_points) const {
  const std::size_t n = size(min_points);
  std::vector<Eigen::Vector2d> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(at(i).asPoint2());
  return out;
}

std::vector<double> DataNode::asDoubles(std::size_t min_size, std::size_t max_size) const {
  const std::size_t n = size(min_size, max_size);
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(at(i).asDouble());
  return out;
}

std::vector<std::string> DataNode::asStrings() const {
  const std::size_t n = size();
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(at(i).asString());
  return out;
}

double DataNode::get(const std::string& key, double d) const {
  return has(key) ? (*this)[key].asDouble() : d;
}
long DataNode::get(const std::string& key, long d) const {
  return has(key) ? (*this)[key].asInt() : d;
}
int DataNode::get(const std::string& key, int d) const {
  return has(key) ? static_cast<int>((*this)[key].asInt(-2147483647L, 2147483647L)) : d;
}
bool DataNode::get(const std::string& key, bool d) const {
  return has(key) ? (*this)[key].asBool() : d;
}
std::string DataNode::get(const std::string& key, const char* d) const {
  return has(key) ? (*this)[key].asString() : std::string(d);
}

std::string resolvePath(const std::string& path, const std::string& relative_to_file) {
  if (path.empty() || path.front() == '/') return path;
  const auto slash = relative_to_file.find_last_of('/');
  if (slash == std::string::npos) return path;
  return relative_to_file.substr(0, slash + 1) + path;
}

}  // namespace orchard_common
