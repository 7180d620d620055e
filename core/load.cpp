#include "load.hpp"

#include "assemble.hpp"
#include "forces.hpp"
#include "kinematics.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

namespace jumpsim {

using nlohmann::json;

InputError::InputError(std::string file, std::string pointer, std::string what)
    : std::runtime_error(file + ": " + (pointer.empty() ? std::string("/") : pointer) + ": " + what),
      file_(std::move(file)), pointer_(std::move(pointer)), detail_(std::move(what)) {}

namespace {

// A key an object has already named: nlohmann would keep the last one silently.
struct DuplicateKey {
  std::string key;
};

// Follows the parser through the document, so that a syntax error, a number that overflows a
// double (1e999) or a duplicate key is reported at the value where parsing stopped.
class ParsePosition {
 public:
  void on(json::parse_event_t event, const json& parsed) {
    using E = json::parse_event_t;
    switch (event) {
      case E::object_start: levels_.push_back({false, false, {}, 0, {}}); break;
      case E::array_start: levels_.push_back({true, false, {}, 0, {}}); break;
      case E::key: {
        Level& l = levels_.back();
        l.key = parsed.get<std::string>();
        l.has_key = true;
        if (!l.keys.insert(l.key).second) throw DuplicateKey{l.key};
        break;
      }
      case E::object_end:
      case E::array_end: levels_.pop_back(), next(); break;
      case E::value: next(); break;
    }
  }
  std::string pointer() const {
    json::json_pointer p;
    for (const Level& l : levels_) {
      if (l.is_array) {
        p /= l.index;
      } else {
        if (!l.has_key) break;
        p /= l.key;
      }
    }
    return p.to_string();
  }

 private:
  struct Level {
    bool is_array, has_key;
    std::string key;
    std::size_t index;
    std::set<std::string> keys;  // an object's keys so far
  };
  void next() {
    if (!levels_.empty() && levels_.back().is_array) ++levels_.back().index;
  }
  std::vector<Level> levels_;
};

// In a model file, the pointer of an overflowing literal with the elements named, as the
// model's other messages name them (a study's messages keep indices): an element's name may come
// after the literal in the file, so the file is read once more with the literal (quoted in
// nlohmann's message) as null. The index form if that fails.
std::string named_at_overflow(const std::string& path, const std::string& pointer, const std::string& message) {
  const std::size_t open = message.find('\''), close = message.rfind('\'');
  if (open == std::string::npos || close <= open + 1) return pointer;
  const std::string literal = message.substr(open + 1, close - open - 1);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto number_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+'; };
  for (std::size_t at = text.find(literal); at != std::string::npos; at = text.find(literal, at + 4)) {
    std::size_t begin = at;
    if (begin > 0 && text[begin - 1] == '-') --begin;  // the sign, if nlohmann quoted the digits alone
    const std::size_t end = at + literal.size();
    if ((begin == 0 || !number_char(text[begin - 1])) && (end == text.size() || !number_char(text[end])))
      text.replace(begin, end - begin, "null");
  }
  const json document = json::parse(text, nullptr, false, true);
  const bool model = document.is_object() && document.contains("bodies");
  return model ? name_pointer(document, pointer) : pointer;
}

}  // namespace

json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open file");
  ParsePosition where;
  try {
    // Comments (// and /* */) are allowed, so that a model or study can explain itself.
    constexpr bool allow_exceptions = true, ignore_comments = true;
    return json::parse(
        in, [&where](int, json::parse_event_t event, json& parsed) { return where.on(event, parsed), true; }, allow_exceptions,
        ignore_comments);
  } catch (const DuplicateKey& d) {
    throw InputError(path, where.pointer(), "duplicate key '" + d.key + "': an object names each key once (the later value would silently win)");
  } catch (const json::out_of_range& e) {  // nlohmann refuses a literal that overflows a double
    throw InputError(path, named_at_overflow(path, where.pointer(), e.what()), std::string("must be finite: ") + e.what());
  } catch (const json::exception& e) {
    throw InputError(path, where.pointer(), std::string("invalid JSON: ") + e.what());
  } catch (const std::ios_base::failure& e) {  // e.g. a directory
    throw InputError(path, "", std::string("cannot read file: ") + e.what());
  }
}

namespace {

// Edits (insert, delete, change, swap two neighbours) from a to b; 3 when it is more than 2.
std::size_t key_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  if ((n > m ? n - m : m - n) > 2) return 3;
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return std::min<std::size_t>(d[n][m], 3);
}

}  // namespace

bool near_miss(std::string_view a, std::string_view b) {
  const std::size_t d = key_distance(a, b);
  return a != b && d <= 2 && d < std::min(a.size(), b.size());
}

std::string nearest_key(std::string_view typed, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_distance = 3;
  for (const std::string& k : known)
    if (near_miss(typed, k) && key_distance(typed, k) < best_distance) best = k, best_distance = key_distance(typed, k);
  return best;
}

Override parse_override(const std::string& assignment, const std::string& file) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0 || assignment[0] != '/')
    throw InputError(file, "", "--set expects /json/pointer=VALUE, got '" + assignment + "'");
  Override o;
  o.pointer = assignment.substr(0, eq);
  try {
    o.value = json::parse(assignment.substr(eq + 1));
  } catch (const json::out_of_range&) {  // 1e999 overflows a double
    throw InputError(file, o.pointer, "must be finite, got '" + assignment.substr(eq + 1) + "'");
  } catch (const json::exception&) {
    throw InputError(file, o.pointer, "--set value is not JSON: '" + assignment.substr(eq + 1) + "'");
  }
  return o;
}

bool pointer_tokens(const std::string& pointer, std::vector<std::string>& tokens) {
  json::json_pointer parsed;
  try {
    parsed = json::json_pointer(pointer);
  } catch (const json::exception&) {
    return false;
  }
  tokens.clear();
  for (json::json_pointer p = parsed; !p.empty(); p = p.parent_pointer()) tokens.insert(tokens.begin(), p.back());
  return true;
}

std::string resolve_names(const json& document, const std::string& pointer) {
  std::vector<std::string> tokens;
  if (!pointer_tokens(pointer, tokens)) return pointer;  // not a pointer: the caller's own check reports it
  json::json_pointer out;
  const json* node = &document;
  bool renamed = false;
  auto is_index = [](const std::string& t) { return !t.empty() && t.find_first_not_of("0123456789") == std::string::npos; };
  for (const std::string& token : tokens) {
    const json* next = nullptr;
    if (node && node->is_array() && !is_index(token)) {
      for (std::size_t i = 0; i < node->size() && !next; ++i)
        if ((*node)[i].is_object() && (*node)[i].contains("name") && (*node)[i]["name"] == token) {
          out /= i;
          next = &(*node)[i];
          renamed = true;
        }
      if (next) {
        node = next;
        continue;
      }
    }
    out /= token;
    if (node && node->is_object() && node->contains(token)) next = &(*node)[token];
    else if (node && node->is_array() && is_index(token) && token.size() < 10 && std::stoul(token) < node->size()) next = &(*node)[std::stoul(token)];
    node = next;
  }
  return renamed ? out.to_string() : pointer;
}

std::string name_pointer(const json& document, const std::string& pointer) {
  std::vector<std::string> tokens;
  if (!pointer_tokens(resolve_names(document, pointer), tokens)) return pointer;
  auto is_index = [](const std::string& t) { return !t.empty() && t.size() < 10 && t.find_first_not_of("0123456789") == std::string::npos; };
  json::json_pointer out;
  const json* node = &document;
  for (const std::string& token : tokens) {
    const json* next = nullptr;
    std::string written = token;
    if (node && node->is_array() && is_index(token) && std::stoul(token) < node->size()) {
      next = &(*node)[std::stoul(token)];
      // By name where that name is the element's alone and cannot be read as an index.
      const json& name = next->is_object() && next->contains("name") ? (*next)["name"] : json();
      if (name.is_string() && !name.get<std::string>().empty() && !is_index(name.get<std::string>()) &&
          std::count_if(node->begin(), node->end(), [&](const json& e) { return e.is_object() && e.contains("name") && e["name"] == name; }) == 1)
        written = name.get<std::string>();
    } else if (node && node->is_object() && node->contains(token)) {
      next = &(*node)[token];
    }
    out /= written;
    node = next;
  }
  return out.to_string();
}

void apply_override(json& document, const Override& o, const std::string& file) {
  json::json_pointer ptr;
  try {
    ptr = json::json_pointer(resolve_names(document, o.pointer));
  } catch (const json::exception&) {
    throw InputError(file, o.pointer, "not a valid JSON pointer");
  }
  if (!document.contains(ptr)) throw InputError(file, o.pointer, "no such value in the model");
  document[ptr] = o.value;
}

namespace {

std::string type_name(const json& j) { return j.type_name(); }


// Reads one JSON object, remembering which keys were used so that anything left over
// (a misspelt key) is reported instead of silently ignored.
class ObjectReader {
 public:
  // The document's root object.
  ObjectReader(const json& j, const std::string& file) : j_(j), file_(file) { take_members(); }
  // The object at parent's `key` (or, with index >= 0, element `index` of the array there).
  // Its JSON pointer is only spelt out for an error message.
  ObjectReader(const json& j, const ObjectReader& parent, std::string key, std::ptrdiff_t index = -1)
      : j_(j), file_(parent.file_), parent_(&parent), key_(std::move(key)), index_(index) {
    take_members();
  }

  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    throw InputError(file_, key.empty() ? pointer() : at(key), what);
  }
  std::string pointer() const {
    if (!parent_) return "";
    std::string p = parent_->at(key_);
    return index_ >= 0 ? p + "/" + std::to_string(index_) : p;
  }
  std::string at(std::string_view key) const {  // a key with '~' or '/' is escaped (RFC 6901)
    return (json::json_pointer(pointer()) / std::string(key)).to_string();
  }
  bool has(std::string_view key) const { return find(key) != nullptr; }

  const json& raw(std::string_view key) {
    const json* v = optional(key);
    if (!v) {
      // A misspelt key explains the missing one: the typo is the error to fix.
      for (const Member& m : members_)
        if (!m.used && near_miss(m.key, key)) fail(m.key, "unknown key; did you mean \"" + std::string(key) + "\"?");
      fail(key, "missing required value");
    }
    return *v;
  }
  const json* optional(std::string_view key) {
    Member* m = find(key);
    if (!m) {
      absent_.emplace_back(key);  // a key a misspelt one may have meant
      return nullptr;
    }
    m->used = true;
    return m->value;
  }

  double number(std::string_view key) { return check_number(raw(key), key); }
  double number(std::string_view key, double fallback) {
    const json* v = optional(key);
    return v ? check_number(*v, key) : fallback;
  }
  double positive(std::string_view key) {
    const double v = number(key);
    if (!obeys(NumberRule::positive, v)) fail(key, "must be positive, got " + json(v).dump());
    return v;
  }
  double positive(std::string_view key, double fallback) {
    const double v = number(key, fallback);
    if (!obeys(NumberRule::positive, v)) fail(key, "must be positive, got " + json(v).dump());
    return v;
  }
  double non_negative(std::string_view key, double fallback) {
    const double v = number(key, fallback);
    if (!obeys(NumberRule::non_negative, v)) fail(key, "must not be negative, got " + json(v).dump());
    return v;
  }
  bool boolean(std::string_view key, bool fallback) {
    const json* v = optional(key);
    if (!v) return fallback;
    if (!v->is_boolean()) fail(key, "expected a boolean, got " + type_name(*v));
    return v->get<bool>();
  }
  std::string string(std::string_view key) {
    const json& v = raw(key);
    if (!v.is_string()) fail(key, "expected a string, got " + type_name(v));
    return v.get<std::string>();
  }
  std::string string(std::string_view key, const std::string& fallback) {
    return has(key) ? string(key) : fallback;
  }
  Vec2 vec2(std::string_view key) { return check_vec2(raw(key), [&] { return at(key); }); }
  Vec2 vec2(std::string_view key, const Vec2& fallback) {
    const json* v = optional(key);
    return v ? check_vec2(*v, [&] { return at(key); }) : fallback;
  }
  const json& array(std::string_view key, bool required = true) {
    static const json empty = json::array();
    const json* v = required ? &raw(key) : optional(key);
    if (!v) return empty;
    if (!v->is_array()) fail(key, "expected an array, got " + type_name(*v));
    return *v;
  }

  // pointer() names the value in an error; it is only called when there is one.
  template <class Pointer>
  Vec2 check_vec2(const json& v, Pointer&& pointer) const {
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      throw InputError(file_, pointer(), "expected [x, y] (two numbers)");
    const Vec2 p(v[0].get<double>(), v[1].get<double>());
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) throw InputError(file_, pointer(), "must be finite");
    return p;
  }

  void finish() const {
    for (const Member& m : members_) {
      if (m.used) continue;
      if (const std::string known = nearest_key(m.key, absent_); !known.empty())
        fail(m.key, "unknown key; did you mean \"" + known + "\"?");
      fail(m.key, "unknown key");
    }
  }

 private:
  double check_number(const json& v, std::string_view key) const {
    // nlohmann parses NaN/Infinity as invalid JSON, but --set or a library caller can still
    // hand us a non-finite double, and a huge literal overflows to infinity.
    if (!v.is_number()) fail(key, "expected a number, got " + type_name(v));
    const double d = v.get<double>();
    if (!obeys(NumberRule::finite, d)) fail(key, "must be finite");
    return d;
  }

  // The object's members in a flat list: a handful each, so a linear search (which compares
  // lengths first) beats the map's string comparisons, and a flag per member records its use.
  struct Member {
    std::string_view key;  // the document's own key
    const json* value;
    bool used;
  };
  void take_members() {
    if (!j_.is_object()) fail("", "expected an object, got " + type_name(j_));
    members_.reserve(j_.size());
    for (auto it = j_.begin(); it != j_.end(); ++it) members_.push_back({it.key(), &*it, false});
  }
  Member* find(std::string_view key) { return find_in(members_, key); }
  const Member* find(std::string_view key) const { return find_in(members_, key); }
  template <class Members>
  static auto find_in(Members& members, std::string_view key) -> decltype(&members[0]) {
    for (auto& m : members)
      if (m.key == key) return &m;
    return nullptr;
  }

  const json& j_;
  const std::string& file_;
  const ObjectReader* parent_ = nullptr;  // outlives this reader (readers nest on the stack)
  std::string key_;
  std::ptrdiff_t index_ = -1;
  std::vector<Member> members_;
  std::vector<std::string> absent_;  // keys asked for that the object does not have
};

std::string index_pointer(const std::string& base, std::size_t i) { return base + "/" + std::to_string(i); }

class ModelBuilder {
 public:
  ModelBuilder(const json& doc, const std::string& file) : doc_(doc), file_(file) {}

  Model build() {
    ObjectReader root(doc_, file_);
    model_.source = file_;
    root.string("name", "");
    root.string("description", "");
    model_.gravity = root.non_negative("gravity", 9.81);
    read_bodies(root);
    read_joints(root);
    read_epj(root);
    read_couplings(root);
    read_springs(root);
    read_torsion_springs(root);
    read_stops(root);
    read_ground(root);
    read_solver(root);
    read_outputs(root);
    root.finish();
    check_tree();
    model_.initial_q = assemble_initial_pose(model_);
    return std::move(model_);
  }

 private:
  int body_ref(ObjectReader& r, std::string_view key) {
    const std::string name = r.string(key);
    const int i = model_.body_index(name);
    if (i < 0) r.fail(key, "no body named '" + name + "'");
    return i;
  }
  int joint_ref(ObjectReader& r, std::string_view key) {
    const std::string name = r.string(key);
    const int i = model_.joint_index(name);
    if (i < 0) r.fail(key, "no joint named '" + name + "'");
    return i;
  }
  // A point on a body: a named point of that body, or [x, y] in its frame.
  Vec2 point_on(ObjectReader& r, std::string_view key, int body) {
    return point_of(r, model_.bodies[body], r.raw(key), [&] { return r.at(key); });
  }
  // v, [x, y] or the name of one of b's points, in b's frame; pointer() names v in an error.
  template <class Pointer>
  Vec2 point_of(ObjectReader& r, const Body& b, const json& v, Pointer&& pointer) const {
    if (v.is_string()) {
      for (const auto& p : b.points)
        if (p.name == v.get<std::string>()) return p.local;
      throw InputError(file_, pointer(), "body '" + b.name + "' has no point named '" + v.get<std::string>() + "'");
    }
    if (!v.is_array()) throw InputError(file_, pointer(), "expected [x, y] (two numbers) or the name of a point of '" + b.name + "'");
    return r.check_vec2(v, pointer);
  }
  // "body.point" -> a point relative to that body's CoM.
  BodyPoint body_point(ObjectReader& r, std::string_view key) {
    return body_point_at(r.raw(key), [&] { return r.at(key); });
  }
  // pointer() names the value in an error; it is only called when there is one.
  template <class Pointer>
  BodyPoint body_point_at(const json& v, Pointer&& pointer) {
    if (!v.is_string()) throw InputError(file_, pointer(), "expected \"body.point\", got " + type_name(v));
    const std::string& ref = v.get_ref<const std::string&>();
    const auto dot = ref.find('.');
    if (dot == std::string::npos) throw InputError(file_, pointer(), "expected \"body.point\", got '" + ref + "'");
    const std::string_view body_name = std::string_view(ref).substr(0, dot), point_name = std::string_view(ref).substr(dot + 1);
    BodyPoint bp;
    bp.name = ref;
    bp.body = model_.body_index(std::string(body_name));
    if (bp.body < 0) throw InputError(file_, pointer(), "no body named '" + std::string(body_name) + "'");
    const Body& b = model_.bodies[bp.body];
    for (const auto& p : b.points)
      if (p.name == point_name) {
        bp.local = p.local - b.com;
        return bp;
      }
    throw InputError(file_, pointer(), "body '" + b.name + "' has no point named '" + std::string(point_name) + "'");
  }
  Vec2 rel(int body, const Vec2& p) const { return p - model_.bodies[body].com; }

  void read_bodies(ObjectReader& root) {
    const json& arr = root.array("bodies");
    if (arr.empty()) root.fail("bodies", "at least one body is required");
    if (arr.size() > static_cast<std::size_t>(kMaxBodies))
      root.fail("bodies", "at most " + std::to_string(kMaxBodies) + " bodies are supported");
    std::set<std::string> names;
    for (std::size_t i = 0; i < arr.size(); ++i) {
      ObjectReader r(arr[i], root, "bodies", static_cast<std::ptrdiff_t>(i));
      Body b;
      b.name = r.string("name");
      if (b.name.empty() || b.name.find('.') != std::string::npos) r.fail("name", "must be non-empty and contain no '.'");
      if (!names.insert(b.name).second) r.fail("name", "duplicate body name '" + b.name + "'");
      b.mass = r.positive("mass");
      b.inertia = r.positive("inertia");
      b.com = r.vec2("com");
      if (r.has("angle")) {
        b.has_initial_angle = true;
        b.initial_angle = r.number("angle");
      }
      if (const json* pts = r.optional("points")) {
        ObjectReader pr(*pts, r, "points");
        for (const auto& [name, value] : pts->items()) {
          b.points.push_back({name, pr.vec2(name)});
        }
        pr.finish();
      }
      // A vertex is [x, y] or the name of one of the body's points, so that an outline follows
      // the points a study or a calibration moves (a link drawn from "hip" to "knee").
      const json& outline = r.array("outline", false);
      // Every vertex is a ground contact whose height the simulation watches and that joins
      // each impact's constraint set; a drawing's thousands of vertices belong elsewhere.
      constexpr std::size_t kMaxOutlineVertices = 1000;
      if (outline.size() > kMaxOutlineVertices)
        r.fail("outline", "has " + std::to_string(outline.size()) + " vertices; at most " + std::to_string(kMaxOutlineVertices) +
                              " (each is a ground contact the simulation watches)");
      for (std::size_t k = 0; k < outline.size(); ++k)
        b.outline.push_back(point_of(r, b, outline[k], [&] { return index_pointer(r.at("outline"), k); }));
      r.finish();
      model_.bodies.push_back(std::move(b));
    }
  }

  void read_joints(ObjectReader& root) {
    const json& arr = root.array("joints", false);
    std::set<std::string> names{"epj"};
    for (std::size_t i = 0; i < arr.size(); ++i) {
      ObjectReader r(arr[i], root, "joints", static_cast<std::ptrdiff_t>(i));
      Joint j;
      j.name = r.string("name");
      if (!names.insert(j.name).second) r.fail("name", "duplicate joint name '" + j.name + "' ('epj' is reserved)");
      const std::string type = r.string("type", "revolute");
      if (type != "revolute") r.fail("type", "unknown joint type '" + type + "' (known: revolute)");
      j.parent = body_ref(r, "parent");
      j.child = body_ref(r, "child");
      if (j.parent == j.child) r.fail("child", "a joint needs two different bodies");
      j.parent_point = rel(j.parent, point_on(r, "parent_point", j.parent));
      j.child_point = rel(j.child, point_on(r, "child_point", j.child));
      if (r.has("angle")) {
        j.has_initial_angle = true;
        j.initial_angle = r.number("angle");
        if (r.has("guess")) r.fail("guess", "a joint with a given \"angle\" needs no \"guess\"");
      }
      j.angle_guess = r.number("guess", j.initial_angle);
      r.finish();
      model_.joints.push_back(std::move(j));
    }
  }

  void read_epj(ObjectReader& root) {
    const json* node = root.optional("epj");
    if (!node) return;  // a robot without an elastic passive joint
    ObjectReader r(*node, root, "epj");
    Epj& e = model_.epj;
    e.enabled = r.boolean("enabled", true);
    e.body = body_ref(r, "body");
    e.module = body_ref(r, "module");
    if (e.body == e.module) r.fail("module", "the EPJ joins two different bodies");
    e.joint_x = r.number("joint_x");
    e.joint_y = r.number("joint_y");
    e.stiffness = r.positive("stiffness");
    e.natural_length = r.positive("natural_length");
    e.damping = r.non_negative("damping", 0.0);
    e.l_oc = r.positive("l_oc");
    e.l_od = r.positive("l_od");
    e.d_angle = r.number("d_angle");
    e.phi0 = r.number("phi0");
    const std::string opens = r.string("opens", "counterclockwise");
    if (opens == "counterclockwise") e.sense = +1;
    else if (opens == "clockwise") e.sense = -1;
    else r.fail("opens", "expected \"counterclockwise\" or \"clockwise\", got '" + opens + "'");
    if (!(e.phi0 > 0 && e.phi0 < M_PI)) r.fail("phi0", "must lie in (0, pi): the angle between OC and OD");
    if (r.has("module_origin")) {
      e.has_module_origin = true;
      e.module_origin = r.vec2("module_origin");
    }
    ObjectReader t(r.raw("release"), r, "release");
    if (t.has("time") == t.has("joint")) t.fail("", "give either \"joint\" and \"angle\", or \"time\"");
    if (t.has("time")) {
      e.release.time = t.non_negative("time", 0.0);
    } else {
      e.release.joint = joint_ref(t, "joint");
      e.release.angle = t.number("angle");
    }
    t.finish();
    r.finish();
    Joint j;
    j.name = "epj";
    j.parent = e.body;
    j.child = e.module;
    j.has_initial_angle = true;  // shut: module frame aligned with the body frame
    j.initial_angle = 0.0;
    model_.epj_joint = static_cast<int>(model_.joints.size());
    model_.joints.push_back(j);
    place_epj(model_);
  }

  void read_couplings(ObjectReader& root) {
    const json& arr = root.array("couplings", false);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      ObjectReader r(arr[i], root, "couplings", static_cast<std::ptrdiff_t>(i));
      Coupling c;
      c.name = r.string("name");
      c.joint = joint_ref(r, "joint");
      c.driver = joint_ref(r, "driver");
      if (c.joint == c.driver) r.fail("driver", "a coupling needs two different joints");
      if (c.joint == model_.epj_joint || c.driver == model_.epj_joint) r.fail("joint", "the EPJ cannot be coupled");
      c.ratio = r.number("ratio");
      c.offset = r.number("offset", 0.0);
      if (model_.joints[c.joint].has_initial_angle)
        r.fail("joint", "joint '" + model_.joints[c.joint].name + "' is coupled: its angle follows the driver, remove its \"angle\"");
      r.finish();
      model_.couplings.push_back(c);
    }
  }

  void read_springs(ObjectReader& root) {
    const json& arr = root.array("springs", false);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      ObjectReader r(arr[i], root, "springs", static_cast<std::ptrdiff_t>(i));
      LinearSpring s;
      s.name = r.string("name");
      const BodyPoint a = body_point(r, "a"), b = body_point(r, "b");
      if (a.body == b.body) r.fail("b", "a spring needs two different bodies");
      s.body_a = a.body;
      s.body_b = b.body;
      s.point_a = a.local;
      s.point_b = b.local;
      s.stiffness = r.positive("stiffness");
      s.natural_length = r.non_negative("natural_length", 0.0);
      s.damping = r.non_negative("damping", 0.0);
      r.finish();
      model_.springs.push_back(s);
    }
  }

  void read_torsion_springs(ObjectReader& root) {
    const json& arr = root.array("torsion_springs", false);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      ObjectReader r(arr[i], root, "torsion_springs", static_cast<std::ptrdiff_t>(i));
      TorsionSpring s;
      s.name = r.string("name");
      s.joint = joint_ref(r, "joint");
      s.stiffness = r.positive("stiffness");
      s.rest_angle = r.number("rest_angle");
      s.preload = r.number("preload", 0.0);
      s.damping = r.non_negative("damping", 0.0);
      r.finish();
      model_.torsion_springs.push_back(s);
    }
  }

  void read_stops(ObjectReader& root) {
    const json& arr = root.array("stops", false);
    std::set<std::string> names;  // a stop's name names its events
    for (std::size_t i = 0; i < arr.size(); ++i) {
      ObjectReader r(arr[i], root, "stops", static_cast<std::ptrdiff_t>(i));
      JointStop s;
      s.name = r.string("name");
      if (!names.insert(s.name).second) r.fail("name", "duplicate stop name '" + s.name + "'");
      s.joint = joint_ref(r, "joint");
      if (r.has("max") == r.has("min")) r.fail("", "give exactly one of \"max\" or \"min\"");
      s.side = r.has("max") ? +1 : -1;
      s.limit = r.has("max") ? r.number("max") : r.number("min");
      // The EPJ's joint angle is 0 while shut and grows in its opening sense; its switch holds
      // the other side (phi0), so a stop there can only limit the opening.
      if (s.joint == model_.epj_joint) {
        const double sense = model_.epj.sense;
        const char* key = s.side > 0 ? "max" : "min";
        if (s.side != sense)
          r.fail(key, std::string("the EPJ's switch (phi0) is its stop on this side; a stop on the EPJ limits its opening: give \"") +
                          (sense > 0 ? "max\" > 0 (it opens counter-clockwise)" : "min\" < 0 (it opens clockwise)"));
        if (!(sense * s.limit > 0)) r.fail(key, "must open the EPJ beyond phi0 (" + std::string(sense > 0 ? "> 0" : "< 0") + ")");
      }
      s.lock = r.boolean("lock", true);
      r.finish();
      model_.stops.push_back(s);
    }
  }

  void read_ground(ObjectReader& root) {
    ObjectReader r(root.raw("ground"), root, "ground");
    model_.foot.point = body_point(r, "foot");
    model_.foot.mu = r.positive("mu", 0.8);
    model_.ground_x_foot = r.number("foot_x", 0.0);
    // Every outline vertex can touch the ground; so can the foot after take-off.
    for (std::size_t b = 0; b < model_.bodies.size(); ++b) {
      const Body& body = model_.bodies[b];
      for (std::size_t k = 0; k < body.outline.size(); ++k)
        add_contact({body.name + ".outline[" + std::to_string(k) + "]", static_cast<int>(b), body.outline[k] - body.com});
    }
    const json& initial = r.array("initial_contacts", false);
    for (std::size_t i = 0; i < initial.size(); ++i) {
      auto at = [&] { return index_pointer(r.at("initial_contacts"), i); };
      const int c = add_contact(body_point_at(initial[i], at));
      if (c < 0) throw InputError(file_, at(), "the foot is always on the ground at t = 0; list other points here");
      for (std::size_t k = 0; k < model_.initial_contacts.size(); ++k)
        if (model_.initial_contacts[k] == c)
          throw InputError(file_, at(), "listed twice: the same point as " + index_pointer(r.at("initial_contacts"), k) +
                                            " (or the same pin of a joint)");
      model_.initial_contacts.push_back(c);
    }
    r.finish();
  }

  int add_contact(const BodyPoint& p) {
    const auto same = [](const Vec2& a, const Vec2& b) { return (a - b).norm() < 1e-12; };
    // The points that are p: itself and, through the revolute joints pinned there, the joint's
    // point on every body the pin connects (a pin may join more than two bodies).
    std::vector<std::pair<int, Vec2>> one_point{{p.body, p.local}};
    const auto known = [&](int body, const Vec2& local) {
      return std::any_of(one_point.begin(), one_point.end(),
                         [&](const auto& q) { return q.first == body && same(q.second, local); });
    };
    for (std::size_t k = 0; k < one_point.size(); ++k) {
      const auto [body, local] = one_point[k];
      for (const Joint& j : model_.joints) {
        if (j.parent == body && same(j.parent_point, local) && !known(j.child, j.child_point))
          one_point.emplace_back(j.child, j.child_point);
        if (j.child == body && same(j.child_point, local) && !known(j.parent, j.parent_point))
          one_point.emplace_back(j.parent, j.parent_point);
      }
    }
    // The foot is its own contact (pinned in stance, then a free point); a vertex on it would
    // sit at zero height through the whole stance.
    if (known(model_.foot.point.body, model_.foot.point.local)) return -1;
    // One contact a point: a second (the tibia's knee vertex after the femur's) would be a
    // contact row dependent on the first.
    for (std::size_t c = 0; c < model_.contacts.size(); ++c)
      if (known(model_.contacts[c].body, model_.contacts[c].local)) return static_cast<int>(c);
    model_.contacts.push_back(p);
    return static_cast<int>(model_.contacts.size()) - 1;
  }

  void read_solver(ObjectReader& root) {
    const json* j = root.optional("solver");
    if (!j) return;
    ObjectReader r(*j, root, "solver");
    SolverSettings& s = model_.solver;
    const std::string method = r.string("method", "dopri5");
    if (method == "adams") s.method = IntegrationMethod::adams;
    else if (method == "bdf") s.method = IntegrationMethod::bdf;
    else if (method == "dopri5") s.method = IntegrationMethod::dopri5;
    else r.fail("method", "unknown integration method '" + method + "' (known: dopri5, adams, bdf)");
    const std::string coordinates = r.string("coordinates", "joint");
    if (coordinates == "joint") s.coordinates = Coordinates::joint;
    else if (coordinates == "maximal") s.coordinates = Coordinates::maximal;
    else r.fail("coordinates", "unknown coordinates '" + coordinates + "' (known: joint, maximal)");
    s.rtol = r.positive("rtol", s.rtol);
    s.atol_position = r.positive("atol_position", s.atol_position);
    s.atol_velocity = r.positive("atol_velocity", s.atol_velocity);
    s.t_max = r.positive("t_max", s.t_max);
    s.max_step = r.non_negative("max_step", s.max_step);
    for (auto [key, value] : {std::pair<const char*, long*>{"max_steps", &s.max_steps}, {"max_total_steps", &s.max_total_steps}}) {
      const double n = r.positive(key, static_cast<double>(*value));
      if (n != std::floor(n) || n > 1e12)  // the cast to long must be exact
        r.fail(key, "must be a whole number of steps up to 1e12, got " + json(n).dump());
      *value = static_cast<long>(n);
    }
    s.projection_tol = r.positive("projection_tol", s.projection_tol);
    s.nonlinear_convergence_coefficient =
        r.positive("nonlinear_convergence_coefficient", s.nonlinear_convergence_coefficient);
    r.finish();
  }

  void read_outputs(ObjectReader& root) {
    model_.outputs.body = model_.has_epj() ? model_.epj.body : 0;
    model_.outputs.leg = model_.has_epj() ? model_.epj.module : 0;
    const json* j = root.optional("outputs");
    if (!j) return;
    ObjectReader r(*j, root, "outputs");
    if (r.has("body")) model_.outputs.body = body_ref(r, "body");
    if (r.has("leg")) model_.outputs.leg = body_ref(r, "leg");
    model_.outputs.trajectory_step = r.positive("trajectory_step", model_.outputs.trajectory_step);
    if (model_.solver.t_max / model_.outputs.trajectory_step > 1e7)
      r.fail("trajectory_step", "would write more than 1e7 rows over t_max = " + json(model_.solver.t_max).dump() + " s");
    r.finish();
  }

  // The joints must connect every body into one tree: the initial pose is built along it,
  // and a body joined to nothing would fall through the ground unseen.
  void check_tree() {
    const std::size_t n = model_.bodies.size();
    std::vector<int> parent_of(n, -1);
    for (std::size_t i = 0; i < model_.joints.size(); ++i) {
      const Joint& j = model_.joints[i];
      if (parent_of[j.child] >= 0)
        throw InputError(file_, i == static_cast<std::size_t>(model_.epj_joint) ? "/epj/module" : index_pointer("/joints", i) + "/child",
                         "body '" + model_.bodies[j.child].name + "' is already the child of another joint (joints must form a tree)");
      parent_of[j.child] = static_cast<int>(i);
    }
    int roots = 0;
    for (std::size_t b = 0; b < n; ++b) roots += parent_of[b] < 0;
    if (roots != 1) throw InputError(file_, "/joints", "joints must connect all bodies into one tree with one root, found " + std::to_string(roots) + " roots");
    for (std::size_t b = 0; b < n; ++b) {  // no cycles: walking up from any body reaches the root
      int cur = static_cast<int>(b);
      for (std::size_t steps = 0; parent_of[cur] >= 0; ++steps) {
        if (steps > n) throw InputError(file_, "/joints", "joints form a cycle");
        cur = model_.joints[parent_of[cur]].parent;
      }
    }
  }

  const json& doc_;
  const std::string& file_;
  Model model_;
};

}  // namespace

double Model::total_mass() const {
  double m = 0;
  for (const auto& b : bodies) m += b.mass;
  return m;
}

int Model::body_index(const std::string& name) const {
  for (std::size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].name == name) return static_cast<int>(i);
  return -1;
}

int Model::joint_index(const std::string& name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

bool obeys(NumberRule rule, double value) {
  switch (rule) {
    case NumberRule::finite: return std::isfinite(value);
    case NumberRule::positive: return std::isfinite(value) && value > 0;
    case NumberRule::non_negative: return std::isfinite(value) && value >= 0;
  }
  return false;
}

void place_epj(Model& m) {
  const Epj& e = m.epj;
  Joint& j = m.joints[m.epj_joint];
  j.parent_point = e.joint_point() - m.bodies[e.body].com;
  j.child_point = e.module_joint_point() - m.bodies[e.module].com;
  m.epj_spring = {"epj_spring", e.module, e.body, epj_point_c(m), epj_point_d(m), e.stiffness, e.natural_length, e.damping};
}

Model load_model(const json& document, const std::string& file) {
  try {
    return ModelBuilder(document, file).build();
  } catch (const InputError& e) {
    throw InputError(e.file(), name_pointer(document, e.pointer()), e.detail());  // /bodies/body/outline, not /bodies/0/outline
  } catch (const json::exception& e) {  // a type error we did not anticipate is still the user's
    throw InputError(file, "", std::string("malformed model: ") + e.what());
  }
}

Model load_model_file(const std::string& path, const std::vector<Override>& overrides) {
  json doc = read_json_file(path);
  for (const auto& o : overrides) apply_override(doc, o, path);
  return load_model(doc, path);
}

namespace {

bool loads(const json& document, const std::string& file) {
  try {
    (void)load_model(document, file);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

json with_overrides(json document, const std::vector<Override>& overrides, std::size_t skip, const std::string& file) {
  for (std::size_t i = 0; i < overrides.size(); ++i)
    if (i != skip) apply_override(document, overrides[i], file);
  return document;
}

// The crouch (or any joint angle the model sets) is what a changed geometry usually needs:
// the smallest change of one "angle" of /joints, in steps of kAngleStep up to kAngleReach
// either way, that makes the pose assemble; "" if none does.
std::string angle_that_assembles(const json& document, const std::string& file) {
  constexpr double kAngleStep = 0.001, kAngleReach = 0.3;  // rad
  const json* joints = document.contains("joints") ? &document["joints"] : nullptr;
  if (!joints || !joints->is_array()) return "";
  for (int k = 1; k * kAngleStep <= kAngleReach + 1e-12; ++k)
    for (std::size_t j = 0; j < joints->size(); ++j) {
      const json& angle = (*joints)[j].is_object() && (*joints)[j].contains("angle") ? (*joints)[j]["angle"] : json();
      if (!angle.is_number()) continue;
      for (const double sign : {-1.0, 1.0}) {
        json trial = document;
        const double value = angle.get<double>() + sign * k * kAngleStep;
        trial["joints"][j]["angle"] = value;
        if (loads(trial, file)) {
          // By name where the joint has one (a pointer accepts either).
          const json& name = (*joints)[j].contains("name") ? (*joints)[j]["name"] : json();
          const std::string joint = name.is_string() ? (json::json_pointer() / name.get<std::string>()).to_string().substr(1) : std::to_string(j);
          char text[160];
          std::snprintf(text, sizeof text, " = %.6g assembles (it is %.6g)", value, angle.get<double>());
          return "/joints/" + joint + "/angle" + text;
        }
      }
    }
  return "";
}

}  // namespace

Model load_model_explained(const json& base, const std::vector<Override>& overrides, const std::vector<std::string>& labels,
                           const std::string& file) {
  const json document = with_overrides(base, overrides, overrides.size(), file);
  try {
    return load_model(document, file);
  } catch (const InputError& e) {
    std::string why;
    if (!overrides.empty() && loads(base, file)) {
      std::string culprit;
      for (std::size_t i = 0; i < overrides.size() && culprit.empty(); ++i)
        if (loads(with_overrides(base, overrides, i, file), file)) culprit = i < labels.size() ? labels[i] : overrides[i].pointer;
      why = culprit.empty() ? " (caused by the overrides together; the model alone loads)" : " (caused by " + culprit + ")";
    }
    if (e.detail().rfind("initial pose", 0) == 0)
      if (const std::string hint = angle_that_assembles(document, file); !hint.empty()) why += "; " + hint;
    if (why.empty()) throw;
    throw InputError(e.file(), e.pointer(), e.detail() + why);
  }
}

}  // namespace jumpsim
