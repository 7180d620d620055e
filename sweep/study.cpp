#include "study.hpp"

#include "core/load.hpp"

#include <cmath>
#include <filesystem>
#include <set>

namespace jumpsim::sweep {

using nlohmann::json;

std::string fnv1a64_hex(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  static const char* digits = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) out[static_cast<std::size_t>(i)] = digits[h & 15];
  return out;
}

namespace {

std::string join(const std::string& pointer, const std::string& key) { return (json::json_pointer(pointer) / key).to_string(); }
std::string join(const std::string& pointer, std::size_t i) { return (json::json_pointer(pointer) / i).to_string(); }

// "number" for every JSON number (integer or not), else nlohmann's type name.
std::string category(const json& j) { return j.is_number() ? "number" : j.type_name(); }

// One object of the study file: keys are read by name, and any key left unread is an error.
class Reader {
 public:
  Reader(const json& j, std::string pointer, const std::string& file) : j_(j), pointer_(std::move(pointer)), file_(file) {
    if (!j.is_object()) fail("", "expected an object, got " + std::string(j.type_name()));
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(file_, key.empty() ? pointer_ : at(key), what);
  }
  std::string at(const std::string& key) const { return join(pointer_, key); }
  bool has(const std::string& key) const { return j_.contains(key); }
  const json* optional(const std::string& key) {
    used_.insert(key);
    return j_.contains(key) ? &j_.at(key) : nullptr;
  }
  const json& required(const std::string& key) {
    const json* v = optional(key);
    if (!v) fail(key, "missing required value");
    return *v;
  }
  std::string string(const std::string& key, bool required_key = true) {
    const json* v = required_key ? &required(key) : optional(key);
    if (!v) return "";
    if (!v->is_string()) fail(key, "expected a string, got " + std::string(v->type_name()));
    if (v->get<std::string>().empty()) fail(key, "must not be empty");
    return v->get<std::string>();
  }
  const json& array(const std::string& key) {
    const json& v = required(key);
    if (!v.is_array()) fail(key, "expected an array, got " + std::string(v.type_name()));
    if (v.empty()) fail(key, "must not be empty");
    return v;
  }
  void finish() const {
    for (const auto& [key, value] : j_.items())
      if (!used_.count(key)) fail(key, "unknown key");
  }

 private:
  const json& j_;
  std::string pointer_;
  const std::string& file_;
  std::set<std::string> used_;
};

double finite_number(const json& v, const std::string& file, const std::string& pointer) {
  if (!v.is_number()) throw InputError(file, pointer, "expected a number, got " + std::string(v.type_name()));
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(file, pointer, "must be finite");
  return d;
}

std::uint64_t whole_number(const json& v, const std::string& file, const std::string& pointer, std::uint64_t min,
                           std::uint64_t max) {
  const std::string range = "a whole number from " + std::to_string(min) + " to " + std::to_string(max);
  if (v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0)) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u < min || u > max) throw InputError(file, pointer, "must be " + range + ", got " + v.dump());
    return u;
  }
  if (v.is_number()) {
    const double d = v.get<double>();
    if (d == std::floor(d) && d >= static_cast<double>(min) && d <= static_cast<double>(max) && d < 0x1p53)
      return static_cast<std::uint64_t>(d);
  }
  throw InputError(file, pointer, "must be " + range + ", got " + v.dump());
}

// Column names are written into the CSV header as they are.
void check_column_name(Reader& r, const std::string& key, const std::string& name) {
  for (const char c : name)
    if (c == ',' || c == '"' || static_cast<unsigned char>(c) < 0x20)
      r.fail(key, "'" + name + "' cannot be a CSV column name (no commas, quotes or control characters)");
}

class StudyBuilder {
 public:
  explicit StudyBuilder(const std::string& path) : file_(path) { s_.file = path; }

  Study build() {
    const json doc = read_json_file(file_);
    Reader root(doc, "", file_);
    root.string("description", false);
    read_model(root);
    read_set(root);
    check_base_model();
    read_sweep(root);
    read_output(root);
    root.finish();
    s_.points = PointSet(s_.mode, s_.axes, s_.samples, s_.seed);
    resolve();
    return std::move(s_);
  }

 private:
  void read_model(Reader& root) {
    s_.model_file = root.string("model");
    const std::filesystem::path model(s_.model_file);
    s_.model_path = model.is_absolute() ? model.string() : (std::filesystem::path(file_).parent_path() / model).string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(s_.model_path, ec))
      root.fail("model", "cannot open the model file " + s_.model_path + " (a path relative to the study's folder)");
    s_.model_document = read_json_file(s_.model_path);  // a broken model names its own file
    if (!s_.model_document.is_object()) root.fail("model", "the model file does not hold a JSON object");
  }

  // The model value a pointer names, or an error at `where` in the study.
  json& model_value(const std::string& pointer_text, const std::string& where, json::json_pointer& parsed) {
    try {
      parsed = json::json_pointer(pointer_text);
    } catch (const json::exception&) {
      throw InputError(file_, where, "'" + pointer_text + "' is not a JSON pointer (like /epj/stiffness)");
    }
    bool found = false;
    try {
      found = !pointer_text.empty() && s_.model_document.contains(parsed);
    } catch (const json::exception&) {
    }
    if (!found) throw InputError(file_, where, "the model (" + s_.model_file + ") has no value at " + pointer_text);
    return s_.model_document[parsed];
  }

  void read_set(Reader& root) {
    const json* set = root.optional("set");
    if (!set) return;
    Reader r(*set, "/set", file_);
    for (const auto& [pointer, value] : set->items()) {
      r.optional(pointer);
      json::json_pointer p;
      json& target = model_value(pointer, r.at(pointer), p);
      if (category(target) != category(value))
        r.fail(pointer, "expected a " + category(target) + " like the model's value, got " + std::string(value.type_name()));
      target = value;
      set_pointers_.push_back(pointer);
    }
  }

  // The model with "set" applied must load; an error caused by a "set" value points at it.
  void check_base_model() {
    try {
      (void)load_model(s_.model_document, s_.model_path);
    } catch (const InputError& e) {
      for (const std::string& p : set_pointers_)
        if (e.pointer() == p || e.pointer().rfind(p + "/", 0) == 0)
          throw InputError(file_, join("/set", p), "the model does not accept this value: " + e.detail());
      if (set_pointers_.empty()) throw;
      throw InputError(e.file(), e.pointer(), e.detail() + " (with the \"set\" of " + file_ + ")");
    }
  }

  void read_sweep(Reader& root) {
    Reader r(root.required("sweep"), "/sweep", file_);
    const std::string mode = r.string("mode");
    if (mode == "grid") s_.mode = Mode::grid;
    else if (mode == "zip") s_.mode = Mode::zip;
    else if (mode == "random") s_.mode = Mode::random;
    else if (mode == "lhs") s_.mode = Mode::lhs;
    else r.fail("mode", "unknown mode '" + mode + "' (known: grid, zip, random, lhs)");

    const json& axes = r.array("axes");
    for (std::size_t i = 0; i < axes.size(); ++i) read_axis(axes[i], join("/sweep/axes", i));

    if (is_sampled(s_.mode)) {
      s_.samples = whole_number(r.required("samples"), file_, r.at("samples"), 1, kMaxPoints);
      if (const json* seed = r.optional("seed"))
        s_.seed = whole_number(*seed, file_, r.at("seed"), 0, ~std::uint64_t{0});
    } else {
      for (const char* key : {"samples", "seed"})
        if (r.has(key)) r.fail(key, std::string("only the random and lhs modes take \"") + key + "\"");
    }
    if (s_.mode == Mode::zip)
      for (std::size_t i = 1; i < s_.axes.size(); ++i)
        if (s_.axes[i].size() != s_.axes[0].size())
          throw InputError(file_, join("/sweep/axes", i),
                           "zip needs axes of one length: '" + s_.axes[i].name + "' has " + std::to_string(s_.axes[i].size()) +
                               " values, '" + s_.axes[0].name + "' has " + std::to_string(s_.axes[0].size()));
    if (points_of(s_.mode, s_.axes, s_.samples) == 0)
      r.fail("axes", "the grid has more than 2^50 points");

    const json& outputs = r.array("outputs");
    std::set<std::string> columns{"index", "status", "message"};
    for (const Axis& a : s_.axes) columns.insert(a.name);
    for (std::size_t i = 0; i < outputs.size(); ++i) {
      const std::string where = join(r.at("outputs"), i);
      if (!outputs[i].is_string()) throw InputError(file_, where, "expected an output name, got " + std::string(outputs[i].type_name()));
      const std::string name = outputs[i].get<std::string>();
      const OutputField* f = find_output(name);
      if (!f) throw InputError(file_, where, "unknown output '" + name + "' (known: " + known_output_names() + ")");
      if (!columns.insert(name).second) throw InputError(file_, where, "'" + name + "' is already a column");
      s_.outputs.push_back(f);
    }
    r.finish();
  }

  void read_axis(const json& j, const std::string& pointer) {
    Reader r(j, pointer, file_);
    Axis a;
    a.name = r.string("name");
    check_column_name(r, "name", a.name);
    if (a.name == "index" || a.name == "status" || a.name == "message" || find_output(a.name))
      r.fail("name", "'" + a.name + "' is reserved for another column");
    for (const Axis& other : s_.axes)
      if (other.name == a.name) r.fail("name", "two axes are named '" + a.name + "'");
    a.param = r.string("param");
    json::json_pointer parsed;
    const json& target = model_value(a.param, r.at("param"), parsed);
    if (target.is_boolean()) a.boolean = true;
    else if (!target.is_number())
      r.fail("param", a.param + " is a " + std::string(target.type_name()) + " in the model; only numbers and booleans can be swept");
    for (const Axis& other : s_.axes)
      if (other.param == a.param) r.fail("param", a.param + " is already swept by axis '" + other.name + "'");
    for (const std::string& p : set_pointers_)
      if (p == a.param) r.fail("param", a.param + " is also fixed by \"set\"");

    static const std::pair<const char*, Axis::Kind> kinds[] = {
        {"values", Axis::Kind::values}, {"linspace", Axis::Kind::linspace}, {"logspace", Axis::Kind::logspace},
        {"range", Axis::Kind::range},   {"uniform", Axis::Kind::uniform},   {"normal", Axis::Kind::normal}};
    const char* key = nullptr;
    for (const auto& [k, kind] : kinds)
      if (r.has(k)) {
        if (key) r.fail(k, std::string("an axis takes one of values, linspace, logspace, range, uniform, normal; this one has \"") +
                               key + "\" too");
        key = k;
        a.kind = kind;
      }
    const bool sampled_kind = a.kind == Axis::Kind::uniform || a.kind == Axis::Kind::normal;
    if (!key)
      r.fail("", is_sampled(s_.mode) ? "give the axis a distribution: \"uniform\": [lo, hi] or \"normal\": {\"mean\", \"sd\"}"
                                     : "give the axis \"values\", \"linspace\", \"logspace\" or \"range\"");
    if (sampled_kind != is_sampled(s_.mode))
      r.fail(key, is_sampled(s_.mode)
                      ? std::string("the ") + mode_name(s_.mode) + " mode draws every axis from a distribution: use \"uniform\" or \"normal\""
                      : std::string("\"") + key + "\" is for the random and lhs modes; " + mode_name(s_.mode) +
                            " takes values, linspace, logspace or range");
    if (a.boolean && a.kind != Axis::Kind::values)
      r.fail(key, a.param + " is a boolean: sweep it with \"values\": [true, false]");

    const json& spec = *r.optional(key);
    const std::string at = r.at(key);
    switch (a.kind) {
      case Axis::Kind::values:
        if (!spec.is_array() || spec.empty()) throw InputError(file_, at, "expected a non-empty array of values");
        for (std::size_t i = 0; i < spec.size(); ++i) {
          if (a.boolean) {
            if (!spec[i].is_boolean())
              throw InputError(file_, join(at, i), "expected a boolean like the model's value, got " + std::string(spec[i].type_name()));
            a.values.push_back(spec[i].get<bool>() ? 1.0 : 0.0);
          } else {
            a.values.push_back(finite_number(spec[i], file_, join(at, i)));
          }
        }
        break;
      case Axis::Kind::linspace:
      case Axis::Kind::logspace: {
        if (!spec.is_array() || spec.size() != 3) throw InputError(file_, at, "expected [first, last, n]");
        a.a = finite_number(spec[0], file_, join(at, 0));
        a.b = finite_number(spec[1], file_, join(at, 1));
        a.n = whole_number(spec[2], file_, join(at, 2), 1, kMaxPoints);
        if (a.kind == Axis::Kind::logspace && !(a.a > 0 && a.b > 0))
          throw InputError(file_, at, "logspace needs first and last > 0 (it spaces values geometrically)");
        break;
      }
      case Axis::Kind::range: {
        if (!spec.is_array() || spec.size() != 3) throw InputError(file_, at, "expected [first, last, step]");
        a.a = finite_number(spec[0], file_, join(at, 0));
        a.b = finite_number(spec[1], file_, join(at, 1));
        a.step = finite_number(spec[2], file_, join(at, 2));
        if (a.step == 0) throw InputError(file_, join(at, 2), "the step must not be zero");
        a.n = range_count(a.a, a.b, a.step);
        if (a.n == 0) throw InputError(file_, join(at, 2), "the step goes away from the last value");
        break;
      }
      case Axis::Kind::uniform: {
        if (!spec.is_array() || spec.size() != 2) throw InputError(file_, at, "expected [lo, hi]");
        a.a = finite_number(spec[0], file_, join(at, 0));
        a.b = finite_number(spec[1], file_, join(at, 1));
        if (!(a.a <= a.b)) throw InputError(file_, at, "expected lo <= hi");
        break;
      }
      case Axis::Kind::normal: {
        Reader d(spec, at, file_);
        const json* mean = d.optional("mean");  // default: the model's own value (scatter around the design)
        a.a = mean ? finite_number(*mean, file_, d.at("mean")) : target.get<double>();
        a.b = finite_number(d.required("sd"), file_, d.at("sd"));
        if (a.b < 0) d.fail("sd", "must not be negative");
        d.finish();
        break;
      }
    }
    r.finish();
    s_.axes.push_back(std::move(a));
    s_.axis_pointers.push_back(parsed);
  }

  void read_output(Reader& root) {
    s_.csv = "results/" + std::filesystem::path(file_).stem().string() + ".csv";
    const json* out = root.optional("output");
    if (!out) return;
    Reader r(*out, "/output", file_);
    if (r.has("csv")) s_.csv = r.string("csv");
    r.finish();
  }

  // Everything the rows depend on, in one canonical JSON value (object keys sorted).
  void resolve() {
    json axes = json::array();
    for (const Axis& a : s_.axes) {
      json spec;
      switch (a.kind) {
        case Axis::Kind::values:
          spec = json::array();
          for (double v : a.values) spec.push_back(a.boolean ? json(v != 0) : json(v));
          break;
        case Axis::Kind::linspace:
        case Axis::Kind::logspace: spec = {a.a, a.b, a.n}; break;
        case Axis::Kind::range: spec = {a.a, a.b, a.step}; break;
        case Axis::Kind::uniform: spec = {a.a, a.b}; break;
        case Axis::Kind::normal: spec = {{"mean", a.a}, {"sd", a.b}}; break;
      }
      axes.push_back({{"name", a.name}, {"param", a.param}, {kind_name(a.kind), spec}});
    }
    json outputs = json::array();
    for (const OutputField* f : s_.outputs) outputs.push_back(f->name);
    s_.resolved = {{"format", "jumpsim-sweep-csv-1"}, {"model", s_.model_document}, {"mode", mode_name(s_.mode)},
                   {"axes", axes},                   {"outputs", outputs},           {"points", s_.points.size()}};
    if (is_sampled(s_.mode)) {
      s_.resolved["samples"] = s_.samples;
      s_.resolved["seed"] = s_.seed;
    }
    s_.hash = fnv1a64_hex(s_.resolved.dump());
  }

  const std::string& file_;
  Study s_;
  std::vector<std::string> set_pointers_;
};

}  // namespace

Study load_study(const std::string& path) {
  try {
    return StudyBuilder(path).build();
  } catch (const InputError&) {
    throw;
  } catch (const json::exception& e) {  // a shape we did not anticipate is still the user's
    throw InputError(path, "", std::string("malformed study: ") + e.what());
  }
}

}  // namespace jumpsim::sweep
