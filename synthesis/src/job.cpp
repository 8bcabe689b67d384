#include "gyrosyn/synthesis/job.h"

#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <toml++/toml.h>

#include "gyrosyn/solvers/solver_registry.h"

namespace gyrosyn::synthesis {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kMaxGridPoints = 2001;

// Accepted names of the string-valued keys (the enums' own parsers live with their modules; the
// job keeps its own tables so the message can name the file, line and key).
const std::vector<std::string> kMethods = {"modal", "balanced", "coprime"};
const std::vector<std::string> kLyapunov = {"affine", "constant", "paper"};
const std::vector<std::string> kGammaModes = {"physical", "paper"};
const std::vector<std::string> kControllers = {"gs", "lq", "both"};
const std::vector<std::string> kAlgorithms = {"bobyqa", "cobyla", "sbplx", "neldermead"};
const std::vector<std::string> kObjectives = {"response", "gamma"};
constexpr int kMaxResponsePoints = 100001;

std::vector<std::string> SolverNames() { return solvers::SdpSolverNames(); }

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("'" + names[i] + "'");
  }
  return out;
}

[[noreturn]] void Fail(const std::string& where, const std::string& rule) {
  throw std::invalid_argument(where + ": " + rule);
}

// --- value rules, shared by job keys and command-line flags -------------------------------------

void CheckOneOf(const std::string& value, const std::vector<std::string>& names,
                const std::string& where) {
  for (const auto& n : names) {
    if (n == value) return;
  }
  Fail(where, "must be one of " + Join(names) + ", got '" + value + "'");
}

void CheckGrid(long long v, const std::string& where) {
  if (v < 2 || v > kMaxGridPoints) {
    Fail(where, "must be an integer ≥ 2 (and ≤ " + std::to_string(kMaxGridPoints) + "), got " +
                    std::to_string(v));
  }
}

void CheckPositiveInt(long long v, const std::string& where) {
  if (v < 1 || v > std::numeric_limits<int>::max()) {
    Fail(where, "must be an integer ≥ 1, got " + std::to_string(v));
  }
}

std::string Num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

void CheckPositive(double v, const std::string& where) {
  if (!std::isfinite(v) || v <= 0.0) Fail(where, "must be a finite number > 0, got " + Num(v));
}

void CheckNonNegative(double v, const std::string& where) {
  if (!std::isfinite(v) || v < 0.0) Fail(where, "must be a finite number ≥ 0, got " + Num(v));
}

model::ReductionMethod MethodFromName(const std::string& s) {
  if (s == "balanced") return model::ReductionMethod::kBalanced;
  if (s == "coprime") return model::ReductionMethod::kCoprime;
  return model::ReductionMethod::kModal;
}
std::string MethodName(model::ReductionMethod m) {
  switch (m) {
    case model::ReductionMethod::kModal:
      return "modal";
    case model::ReductionMethod::kBalanced:
      return "balanced";
    case model::ReductionMethod::kCoprime:
      return "coprime";
  }
  return "modal";
}
std::string ResolveRotorPath(const std::string& rotor, const std::string& base_dir) {
  if (rotor.empty()) return rotor;
  fs::path path(rotor);
  if (path.is_relative() && !base_dir.empty()) path = fs::path(base_dir) / path;
  return path.lexically_normal().string();
}

// --- a job document: JSON values plus the source line of every key -----------------------------

struct Document {
  std::string source;
  json root = json::object();
  std::map<std::string, int> lines;  ///< dotted key → 1-based line (TOML only)

  std::string Where(const std::string& key) const {
    auto it = lines.find(key);
    std::string where = source;
    if (it != lines.end() && it->second > 0) where += ":" + std::to_string(it->second);
    return where + ": key '" + key + "'";
  }
};

json TomlToJson(const toml::node& node, const std::string& key, Document* doc) {
  doc->lines[key] = static_cast<int>(node.source().begin.line);
  if (const auto* t = node.as_table()) {
    json obj = json::object();
    for (auto&& [k, v] : *t) {
      const std::string child =
          key.empty() ? std::string(k.str()) : key + "." + std::string(k.str());
      obj[std::string(k.str())] = TomlToJson(v, child, doc);
      const int line = static_cast<int>(k.source().begin.line);
      if (line > 0) doc->lines[child] = line;
    }
    return obj;
  }
  if (const auto* a = node.as_array()) {
    json arr = json::array();
    for (size_t i = 0; i < a->size(); ++i) {
      arr.push_back(TomlToJson(*a->get(i), key + "[" + std::to_string(i) + "]", doc));
    }
    return arr;
  }
  if (const auto* v = node.as_integer()) return json(static_cast<long long>(v->get()));
  if (const auto* v = node.as_floating_point()) return json(v->get());
  if (const auto* v = node.as_boolean()) return json(v->get());
  if (const auto* v = node.as_string()) return json(v->get());
  // Dates and times have no meaning in a job; keep a marker so the type check names them.
  return json::object({{"__toml_datetime__", true}});
}

std::string TypeName(const json& v) {
  if (v.is_object()) return v.contains("__toml_datetime__") ? "a date/time" : "a table";
  if (v.is_array()) return "an array";
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number_integer() || v.is_number_unsigned()) return "an integer";
  if (v.is_number_float()) return "a floating-point number";
  return "null";
}

// Typed getters: `v` is the value at dotted key `key`.
std::string GetString(const json& v, const std::string& where) {
  if (!v.is_string()) Fail(where, "must be a string, got " + TypeName(v));
  return v.get<std::string>();
}
long long GetInteger(const json& v, const std::string& where, const std::string& rule) {
  if (!(v.is_number_integer() || v.is_number_unsigned())) {
    Fail(where, rule + ", got " + TypeName(v));
  }
  if (v.is_number_unsigned() &&
      v.get<unsigned long long>() >
          static_cast<unsigned long long>(std::numeric_limits<long long>::max())) {
    Fail(where, rule + ", got an out-of-range integer");
  }
  return v.get<long long>();
}
double GetNumber(const json& v, const std::string& where) {
  if (!v.is_number()) Fail(where, "must be a number, got " + TypeName(v));
  return v.get<double>();
}
bool GetBool(const json& v, const std::string& where) {
  if (!v.is_boolean()) Fail(where, "must be a boolean (true or false), got " + TypeName(v));
  return v.get<bool>();
}

// [tuning] bounds of one weight: an array [lower, upper] of two finite numbers, 0 < lower < upper.
WeightBounds GetBounds(const json& v, const std::string& where) {
  const std::string rule = "must be an array [lower, upper] of two numbers with 0 < lower < upper";
  if (!v.is_array() || v.size() != 2) {
    Fail(where,
         rule + ", got " +
             (v.is_array() ? "an array of " + std::to_string(v.size()) + " values" : TypeName(v)));
  }
  for (const auto& x : v) {
    if (!x.is_number()) Fail(where, rule + ", got an element that is " + TypeName(x));
  }
  WeightBounds b{v[0].get<double>(), v[1].get<double>()};
  if (!std::isfinite(b.lower) || !std::isfinite(b.upper) || b.lower <= 0.0 || b.upper <= 0.0) {
    Fail(where, rule + ": both bounds must be finite and > 0, got [" + Num(b.lower) + ", " +
                    Num(b.upper) + "]");
  }
  if (!(b.lower < b.upper)) {
    Fail(where, rule + ": lower must be < upper, got [" + Num(b.lower) + ", " + Num(b.upper) + "]");
  }
  return b;
}

void CheckResponsePoints(long long v, const std::string& where) {
  if (v < 2 || v > kMaxResponsePoints) {
    Fail(where, "must be an integer ≥ 2 (and ≤ " + std::to_string(kMaxResponsePoints) + "), got " +
                    std::to_string(v));
  }
}

using KeyHandler = std::function<void(const json& value, const std::string& where, JobSpec* job)>;

struct TableSpec {
  std::string name;
  std::vector<std::pair<std::string, KeyHandler>> keys;
};

std::vector<TableSpec> Tables() {
  return {
      {"reduction",
       {{"method",
         [](const json& v, const std::string& w, JobSpec* job) {
           const std::string s = GetString(v, w);
           CheckOneOf(s, kMethods, w);
           job->method = MethodFromName(s);
         }},
        {"modes_per_plane",
         [](const json& v, const std::string& w, JobSpec* job) {
           const long long r = GetInteger(v, w, "must be an integer ≥ 1");
           CheckPositiveInt(r, w);
           job->modes_per_plane = static_cast<int>(r);
         }}}},
      {"weights",
       {{"displacement_ref",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->weights.displacement_ref = GetNumber(v, w);
           CheckPositive(job->weights.displacement_ref, w);
         }},
        {"velocity_ref",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->weights.velocity_ref = GetNumber(v, w);
           CheckPositive(job->weights.velocity_ref, w);
         }},
        {"current_ref",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->weights.current_ref = GetNumber(v, w);
           CheckPositive(job->weights.current_ref, w);
         }},
        {"sensor_noise",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->weights.sensor_noise = GetNumber(v, w);
           CheckPositive(job->weights.sensor_noise, w);
         }}}},
      {"synthesis",
       {{"grid_points",
         [](const json& v, const std::string& w, JobSpec* job) {
           const long long n = GetInteger(v, w, "must be an integer ≥ 2");
           CheckGrid(n, w);
           job->grid_points = static_cast<int>(n);
         }},
        {"rate",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->rate = GetNumber(v, w);
           CheckNonNegative(job->rate, w);
         }},
        {"lyapunov",
         [](const json& v, const std::string& w, JobSpec* job) {
           const std::string s = GetString(v, w);
           CheckOneOf(s, kLyapunov, w);
           job->lyapunov = ParseLyapunovStructure(s);
         }},
        {"gamma_mode",
         [](const json& v, const std::string& w, JobSpec* job) {
           const std::string s = GetString(v, w);
           CheckOneOf(s, kGammaModes, w);
           job->gamma_mode = ParseGammaMode(s);
         }},
        {"solver",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->solver = GetString(v, w);
           CheckOneOf(job->solver, SolverNames(), w);
         }},
        {"certify",
         [](const json& v, const std::string& w, JobSpec* job) { job->certify = GetBool(v, w); }}}},
      {"simulation",
       {{"acceleration",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->acceleration = GetNumber(v, w);
           CheckPositive(job->acceleration, w);
         }},
        {"controller",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->controller = GetString(v, w);
           CheckOneOf(job->controller, kControllers, w);
         }},
        {"current_limit",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->current_limit = GetNumber(v, w);
           CheckNonNegative(job->current_limit, w);
         }}}},
      {"tuning",
       {{"algorithm",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->tuning_algorithm = GetString(v, w);
           CheckOneOf(job->tuning_algorithm, kAlgorithms, w);
         }},
        {"max_evals",
         [](const json& v, const std::string& w, JobSpec* job) {
           const long long n = GetInteger(v, w, "must be an integer ≥ 1");
           CheckPositiveInt(n, w);
           job->max_evals = static_cast<int>(n);
         }},
        {"objective",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->tuning_objective = GetString(v, w);
           CheckOneOf(job->tuning_objective, kObjectives, w);
         }},
        {"stability_margin",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->stability_margin = GetNumber(v, w);
           CheckNonNegative(job->stability_margin, w);
         }},
        {"current_limit",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->tuning_current_limit = GetNumber(v, w);
           CheckNonNegative(job->tuning_current_limit, w);
         }},
        {"response_points",
         [](const json& v, const std::string& w, JobSpec* job) {
           const long long n = GetInteger(v, w, "must be an integer ≥ 2");
           CheckResponsePoints(n, w);
           job->response_points = static_cast<int>(n);
         }},
        {"displacement_ref",
         [](const json& v, const std::string& w, JobSpec* job) {
           job->tuning_bounds.displacement_ref = GetBounds(v, w);
         }},
        {"velocity_ref", [](const json& v, const std::string& w,
                            JobSpec* job) { job->tuning_bounds.velocity_ref = GetBounds(v, w); }},
        {"current_ref", [](const json& v, const std::string& w,
                           JobSpec* job) { job->tuning_bounds.current_ref = GetBounds(v, w); }},
        {"sensor_noise", [](const json& v, const std::string& w,
                            JobSpec* job) { job->tuning_bounds.sensor_noise = GetBounds(v, w); }}}},
  };
}

// The [weights] start value of every bounded weight must lie inside its [tuning] bounds (checked
// once the whole document is read: the two tables may come in any order).
void CheckStartInsideBounds(const JobSpec& job) {
  for (const TunableWeight& item : TunableWeights(job)) {
    if (!item.bounds) continue;
    const std::string name = item.name;
    if (item.start < item.bounds->lower || item.start > item.bounds->upper) {
      Fail(job.Origin("tuning." + name), "the start value weights." + name + " = " +
                                             Num(item.start) + " must lie inside the bounds [" +
                                             Num(item.bounds->lower) + ", " +
                                             Num(item.bounds->upper) + "]");
    }
  }
}

JobSpec ParseDocument(const Document& doc, const std::string& base_dir) {
  JobSpec job;
  job.source = doc.source;
  if (!doc.root.is_object()) {
    Fail(doc.source, "a job must be a table/object of keys, got " + TypeName(doc.root));
  }
  const auto tables = Tables();
  for (const auto& [name, value] : doc.root.items()) {
    if (name == "rotor") {
      const std::string where = doc.Where("rotor");
      const std::string rotor = GetString(value, where);
      if (rotor.empty()) Fail(where, "must be a non-empty path (omit the key for the default)");
      job.rotor = ResolveRotorPath(rotor, base_dir);
      job.origins["rotor"] = where;
      continue;
    }
    const TableSpec* table = nullptr;
    for (const auto& t : tables) {
      if (t.name == name) table = &t;
    }
    if (table == nullptr) {
      std::vector<std::string> known = {"rotor"};
      for (const auto& t : tables) known.push_back("[" + t.name + "]");
      Fail(doc.Where(name), "unknown key (expected " + Join(known) + ")");
    }
    if (!value.is_object() || value.contains("__toml_datetime__")) {
      Fail(doc.Where(name), "must be a table, got " + TypeName(value));
    }
    for (const auto& [key, v] : value.items()) {
      const std::string dotted = name + "." + key;
      const KeyHandler* handler = nullptr;
      for (const auto& [k, h] : table->keys) {
        if (k == key) handler = &h;
      }
      if (handler == nullptr) {
        std::vector<std::string> known;
        for (const auto& [k, h] : table->keys) known.push_back(k);
        Fail(doc.Where(dotted), "unknown key in [" + name + "] (expected " + Join(known) + ")");
      }
      (*handler)(v, doc.Where(dotted), &job);
      job.origins[dotted] = doc.Where(dotted);
    }
  }
  CheckStartInsideBounds(job);
  return job;
}

std::string ReadFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw std::invalid_argument(path + ": cannot read job file: no such file");
  if (fs::is_directory(path, ec)) {
    throw std::invalid_argument(path + ": cannot read job file: is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot read job file: permission denied");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw std::invalid_argument(path + ": cannot read job file: read error");
  return s.str();
}

std::string ParentDir(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

}  // namespace

std::string JobSpec::Origin(const std::string& key) const {
  auto it = origins.find(key);
  if (it != origins.end()) return it->second;
  return source + ": key '" + key + "'";
}

SynthesisOptions JobSpec::ToSynthesisOptions() const {
  SynthesisOptions opts;
  opts.grid_points = grid_points;
  opts.rate = rate;
  opts.lyapunov = lyapunov;
  opts.gamma_mode = gamma_mode;
  opts.weights = weights;
  opts.solver = solver;
  return opts;
}

nlohmann::json JobSpec::ToJson() const {
  json j;
  if (!rotor.empty()) j["rotor"] = rotor;
  j["reduction"] = {{"method", MethodName(method)}, {"modes_per_plane", modes_per_plane}};
  j["weights"] = {{"displacement_ref", weights.displacement_ref},
                  {"velocity_ref", weights.velocity_ref},
                  {"current_ref", weights.current_ref},
                  {"sensor_noise", weights.sensor_noise}};
  j["synthesis"] = {
      {"grid_points", grid_points},         {"rate", rate},     {"lyapunov", ToString(lyapunov)},
      {"gamma_mode", ToString(gamma_mode)}, {"solver", solver}, {"certify", certify}};
  j["simulation"] = {
      {"acceleration", acceleration}, {"controller", controller}, {"current_limit", current_limit}};
  j["tuning"] = {{"algorithm", tuning_algorithm},         {"max_evals", max_evals},
                 {"objective", tuning_objective},         {"stability_margin", stability_margin},
                 {"current_limit", tuning_current_limit}, {"response_points", response_points}};
  const std::pair<const char*, const std::optional<WeightBounds>*> bounds[] = {
      {"displacement_ref", &tuning_bounds.displacement_ref},
      {"velocity_ref", &tuning_bounds.velocity_ref},
      {"current_ref", &tuning_bounds.current_ref},
      {"sensor_noise", &tuning_bounds.sensor_noise}};
  for (const auto& [name, b] : bounds) {
    if (*b) j["tuning"][name] = {(*b)->lower, (*b)->upper};
  }
  return j;
}

namespace {

// The shortest decimal form (≤ 17 digits) that reads back as exactly `x`.
std::string ShortestRoundTrip(double x) {
  for (int digits = 1; digits <= 17; ++digits) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    if (std::strtod(buf, nullptr) == x) return buf;
  }
  return Num(x);
}

// One TOML value of a job's JSON form (scalars, strings and arrays of numbers only).
std::string TomlValue(const json& v) {
  if (v.is_string()) return json(v.get<std::string>()).dump();  // JSON escapes are valid TOML
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer() || v.is_number_unsigned()) return std::to_string(v.get<long long>());
  if (v.is_number_float()) {
    std::string s = ShortestRoundTrip(v.get<double>());
    // TOML floats need a fraction or exponent; "1" would read back as an integer.
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
  }
  if (v.is_array()) {
    std::string out = "[";
    for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + TomlValue(v[i]);
    return out + "]";
  }
  assert(false && "job JSON holds only scalars, strings and arrays at table level");
  return "";
}

}  // namespace

std::string JobSpec::ToToml() const {
  const json j = ToJson();
  std::string out;
  for (const auto& [key, value] : j.items()) {
    if (!value.is_object()) out += key + " = " + TomlValue(value) + "\n";
  }
  for (const auto& [table, keys] : j.items()) {
    if (!keys.is_object()) continue;
    out += "\n[" + table + "]\n";
    for (const auto& [key, value] : keys.items()) out += key + " = " + TomlValue(value) + "\n";
  }
  return out;
}

JobSpec ParseJobToml(std::string_view text, const std::string& source,
                     const std::string& base_dir) {
  Document doc;
  doc.source = source;
  toml::table table;
  try {
    table = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw std::invalid_argument(source + ":" + std::to_string(where.line) +
                                ": not valid TOML: " + std::string(e.description()));
  }
  doc.root = TomlToJson(table, "", &doc);
  return ParseDocument(doc, base_dir);
}

JobSpec ParseJobJson(const nlohmann::json& job, const std::string& source,
                     const std::string& base_dir) {
  Document doc;
  doc.source = source;
  doc.root = job;
  return ParseDocument(doc, base_dir);
}

JobSpec LoadJobFile(const std::string& path) {
  const std::string text = ReadFile(path);
  const std::string base = ParentDir(path);
  const bool is_json = path.size() >= 5 && path.compare(path.size() - 5, 5, ".json") == 0;
  if (is_json) {
    json j;
    try {
      j = json::parse(text);
    } catch (const json::parse_error& e) {
      throw std::invalid_argument(path + ": not valid JSON: " + e.what());
    }
    return ParseJobJson(j, path, base);
  }
  return ParseJobToml(text, path, base);
}

JobSpec LoadJobFileOrDefault(const std::string& path) {
  if (path.empty()) return JobSpec{};
  return LoadJobFile(path);
}

void ApplyOverrides(const JobOverrides& o, JobSpec* job) {
  const std::string cl = "command line: ";
  auto set_origin = [job, &cl](const std::string& key, const std::string& flag) {
    job->origins[key] = cl + flag;
  };
  if (o.rotor) {
    if (o.rotor->empty()) Fail(cl + "--rotor", "must be a non-empty path");
    job->rotor = ResolveRotorPath(*o.rotor, "");
    set_origin("rotor", "--rotor");
  }
  if (o.method) {
    CheckOneOf(*o.method, kMethods, cl + "--method");
    job->method = MethodFromName(*o.method);
    set_origin("reduction.method", "--method");
  }
  if (o.modes_per_plane) {
    CheckPositiveInt(*o.modes_per_plane, cl + "--modes-per-plane");
    job->modes_per_plane = *o.modes_per_plane;
    set_origin("reduction.modes_per_plane", "--modes-per-plane");
  }
  if (o.grid_points) {
    CheckGrid(*o.grid_points, cl + "--grid");
    job->grid_points = *o.grid_points;
    set_origin("synthesis.grid_points", "--grid");
  }
  if (o.rate) {
    CheckNonNegative(*o.rate, cl + "--rate");
    job->rate = *o.rate;
    set_origin("synthesis.rate", "--rate");
  }
  if (o.lyapunov) {
    CheckOneOf(*o.lyapunov, kLyapunov, cl + "--lyapunov");
    job->lyapunov = ParseLyapunovStructure(*o.lyapunov);
    set_origin("synthesis.lyapunov", "--lyapunov");
  }
  if (o.gamma_mode) {
    CheckOneOf(*o.gamma_mode, kGammaModes, cl + "--gamma-mode");
    job->gamma_mode = ParseGammaMode(*o.gamma_mode);
    set_origin("synthesis.gamma_mode", "--gamma-mode");
  }
  if (o.solver) {
    CheckOneOf(*o.solver, SolverNames(), cl + "--solver");
    job->solver = *o.solver;
    set_origin("synthesis.solver", "--solver");
  }
  if (o.certify) {
    job->certify = *o.certify;
    set_origin("synthesis.certify", "--certify");
  }
  if (o.acceleration) {
    CheckPositive(*o.acceleration, cl + "--accel");
    job->acceleration = *o.acceleration;
    set_origin("simulation.acceleration", "--accel");
  }
  if (o.controller) {
    CheckOneOf(*o.controller, kControllers, cl + "--controller");
    job->controller = *o.controller;
    set_origin("simulation.controller", "--controller");
  }
  if (o.tuning_algorithm) {
    CheckOneOf(*o.tuning_algorithm, kAlgorithms, cl + "--algorithm");
    job->tuning_algorithm = *o.tuning_algorithm;
    set_origin("tuning.algorithm", "--algorithm");
  }
  if (o.max_evals) {
    CheckPositiveInt(*o.max_evals, cl + "--max-evals");
    job->max_evals = *o.max_evals;
    set_origin("tuning.max_evals", "--max-evals");
  }
  if (o.tuning_objective) {
    CheckOneOf(*o.tuning_objective, kObjectives, cl + "--objective");
    job->tuning_objective = *o.tuning_objective;
    set_origin("tuning.objective", "--objective");
  }
  if (o.stability_margin) {
    CheckNonNegative(*o.stability_margin, cl + "--stability-margin");
    job->stability_margin = *o.stability_margin;
    set_origin("tuning.stability_margin", "--stability-margin");
  }
  if (o.tuning_current_limit) {
    CheckNonNegative(*o.tuning_current_limit, cl + "--current-limit");
    job->tuning_current_limit = *o.tuning_current_limit;
    set_origin("tuning.current_limit", "--current-limit");
  }
  if (o.response_points) {
    CheckResponsePoints(*o.response_points, cl + "--response-points");
    job->response_points = *o.response_points;
    set_origin("tuning.response_points", "--response-points");
  }
}

void CheckModesPerPlane(int r, int max_modes, const std::string& where) {
  if (r < 1 || r > max_modes) {
    Fail(where, "must be an integer in [1, " + std::to_string(max_modes) +
                    "] (1 ≤ r ≤ 2n for this rotor), got " + std::to_string(r));
  }
}

std::vector<TunableWeight> TunableWeights(const JobSpec& job) {
  const TuningBounds& b = job.tuning_bounds;
  const Weights& w = job.weights;
  return {{"displacement_ref", b.displacement_ref, w.displacement_ref},
          {"velocity_ref", b.velocity_ref, w.velocity_ref},
          {"current_ref", b.current_ref, w.current_ref},
          {"sensor_noise", b.sensor_noise, w.sensor_noise}};
}

}  // namespace gyrosyn::synthesis
