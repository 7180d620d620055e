#include "study.hpp"

#include "core/load.hpp"
#include "study_reader.hpp"

#include <algorithm>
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

using Reader = StudyReader;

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
    read_model_and_set(root);
    read_sweep(root);
    read_output(root);
    root.finish();
    s_.points = PointSet(s_.mode, s_.axes, s_.samples, s_.seed);
    resolve();
    return std::move(s_);
  }

 private:
  void read_model_and_set(Reader& root) {
    model_ = read_study_model(root);
    s_.model_file = model_.model_file;
    s_.model_path = model_.model_path;
    s_.model_document = model_.model_document;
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
    a.param = resolve_names(s_.model_document, r.string("param"));  // by name or index
    const json& target = model_value(model_, s_.model_document, a.param, file_, r.at("param"));
    const json::json_pointer parsed(a.param);
    if (target.is_boolean()) a.boolean = true;
    else if (!target.is_number())
      r.fail("param", name_pointer(s_.model_document, a.param) + " is a " + std::string(target.type_name()) + " in the model; only numbers and booleans can be swept");
    for (const Axis& other : s_.axes)
      if (other.param == a.param) r.fail("param", name_pointer(s_.model_document, a.param) + " is already swept by axis '" + other.name + "'");
    for (const std::string& p : model_.set_pointers)
      if (p == a.param) r.fail("param", name_pointer(s_.model_document, a.param) + " is also fixed by \"set\"");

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
      // By name: a study that names the body and one that gives its index are the same study.
      axes.push_back({{"name", a.name}, {"param", name_pointer(s_.model_document, a.param)}, {kind_name(a.kind), spec}});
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
  StudyModel model_;
};

}  // namespace

PointSet resolved_points(const json& resolved, const std::string& file, const std::string& where) {
  try {
    const std::string mode_text = resolved.at("mode").get<std::string>();
    Mode mode = Mode::grid;
    bool known = false;
    for (Mode m : {Mode::grid, Mode::zip, Mode::random, Mode::lhs})
      if (mode_text == mode_name(m)) mode = m, known = true;
    if (!known) throw InputError(file, where + "/mode", "unknown mode '" + mode_text + "'");
    std::vector<Axis> axes;
    for (const json& j : resolved.at("axes")) {
      Axis a;
      a.name = j.at("name").get<std::string>();
      a.param = j.at("param").get<std::string>();
      bool found = false;
      for (Axis::Kind k : {Axis::Kind::values, Axis::Kind::linspace, Axis::Kind::logspace, Axis::Kind::range, Axis::Kind::uniform,
                           Axis::Kind::normal}) {
        if (!j.contains(kind_name(k))) continue;
        const json& spec = j.at(kind_name(k));
        a.kind = k;
        found = true;
        switch (k) {
          case Axis::Kind::values:
            for (const json& v : spec) {
              a.boolean = v.is_boolean();
              a.values.push_back(v.is_boolean() ? (v.get<bool>() ? 1.0 : 0.0) : v.get<double>());
            }
            break;
          case Axis::Kind::linspace:
          case Axis::Kind::logspace: a.a = spec.at(0), a.b = spec.at(1), a.n = spec.at(2).get<std::uint64_t>(); break;
          case Axis::Kind::range:
            a.a = spec.at(0), a.b = spec.at(1), a.step = spec.at(2);
            a.n = range_count(a.a, a.b, a.step);
            break;
          case Axis::Kind::uniform: a.a = spec.at(0), a.b = spec.at(1); break;
          case Axis::Kind::normal: a.a = spec.at("mean"), a.b = spec.at("sd"); break;
        }
      }
      if (!found) throw InputError(file, where + "/axes", "an axis without values");
      axes.push_back(std::move(a));
    }
    const std::uint64_t samples = is_sampled(mode) ? resolved.at("samples").get<std::uint64_t>() : 0;
    const std::uint64_t seed = is_sampled(mode) ? resolved.at("seed").get<std::uint64_t>() : 0;
    return PointSet(mode, std::move(axes), samples, seed);
  } catch (const json::exception& e) {
    throw InputError(file, where, std::string("not a jumpsim sweep study: ") + e.what());
  }
}

Study load_study(const std::string& path) {
  try {
    return StudyBuilder(path).build();
  } catch (const InputError&) {
    throw;
  } catch (const json::exception& e) {  // a shape we did not anticipate is still the user's
    throw InputError(path, "", std::string("malformed study: ") + e.what());
  }
}

AxisExtremes axis_extremes(const Study& study, std::size_t a) {
  const Axis& axis = study.axes[a];
  AxisExtremes e{HUGE_VAL, -HUGE_VAL};
  auto take = [&](double v) {
    e.lo = std::min(e.lo, v);
    e.hi = std::max(e.hi, v);
  };
  if (!is_sampled(study.mode)) {
    for (std::uint64_t k = 0; k < axis.size(); ++k) take(axis.value(k));
    return e;
  }
  std::vector<double> values(study.axes.size());
  for (std::uint64_t i = 0; i < study.points.size(); ++i) {
    study.points.values(i, values.data());
    take(values[a]);
  }
  return e;
}

void check_axis_extremes(const Study& study) {
  for (std::size_t a = 0; a < study.axes.size(); ++a) {
    const Axis& axis = study.axes[a];
    const AxisExtremes e = axis_extremes(study, a);
    for (const double v : {e.lo, e.hi}) {
      const json value = axis.boolean ? json(v != 0) : json(v);
      const std::string label = "axis '" + axis.name + "' = " + value.dump();
      try {
        (void)load_model_explained(study.model_document, {Override{axis.param, value}}, {label}, study.model_file);
      } catch (const InputError& error) {
        throw InputError(study.file, "/sweep/axes/" + std::to_string(a), "at " + axis.name + " = " + value.dump() + ": " + error.what());
      }
    }
  }
}

}  // namespace jumpsim::sweep
