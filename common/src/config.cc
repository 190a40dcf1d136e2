#include "fpr/common/config.h"
#include "fpr/common/files.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fpr {

namespace {

std::string FormatNumber(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// yaml-cpp shares an aliased node rather than copying it, but every walk of
// the tree (ours, a Clone, a lookup) visits it once per alias: nested
// aliases (`b: [*a, *a, ...]` on `a: [...]`, nine levels deep) make a 3 KB
// file a tree of billions of nodes, and every reader hung on it. The
// document's size with its aliases expanded is counted from the parser's
// events, without building it, and a file past kMaxExpandedNodes refused.
constexpr std::size_t kMaxExpandedNodes = 1'000'000;

class ExpandedSizeCounter final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t anchor) override { Leaf(anchor); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    Add(anchor < sizes_.size() ? sizes_[anchor] : 1, mark);
  }
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t anchor, const std::string&) override {
    Leaf(anchor);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    open_.push_back({anchor, 1, mark});
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    open_.push_back({anchor, 1, mark});
  }
  void OnMapEnd() override { Close(); }

  std::size_t total() const { return total_; }
  bool too_big() const { return too_big_; }
  YAML::Mark where() const { return where_; }

 private:
  struct Open {
    YAML::anchor_t anchor;
    std::size_t size;
    YAML::Mark mark;
  };
  void Record(YAML::anchor_t anchor, std::size_t size) {
    if (anchor == YAML::NullAnchor) return;
    if (sizes_.size() <= anchor) sizes_.resize(anchor + 1, 1);
    sizes_[anchor] = size;
  }
  void Add(std::size_t size, const YAML::Mark& mark) {
    std::size_t& into = open_.empty() ? total_ : open_.back().size;
    into = std::min(into + size, kMaxExpandedNodes + 1);
    if (into > kMaxExpandedNodes && !too_big_) {
      too_big_ = true;
      where_ = mark;
    }
  }
  void Leaf(YAML::anchor_t anchor) {
    Record(anchor, 1);
    Add(1, YAML::Mark());
  }
  void Close() {
    if (open_.empty()) return;
    const Open o = open_.back();
    open_.pop_back();
    Record(o.anchor, o.size);
    Add(o.size, o.mark);
  }
  std::vector<std::size_t> sizes_;
  std::vector<Open> open_;
  std::size_t total_ = 0;
  bool too_big_ = false;
  YAML::Mark where_;
};

// yaml-cpp keeps every entry of a map, and a lookup finds the first: a key
// given twice would silently lose its second value. Refused instead, with
// both lines.
void RefuseDuplicateKeys(const YAML::Node& node, const std::string& source, const std::string& path) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      RefuseDuplicateKeys(node[i], source, path + "[" + std::to_string(i) + "]");
    }
    return;
  }
  if (!node.IsMap()) return;
  std::vector<std::pair<std::string, int>> seen;  // key, line
  for (const auto& kv : node) {
    const int line = kv.first.Mark().line + 1;
    // YAML allows a map or a list as a key ("? [a, b]: 1"); no file of
    // ours has one, and every reader compares keys as names (found by the
    // fuzz targets: yaml-cpp's bad conversion escaped the loaders).
    if (!kv.first.IsScalar()) {
      throw ConfigError(source + ":" + std::to_string(line) + ": a key " + (path.empty() ? "" : "in '" + path + "' ") +
                        "that is not a plain name (a map or a list used as a key)");
    }
    const std::string key = kv.first.Scalar();
    const std::string child = path.empty() ? key : path + "." + key;
    for (const auto& [k, first] : seen) {
      if (k == key && !key.empty()) {
        throw ConfigError(source + ":" + std::to_string(line) + ": key '" + child + "' given twice (first at line " +
                          std::to_string(first) + ")");
      }
    }
    seen.emplace_back(key, line);
    RefuseDuplicateKeys(kv.second, source, child);
  }
}

}  // namespace

namespace {
std::string_view Trimmed(std::string_view t) {
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.remove_prefix(1);
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.remove_suffix(1);
  if (t.size() > 1 && t.front() == '+' && t[1] != '-' && t[1] != '+') t.remove_prefix(1);
  return t;
}
}  // namespace

std::optional<double> ParseNumber(std::string_view text, bool allow_non_finite) {
  const std::string_view t = Trimmed(text);
  double v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) return std::nullopt;
  if (!allow_non_finite && !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<long long> ParseInteger(std::string_view text) {
  const std::string_view t = Trimmed(text);
  long long v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) return std::nullopt;
  return v;
}

bool Range::Contains(double v) const {
  if (min_open ? !(v > min) : !(v >= min)) return false;
  if (max_open ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Range::Describe() const {
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  if (has_min && has_max) {
    return std::string("in ") + (min_open ? "(" : "[") + FormatNumber(min) + ", " + FormatNumber(max) +
           (max_open ? ")" : "]");
  }
  if (has_min) return std::string(min_open ? "> " : ">= ") + FormatNumber(min);
  if (has_max) return std::string(max_open ? "< " : "<= ") + FormatNumber(max);
  return "any finite number";
}

struct ConfigNode::Impl {
  YAML::Node node;
  std::shared_ptr<const std::string> source;
  std::string path;
};

ConfigNode::ConfigNode(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

ConfigNode ConfigNode::LoadString(const std::string& text, const std::string& source_name) {
  auto source = std::make_shared<const std::string>(source_name);
  YAML::Node root;
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    ExpandedSizeCounter counter;
    while (parser.HandleNextDocument(counter) && !counter.too_big()) {
    }
    if (counter.too_big()) {
      const YAML::Mark m = counter.where();
      throw ConfigError(source_name + (m.is_null() ? std::string() : ":" + std::to_string(m.line + 1)) +
                        ": its aliases expand it past " + std::to_string(kMaxExpandedNodes) +
                        " nodes (an alias bomb?): refused");
    }
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source_name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw ConfigError(source_name + ": file is empty");
  if (!root.IsMap()) throw ConfigError(source_name + ": expected a map of keys at the top level");
  RefuseDuplicateKeys(root, source_name, "");
  return ConfigNode(std::make_shared<const Impl>(Impl{root, source, ""}));
}

ConfigNode ConfigNode::LoadFile(const std::string& path,
                                const std::vector<std::pair<std::string, std::string>>& overrides) {
  const ConfigNode base = LoadFile(path);
  if (overrides.empty()) return base;
  YAML::Node root = YAML::Clone(base.impl_->node);
  for (const auto& [key, value] : overrides) {
    const std::string what = "override " + key + "=" + value + " of " + path;
    YAML::Node parsed;
    try {
      parsed = YAML::Load(value);
    } catch (const YAML::ParserException& e) {
      throw ConfigError(what + ": not a YAML value: " + e.msg);
    }
    std::vector<std::string> parts;
    for (std::size_t from = 0;;) {
      const std::size_t dot = key.find('.', from);
      parts.push_back(key.substr(from, dot == std::string::npos ? std::string::npos : dot - from));
      if (dot == std::string::npos) break;
      from = dot + 1;
    }
    // yaml-cpp's operator[] on a non-const node creates what is missing;
    // nodes are handles, so the walk keeps one per level.
    std::vector<YAML::Node> chain{root};
    for (std::size_t k = 0; k < parts.size(); ++k) {
      if (parts[k].empty()) throw ConfigError(what + ": empty key");
      YAML::Node& at = chain.back();
      if (!at.IsMap()) throw ConfigError(what + ": '" + parts[k] + "' is under a value that is not a map");
      if (k + 1 == parts.size()) {
        at[parts[k]] = parsed;
      } else {
        if (!at[parts[k]]) at[parts[k]] = YAML::Node(YAML::NodeType::Map);
        chain.push_back(at[parts[k]]);
      }
    }
  }
  return ConfigNode(std::make_shared<const Impl>(Impl{root, base.impl_->source, ""}));
}

ConfigNode ConfigNode::LoadFile(const std::string& path) {
  // A regular file of bounded size: /dev/zero, a FIFO or /dev/urandom (or a
  // link to them) is refused at once instead of read for ever.
  if (IsDirectory(path)) throw ConfigError(path + ": is a folder, not a YAML file");
  return LoadString(ReadRegularFile(path, kMaxConfigFileBytes, "YAML file"), path);
}

const std::string& ConfigNode::path() const { return impl_->path; }
const std::string& ConfigNode::source() const { return *impl_->source; }

std::string ConfigNode::Where() const {
  std::string where = *impl_->source;
  const YAML::Mark mark = impl_->node.Mark();
  if (!mark.is_null()) {
    // Appended piecewise: GCC 12 at -O3 reports a false -Wrestrict on
    // `str += "literal" + std::string` (GCC bug 105651).
    where += ':';
    where += std::to_string(mark.line + 1);
  }
  if (!impl_->path.empty()) where += ": key '" + impl_->path + "'";
  return where;
}

void ConfigNode::Fail(const std::string& message) const { throw ConfigError(Where() + ": " + message); }

bool ConfigNode::IsMap() const { return impl_->node.IsMap(); }
bool ConfigNode::IsSequence() const { return impl_->node.IsSequence(); }
bool ConfigNode::IsScalar() const { return impl_->node.IsScalar(); }
bool ConfigNode::IsNull() const { return impl_->node.IsNull(); }

bool ConfigNode::Has(std::string_view key) const {
  return impl_->node.IsMap() && static_cast<bool>(impl_->node[std::string(key)]);
}

std::optional<ConfigNode> ConfigNode::OptionalChild(std::string_view key) const {
  if (!impl_->node.IsMap()) Fail("expected a map with key '" + std::string(key) + "'");
  const YAML::Node child = impl_->node[std::string(key)];
  if (!child) return std::nullopt;
  const std::string child_path = impl_->path.empty() ? std::string(key) : impl_->path + "." + std::string(key);
  return ConfigNode(std::make_shared<const Impl>(Impl{child, impl_->source, child_path}));
}

ConfigNode ConfigNode::Child(std::string_view key) const {
  std::optional<ConfigNode> child = OptionalChild(key);
  if (!child) Fail("missing required key '" + std::string(key) + "'");
  return *child;
}

void ConfigNode::ExpectOnlyKeys(std::initializer_list<std::string_view> allowed) const {
  ExpectOnlyKeys(std::span<const std::string_view>(allowed.begin(), allowed.size()));
}

void ConfigNode::ExpectOnlyKeys(std::span<const std::string_view> allowed) const {
  if (!impl_->node.IsMap()) Fail("expected a map");
  for (const auto& kv : impl_->node) {
    const std::string key = kv.first.as<std::string>();
    bool known = false;
    for (std::string_view a : allowed) known = known || a == key;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      const std::string child_path = impl_->path.empty() ? key : impl_->path + "." + key;
      const YAML::Mark mark = kv.first.Mark();
      throw ConfigError(*impl_->source + (mark.is_null() ? "" : ":" + std::to_string(mark.line + 1)) +
                        ": unknown key '" + child_path + "' (allowed here: " + list + ")");
    }
  }
}

std::size_t ConfigNode::Size() const {
  if (!impl_->node.IsSequence()) Fail("expected a list");
  return impl_->node.size();
}

ConfigNode ConfigNode::At(std::size_t index) const {
  if (index >= Size()) Fail("index " + std::to_string(index) + " out of range");
  return ConfigNode(std::make_shared<const Impl>(
      Impl{impl_->node[index], impl_->source, impl_->path + "[" + std::to_string(index) + "]"}));
}

double ConfigNode::AsDouble(const Range& range) const {
  if (!impl_->node.IsScalar()) Fail("expected a number");
  const std::string& text = impl_->node.Scalar();
  double v = 0.0;
  const std::optional<double> parsed = ParseNumber(text);
  if (!parsed) Fail("'" + text + "' is not a finite number");
  v = *parsed;
  if (!range.Contains(v)) Fail("value " + text + " is out of range: must be " + range.Describe());
  return v;
}

long long ConfigNode::AsInt(long long min, long long max) const {
  if (!impl_->node.IsScalar()) Fail("expected an integer");
  const std::string& text = impl_->node.Scalar();
  long long v = 0;
  const std::optional<long long> parsed = ParseInteger(text);
  if (!parsed) Fail("'" + text + "' is not an integer");
  v = *parsed;
  if (v < min || v > max) {
    Fail("value " + text + " is out of range: must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return v;
}

bool ConfigNode::AsBool() const {
  if (!impl_->node.IsScalar()) Fail("expected true or false");
  bool v = false;
  if (!YAML::convert<bool>::decode(impl_->node, v)) Fail("'" + impl_->node.Scalar() + "' is not true or false");
  return v;
}

std::string ConfigNode::AsString() const {
  if (!impl_->node.IsScalar()) Fail("expected a string");
  return impl_->node.Scalar();
}

std::string ConfigNode::AsEnum(std::initializer_list<std::string_view> allowed) const {
  const std::string v = AsString();
  std::string list;
  for (std::string_view a : allowed) {
    if (a == v) return v;
    list += (list.empty() ? "" : ", ") + std::string(a);
  }
  Fail("'" + v + "' is not one of: " + list);
}

std::vector<double> ConfigNode::AsDoubleList(const Range& range, std::optional<std::size_t> expected_size) const {
  if (!impl_->node.IsSequence()) {
    Fail(expected_size ? "expected a list of " + std::to_string(*expected_size) + " numbers"
                       : "expected a list of numbers");
  }
  const std::size_t n = impl_->node.size();
  if (expected_size && n != *expected_size) {
    Fail("expected " + std::to_string(*expected_size) + " numbers, got " + std::to_string(n));
  }
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(At(i).AsDouble(range));
  return out;
}

Eigen::Vector3d ConfigNode::AsVector3(const Range& range) const {
  const std::vector<double> v = AsDoubleList(range, 3);
  return {v[0], v[1], v[2]};
}

Pose ConfigNode::AsPose() const {
  ExpectOnlyKeys({"p", "q"});
  const Eigen::Vector3d p = GetVector3("p");
  const ConfigNode qn = Child("q");
  const std::vector<double> q = qn.AsDoubleList(Range::Any(), 4);
  const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);  // files write qw, qx, qy, qz
  if (!(std::abs(quat.norm() - 1.0) <= 1e-3)) {
    qn.Fail("quaternion [qw, qx, qy, qz] must have unit norm (within 1e-3), got norm " + std::to_string(quat.norm()));
  }
  return PoseFromPositionQuaternion(p, quat.normalized());
}

Eigen::Matrix3d ConfigNode::AsMatrix3() const {
  if (!impl_->node.IsSequence() || (impl_->node.size() != 3)) {
    Fail("expected a 3x3 matrix as three rows [[..], [..], [..]] or its diagonal [a, b, c]");
  }
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  if (impl_->node[0].IsScalar()) {
    const Eigen::Vector3d d = AsVector3();
    m.diagonal() = d;
    return m;
  }
  for (std::size_t r = 0; r < 3; ++r) m.row(static_cast<Eigen::Index>(r)) = At(r).AsVector3().transpose();
  return m;
}

}  // namespace fpr
