#include "gyrosyn/jobs/job.h"

#include <cassert>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <toml++/toml.h>

#include "gyrosyn/formats/json_input.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "gyrosyn/synthesis/number_text.h"

namespace gyrosyn::synthesis {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kMaxResponsePoints = 100001;
/// A job file is a few hundred bytes; anything near this is not one.
constexpr std::size_t kMaxJobFileBytes = std::size_t{16} << 20;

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

std::string Num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string ResolveRotorPath(const std::string& rotor, const std::string& base_dir) {
  if (rotor.empty()) return rotor;
  fs::path path(rotor);
  if (path.is_relative() && !base_dir.empty()) path = fs::path(base_dir) / path;
  return path.lexically_normal().string();
}

// --- the names of the enum-valued keys (each enum's one table) ----------------------------------

std::vector<std::string> MethodNames() {
  std::vector<std::string> names;
  for (model::ReductionMethod m : model::AllReductionMethods()) names.push_back(ToString(m));
  return names;
}

// The solver registry (gyrosyn/solvers/solver_registry.h) is the one list of SDP backends.
std::vector<std::string> SolverNames() { return solvers::SdpSolverNames(); }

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

// --- typed readers: the only checks a reader makes are of type (values: the settings' Check) ----

std::string GetString(const json& v, const std::string& where) {
  if (!v.is_string()) Fail(where, "must be a string, got " + TypeName(v));
  return v.get<std::string>();
}
std::string GetName(const json& v, const std::string& where,
                    const std::vector<std::string>& names) {
  const std::string s = GetString(v, where);
  for (const auto& n : names) {
    if (n == s) return s;
  }
  Fail(where, "must be one of " + Join(names) + ", got '" + s + "'");
}
int GetInteger(const json& v, const std::string& where) {
  if (!(v.is_number_integer() || v.is_number_unsigned())) {
    Fail(where, "must be an integer, got " + TypeName(v));
  }
  if (v.is_number_unsigned()
          ? v.get<unsigned long long>() > static_cast<unsigned long long>(INT_MAX)
          : (v.get<long long>() > INT_MAX || v.get<long long>() < INT_MIN)) {
    Fail(where, "must be an integer of at most 10 digits, got " + v.dump());
  }
  return static_cast<int>(v.get<long long>());
}
double GetNumber(const json& v, const std::string& where) {
  if (!v.is_number()) Fail(where, "must be a number, got " + TypeName(v));
  return v.get<double>();
}
bool GetBool(const json& v, const std::string& where) {
  if (!v.is_boolean()) Fail(where, "must be a boolean (true or false), got " + TypeName(v));
  return v.get<bool>();
}
// [tuning] bounds of one weight: an array [lower, upper] of two numbers (values: TuningSettings).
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
  return WeightBounds{v[0].get<double>(), v[1].get<double>()};
}

// --- the key table ------------------------------------------------------------------------------

enum class KeyType { kInteger, kNumber, kBoolean, kName, kPath, kBounds, kOrder };

struct Key {
  JobKeyInfo info;
  KeyType type;
  /// Reads the (type-checked by `set`) value into the job; `where` names the origin.
  std::function<void(const json& value, const std::string& where, JobSpec* job)> set;
  /// The current value as JSON; null = not written (an unset optional key).
  std::function<json(const JobSpec& job)> get;
};

std::optional<WeightBounds>* BoundsOf(JobSpec* job, const std::string& name) {
  TuningBounds& b = job->tuning.bounds;
  if (name == "displacement_ref") return &b.displacement_ref;
  if (name == "velocity_ref") return &b.velocity_ref;
  if (name == "current_ref") return &b.current_ref;
  return &b.sensor_noise;
}

template <typename Member>
Key NumberKey(const char* key, const char* flag, const char* help, Member member) {
  return {{key, flag, help},
          KeyType::kNumber,
          [member](const json& v, const std::string& w, JobSpec* job) {
            member(job) = GetNumber(v, w);
          },
          [member](const JobSpec& job) { return json(member(const_cast<JobSpec*>(&job))); }};
}

template <typename Member>
Key IntegerKey(const char* key, const char* flag, const char* help, Member member) {
  return {{key, flag, help},
          KeyType::kInteger,
          [member](const json& v, const std::string& w, JobSpec* job) {
            member(job) = GetInteger(v, w);
          },
          [member](const JobSpec& job) { return json(member(const_cast<JobSpec*>(&job))); }};
}

// An enum-valued key: `names` lists the accepted names, `parse`/`name` convert.
template <typename Names, typename Set, typename Get>
Key NameKey(const char* key, const char* flag, const char* help, Names names, Set set, Get get) {
  std::string list;
  for (const std::string& n : names()) list += (list.empty() ? "" : "|") + n;
  return {{key, flag, std::string(help) + ": " + list},
          KeyType::kName,
          [names, set](const json& v, const std::string& w, JobSpec* job) {
            set(job, GetName(v, w, names()));
          },
          [get](const JobSpec& job) { return json(get(job)); }};
}

Key BoundsKey(const char* weight, const char* help) {
  const std::string name = weight;
  return {{"tuning." + name, "", help},
          KeyType::kBounds,
          [name](const json& v, const std::string& w, JobSpec* job) {
            *BoundsOf(job, name) = GetBounds(v, w);
          },
          [name](const JobSpec& job) {
            const auto& b = *BoundsOf(const_cast<JobSpec*>(&job), name);
            return b ? json::array({b->lower, b->upper}) : json();
          }};
}

std::vector<Key> BuildKeys() {
  using J = JobSpec*;
  std::vector<Key> keys;
  keys.push_back({{"rotor", "--rotor", "Rotor TOML file (default: compiled-in MBC500 stand-in)"},
                  KeyType::kPath,
                  nullptr,  // read by the document parser / ApplyOverrides (paths resolve there)
                  [](const JobSpec& job) { return job.rotor.empty() ? json() : json(job.rotor); }});
  keys.push_back(NameKey(
      "reduction.method", "--method", "Plane reduction (default modal)", MethodNames,
      [](J job, const std::string& s) {
        job->design.reduction.method = model::ParseReductionMethod(s);
      },
      [](const JobSpec& job) { return ToString(job.design.reduction.method); }));
  keys.push_back(
      {{"reduction.modes_per_plane", "--modes-per-plane",
        "Modes per plane r, 1 ≤ r ≤ 2n, or auto (order search; default 3)"},
       KeyType::kOrder,
       [](const json& v, const std::string& w, JobSpec* job) {
         ReductionSettings& red = job->design.reduction;
         if (v.is_string()) {
           if (v.get<std::string>() != "auto") {
             Fail(w, "must be an integer ≥ 1 or \"auto\", got '" + v.get<std::string>() + "'");
           }
           red.automatic_order = true;
           return;
         }
         if (!(v.is_number_integer() || v.is_number_unsigned())) {
           Fail(w, "must be an integer ≥ 1 or \"auto\", got " + TypeName(v));
         }
         red.modes_per_plane = GetInteger(v, w);
         red.automatic_order = false;
       },
       [](const JobSpec& job) {
         return job.design.reduction.automatic_order ? json("auto")
                                                     : json(job.design.reduction.modes_per_plane);
       }});
  keys.push_back({{"reduction.cutoff", "--cutoff",
                   "Order search: keep every plane mode below this frequency, rad/s (> 0; "
                   "default p_max)"},
                  KeyType::kNumber,
                  [](const json& v, const std::string& w, JobSpec* job) {
                    job->design.reduction.cutoff = GetNumber(v, w);
                  },
                  [](const JobSpec& job) {
                    return job.design.reduction.cutoff ? json(*job.design.reduction.cutoff)
                                                       : json();
                  }});
  keys.push_back(
      NumberKey("reduction.stability_margin", "--order-margin",
                "Order search: required full-model GS stability margin, 1/s (≥ 0, default 1)",
                [](J job) -> double& { return job->design.reduction.stability_margin; }));
  keys.push_back(NumberKey("weights.displacement_ref", "--displacement-ref",
                           "Displacement weight y_ref, m (default 1e-4)", [](J job) -> double& {
                             return job->design.synthesis.weights.displacement_ref;
                           }));
  keys.push_back(NumberKey(
      "weights.velocity_ref", "--velocity-ref", "Velocity weight v_ref, m/s (default 0.1)",
      [](J job) -> double& { return job->design.synthesis.weights.velocity_ref; }));
  keys.push_back(
      NumberKey("weights.current_ref", "--current-ref", "Current weight i_ref, A (default 0.5)",
                [](J job) -> double& { return job->design.synthesis.weights.current_ref; }));
  keys.push_back(NumberKey(
      "weights.sensor_noise", "--sensor-noise", "Observer sensor noise σ_y, m (default 1e-4)",
      [](J job) -> double& { return job->design.synthesis.weights.sensor_noise; }));
  keys.push_back(IntegerKey("synthesis.grid_points", "--grid",
                            "Synthesis grid points in [0, pmax] (2 … 2001, default 21)",
                            [](J job) -> int& { return job->design.synthesis.grid_points; }));
  keys.push_back(IntegerKey("synthesis.threads", "--threads",
                            "Threads of the SDP's Newton/Schur matrix assembly (native solvers; "
                            "1 … 256, default 1; γ is the same for any count)",
                            [](J job) -> int& { return job->design.synthesis.threads; }));
  keys.push_back(NumberKey("synthesis.rate", "--rate",
                           "Bound ν on |dp/dt|, rad/s² (≥ 0, default 26.1)",
                           [](J job) -> double& { return job->design.synthesis.rate; }));
  keys.push_back(NameKey(
      "synthesis.lyapunov", "--lyapunov", "Lyapunov structure (default affine)",
      LyapunovStructureNames,
      [](J job, const std::string& s) {
        job->design.synthesis.lyapunov = ParseLyapunovStructure(s);
      },
      [](const JobSpec& job) { return ToString(job.design.synthesis.lyapunov); }));
  keys.push_back(NameKey(
      "synthesis.gamma_mode", "--gamma-mode", "γ mode (default physical)", GammaModeNames,
      [](J job, const std::string& s) { job->design.synthesis.gamma_mode = ParseGammaMode(s); },
      [](const JobSpec& job) { return ToString(job.design.synthesis.gamma_mode); }));
  keys.push_back(NameKey(
      "synthesis.solver", "--solver", "SDP solver (default ipopt)", SolverNames,
      [](J job, const std::string& s) { job->design.synthesis.solver = s; },
      [](const JobSpec& job) { return job.design.synthesis.solver; }));
  keys.push_back(
      NumberKey("synthesis.lq_speed", "--lq-speed",
                "Design speed of the conventional LQ baseline, rad/s (in [0, p_max], default 1042)",
                [](J job) -> double& { return job->design.synthesis.lq_speed; }));
  keys.push_back({{"synthesis.certify", "--certify",
                   "Refine the grid where the dense LMI check fails, re-solve (default false)"},
                  KeyType::kBoolean,
                  [](const json& v, const std::string& w, JobSpec* job) {
                    job->design.certify = GetBool(v, w);
                  },
                  [](const JobSpec& job) { return json(job.design.certify); }});
  keys.push_back({{"synthesis.sample_time", "--sample-time",
                   "DSP sample time Ts, s (0 < Ts ≤ 0.1): discrete controllers with a one-sample "
                   "delay, sampled-loop verification (default none = continuous only)"},
                  KeyType::kNumber,
                  [](const json& v, const std::string& w, JobSpec* job) {
                    job->design.deployment.sample_time = GetNumber(v, w);
                  },
                  [](const JobSpec& job) {
                    const auto& ts = job.design.deployment.sample_time;
                    return ts ? json(*ts) : json();
                  }});
  keys.push_back(NumberKey("verification.perturb_ki", "--perturb-ki",
                           "Relative spread ±δ of the AMB current gain ki checked (0 … 0.9, "
                           "default 0.1)",
                           [](J job) -> double& { return job->design.deployment.perturb_ki; }));
  keys.push_back(NumberKey("verification.perturb_kx", "--perturb-kx",
                           "Relative spread ±δ of the AMB negative stiffness kx checked (0 … 0.9, "
                           "default 0.2)",
                           [](J job) -> double& { return job->design.deployment.perturb_kx; }));
  keys.push_back(
      {{"verification.model_modes", "--verification-modes",
        "Modes per plane of the model the deployment checks run on: r_v (r ≤ r_v ≤ 2n), full, or "
        "auto (default: the full model up to 200 states, else max(2r, 12); the full-model poles "
        "are always checked)"},
       KeyType::kOrder,
       [](const json& v, const std::string& w, JobSpec* job) {
         int& modes = job->design.deployment.verification_modes;
         if (v.is_string()) {
           const std::string s = v.get<std::string>();
           if (s == "auto") {
             modes = synthesis::kVerificationModesAuto;
           } else if (s == "full") {
             modes = synthesis::kVerificationModesFull;
           } else {
             Fail(w, "must be an integer ≥ 1, \"auto\" or \"full\", got '" + s + "'");
           }
           return;
         }
         if (!(v.is_number_integer() || v.is_number_unsigned())) {
           Fail(w, "must be an integer ≥ 1, \"auto\" or \"full\", got " + TypeName(v));
         }
         const int r = GetInteger(v, w);
         if (r < 1)
           Fail(w, "must be an integer ≥ 1, \"auto\" or \"full\", got " + std::to_string(r));
         modes = r;
       },
       [](const JobSpec& job) {
         const int modes = job.design.deployment.verification_modes;
         if (modes == synthesis::kVerificationModesAuto) return json("auto");
         if (modes == synthesis::kVerificationModesFull) return json("full");
         return json(modes);
       }});
  keys.push_back(NameKey(
      "verification.full_poles", "--full-poles",
      "With a reduced verification model, where check 3 computes the full model's poles: every "
      "10th dense speed, the worst speeds and every speed the verification model leaves "
      "undecided (grid, default), or every dense speed (all)",
      synthesis::FullPolesNames,
      [](J job, const std::string& s) {
        job->design.deployment.full_poles = synthesis::ParseFullPoles(s);
      },
      [](const JobSpec& job) { return synthesis::ToString(job.design.deployment.full_poles); }));
  keys.push_back(NumberKey("simulation.acceleration", "--accel",
                           "Run-up acceleration α, rad/s² (> 0, default 26.1)",
                           [](J job) -> double& { return job->simulation.acceleration; }));
  keys.push_back(NameKey(
      "simulation.controller", "--controller", "Controllers to simulate (default both)",
      ControllerChoiceNames,
      [](J job, const std::string& s) { job->simulation.controller = ParseControllerChoice(s); },
      [](const JobSpec& job) { return ToString(job.simulation.controller); }));
  keys.push_back(NumberKey("simulation.current_limit", "--current-limit",
                           "Current limit of the run-up, A (≥ 0; 0 = none, default)",
                           [](J job) -> double& { return job->simulation.current_limit; }));
  keys.push_back(NameKey(
      "tuning.algorithm", "--algorithm", "NLopt algorithm (default bobyqa)", TuningAlgorithmNames,
      [](J job, const std::string& s) { job->tuning.algorithm = ParseTuningAlgorithm(s); },
      [](const JobSpec& job) { return ToString(job.tuning.algorithm); }));
  keys.push_back(IntegerKey("tuning.max_evals", "--max-evals",
                            "Evaluations NLopt may compute (≥ 1, default 50)",
                            [](J job) -> int& { return job->tuning.max_evals; }));
  keys.push_back(NameKey(
      "tuning.objective", "--objective", "Tuning objective (default response)",
      TuningObjectiveNames,
      [](J job, const std::string& s) { job->tuning.objective = ParseTuningObjective(s); },
      [](const JobSpec& job) { return ToString(job.tuning.objective); }));
  keys.push_back(NumberKey("tuning.stability_margin", "--stability-margin",
                           "Required full-model stability margin, 1/s (≥ 0, default 1)",
                           [](J job) -> double& { return job->tuning.stability_margin; }));
  keys.push_back(NumberKey("tuning.current_limit", "--current-limit",
                           "Peak response current limit, A (≥ 0; 0 = the bias current, default)",
                           [](J job) -> double& { return job->tuning.current_limit; }));
  keys.push_back(NumberKey("tuning.max_sensitivity", "--max-sensitivity",
                           "ISO 14839-3 limit on the GS peak sensitivity (0 = none, default; "
                           "else > 1, e.g. 3 = zone A)",
                           [](J job) -> double& { return job->tuning.max_sensitivity; }));
  keys.push_back(IntegerKey("tuning.response_points", "--response-points",
                            "Frozen-speed response speeds in [0, pmax] (2 … 100001, default 41)",
                            [](J job) -> int& { return job->tuning.response_points; }));
  keys.push_back(
      BoundsKey("displacement_ref", "Tuning bounds [lo, hi] of weights.displacement_ref"));
  keys.push_back(BoundsKey("velocity_ref", "Tuning bounds [lo, hi] of weights.velocity_ref"));
  keys.push_back(BoundsKey("current_ref", "Tuning bounds [lo, hi] of weights.current_ref"));
  keys.push_back(BoundsKey("sensor_noise", "Tuning bounds [lo, hi] of weights.sensor_noise"));
  return keys;
}

const std::vector<Key>& Keys() {
  static const std::vector<Key> keys = BuildKeys();
  return keys;
}

const Key* FindKey(const std::string& dotted) {
  for (const Key& k : Keys()) {
    if (k.info.key == dotted) return &k;
  }
  return nullptr;
}

// Tables in the order of the key table ("rotor" is the one top-level key).
std::vector<std::string> TableNames() {
  std::vector<std::string> tables;
  for (const Key& k : Keys()) {
    const size_t dot = k.info.key.find('.');
    if (dot == std::string::npos) continue;
    const std::string table = k.info.key.substr(0, dot);
    if (std::find(tables.begin(), tables.end(), table) == tables.end()) tables.push_back(table);
  }
  return tables;
}

std::vector<std::string> KeysOfTable(const std::string& table) {
  std::vector<std::string> keys;
  for (const Key& k : Keys()) {
    if (k.info.key.rfind(table + ".", 0) == 0) keys.push_back(k.info.key.substr(table.size() + 1));
  }
  return keys;
}

JobSpec ParseDocument(const Document& doc, const std::string& base_dir) {
  JobSpec job;
  job.source = doc.source;
  if (!doc.root.is_object()) {
    Fail(doc.source, "a job must be a table/object of keys, got " + TypeName(doc.root));
  }
  const std::vector<std::string> tables = TableNames();
  for (const auto& [name, value] : doc.root.items()) {
    if (name == "rotor") {
      const std::string where = doc.Where("rotor");
      const std::string rotor = GetString(value, where);
      if (rotor.empty()) Fail(where, "must be a non-empty path (omit the key for the default)");
      job.rotor = ResolveRotorPath(rotor, base_dir);
      job.origins["rotor"] = where;
      continue;
    }
    if (std::find(tables.begin(), tables.end(), name) == tables.end()) {
      std::vector<std::string> known = {"rotor"};
      for (const auto& t : tables) known.push_back("[" + t + "]");
      Fail(doc.Where(name), "unknown key (expected " + Join(known) + ")");
    }
    if (!value.is_object() || value.contains("__toml_datetime__")) {
      Fail(doc.Where(name), "must be a table, got " + TypeName(value));
    }
    for (const auto& [key, v] : value.items()) {
      const std::string dotted = name + "." + key;
      const Key* spec = FindKey(dotted);
      if (spec == nullptr) {
        Fail(doc.Where(dotted),
             "unknown key in [" + name + "] (expected " + Join(KeysOfTable(name)) + ")");
      }
      spec->set(v, doc.Where(dotted), &job);
      job.origins[dotted] = doc.Where(dotted);
    }
  }
  job.Validate();
  return job;
}

std::string ParentDir(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

// A flag's text as the JSON value of its key's type.
json OverrideValue(const Key& key, const std::string& text, const std::string& where) {
  switch (key.type) {
    case KeyType::kInteger: {
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno == ERANGE) {
        Fail(where, "must be an integer, got '" + text + "'");
      }
      return json(v);
    }
    case KeyType::kNumber: {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0') Fail(where, "must be a number, got '" + text + "'");
      return json(v);
    }
    case KeyType::kOrder:
      if (text == "auto" || text == "full") return json(text);
      return OverrideValue(Key{key.info, KeyType::kInteger, nullptr, nullptr}, text, where);
    case KeyType::kBoolean:
      if (text == "true" || text == "1") return json(true);
      if (text == "false" || text == "0") return json(false);
      Fail(where, "must be true or false, got '" + text + "'");
    case KeyType::kName:
    case KeyType::kPath:
      return json(text);
    case KeyType::kBounds:
      break;
  }
  Fail(where, "cannot be set from the command line");
}

}  // namespace

// --- enums of the job schema ---------------------------------------------------------------------

namespace {
constexpr std::pair<TuningAlgorithm, const char*> kAlgorithmNames[] = {
    {TuningAlgorithm::kBobyqa, "bobyqa"},
    {TuningAlgorithm::kCobyla, "cobyla"},
    {TuningAlgorithm::kSbplx, "sbplx"},
    {TuningAlgorithm::kNelderMead, "neldermead"}};
constexpr std::pair<TuningObjective, const char*> kObjectiveNames[] = {
    {TuningObjective::kResponse, "response"}, {TuningObjective::kGamma, "gamma"}};

template <typename Enum, size_t N>
Enum ParseName(const std::pair<Enum, const char*> (&table)[N], const std::string& name,
               const std::string& what) {
  std::vector<std::string> names;
  for (const auto& [value, n] : table) {
    if (name == n) return value;
    names.push_back(n);
  }
  throw std::invalid_argument(what + ": unknown value '" + name + "' (expected " + Join(names) +
                              ")");
}
}  // namespace

std::string ToString(TuningAlgorithm algorithm) {
  for (const auto& [value, name] : kAlgorithmNames) {
    if (value == algorithm) return name;
  }
  return "bobyqa";
}
TuningAlgorithm ParseTuningAlgorithm(const std::string& name) {
  return ParseName(kAlgorithmNames, name, "tuning.algorithm");
}
std::vector<std::string> JobSolverNames() { return SolverNames(); }

std::vector<std::string> TuningAlgorithmNames() {
  std::vector<std::string> names;
  for (const auto& entry : kAlgorithmNames) names.push_back(entry.second);
  return names;
}
std::string ToString(TuningObjective objective) {
  for (const auto& [value, name] : kObjectiveNames) {
    if (value == objective) return name;
  }
  return "response";
}
TuningObjective ParseTuningObjective(const std::string& name) {
  return ParseName(kObjectiveNames, name, "tuning.objective");
}
std::vector<std::string> TuningObjectiveNames() {
  std::vector<std::string> names;
  for (const auto& entry : kObjectiveNames) names.push_back(entry.second);
  return names;
}

// --- value rules of the job's own settings
// --------------------------------------------------------

std::vector<FieldError> SimulationSettings::Check() const {
  std::vector<FieldError> errors;
  if (!std::isfinite(acceleration) || acceleration <= 0.0) {
    errors.push_back(
        {"simulation.acceleration", "must be a finite number > 0, got " + Num(acceleration)});
  }
  if (!std::isfinite(current_limit) || current_limit < 0.0) {
    errors.push_back(
        {"simulation.current_limit", "must be a finite number ≥ 0, got " + Num(current_limit)});
  }
  return errors;
}

std::vector<FieldError> TuningSettings::Check() const {
  std::vector<FieldError> errors;
  if (max_evals < 1) {
    errors.push_back(
        {"tuning.max_evals", "must be an integer ≥ 1, got " + std::to_string(max_evals)});
  }
  if (!std::isfinite(stability_margin) || stability_margin < 0.0) {
    errors.push_back(
        {"tuning.stability_margin", "must be a finite number ≥ 0, got " + Num(stability_margin)});
  }
  if (!std::isfinite(current_limit) || current_limit < 0.0) {
    errors.push_back(
        {"tuning.current_limit", "must be a finite number ≥ 0, got " + Num(current_limit)});
  }
  if (!std::isfinite(max_sensitivity) || (max_sensitivity != 0.0 && !(max_sensitivity > 1.0))) {
    errors.push_back({"tuning.max_sensitivity",
                      "must be 0 (none) or a finite number > 1 (|S| → 1 at high frequency), got " +
                          Num(max_sensitivity)});
  }
  if (response_points < 2 || response_points > kMaxResponsePoints) {
    errors.push_back({"tuning.response_points", "must be an integer ≥ 2 (and ≤ " +
                                                    std::to_string(kMaxResponsePoints) + "), got " +
                                                    std::to_string(response_points)});
  }
  const std::pair<const char*, const std::optional<WeightBounds>*> all[] = {
      {"tuning.displacement_ref", &bounds.displacement_ref},
      {"tuning.velocity_ref", &bounds.velocity_ref},
      {"tuning.current_ref", &bounds.current_ref},
      {"tuning.sensor_noise", &bounds.sensor_noise}};
  const std::string rule = "must be an array [lower, upper] of two numbers with 0 < lower < upper";
  for (const auto& [key, b] : all) {
    if (!*b) continue;
    const double lo = (*b)->lower, hi = (*b)->upper;
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo <= 0.0 || hi <= 0.0) {
      errors.push_back({key, rule + ": both bounds must be finite and > 0, got [" + Num(lo) + ", " +
                                 Num(hi) + "]"});
    } else if (!(lo < hi)) {
      errors.push_back(
          {key, rule + ": lower must be < upper, got [" + Num(lo) + ", " + Num(hi) + "]"});
    }
  }
  return errors;
}

std::string JobSpec::Origin(const std::string& key) const {
  auto it = origins.find(key);
  if (it != origins.end()) return it->second;
  return source + ": key '" + key + "'";
}

void JobSpec::Validate() const {
  std::vector<FieldError> errors = design.Check();
  for (FieldError& e : simulation.Check()) errors.push_back(std::move(e));
  for (FieldError& e : tuning.Check()) errors.push_back(std::move(e));
  if (!errors.empty()) Fail(Origin(errors.front().field), errors.front().rule);
  // The [weights] start value of every bounded weight must lie inside its [tuning] bounds.
  for (const TunableWeight& item : TunableWeights(*this)) {
    if (!item.bounds) continue;
    const std::string name = item.name;
    if (item.start < item.bounds->lower || item.start > item.bounds->upper) {
      Fail(Origin("tuning." + name), "the start value weights." + name + " = " + Num(item.start) +
                                         " must lie inside the bounds [" + Num(item.bounds->lower) +
                                         ", " + Num(item.bounds->upper) + "]");
    }
  }
}

nlohmann::json JobSpec::ToJson() const {
  json j = json::object();
  for (const Key& key : Keys()) {
    json value = key.get(*this);
    if (value.is_null()) continue;
    const size_t dot = key.info.key.find('.');
    if (dot == std::string::npos) {
      j[key.info.key] = std::move(value);
    } else {
      j[key.info.key.substr(0, dot)][key.info.key.substr(dot + 1)] = std::move(value);
    }
  }
  return j;
}

namespace {

// One TOML value of a job's JSON form (scalars, strings and arrays of numbers only).
std::string TomlValue(const json& v) {
  if (v.is_string()) return json(v.get<std::string>()).dump();  // JSON escapes are valid TOML
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer() || v.is_number_unsigned()) return std::to_string(v.get<long long>());
  if (v.is_number_float()) {
    std::string s = RoundTripNumber(v.get<double>());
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

const std::vector<JobKeyInfo>& JobKeys() {
  static const std::vector<JobKeyInfo> infos = [] {
    std::vector<JobKeyInfo> out;
    for (const Key& k : Keys()) out.push_back(k.info);
    return out;
  }();
  return infos;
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
  const std::string text = ReadInputFile(path, "job file", kMaxJobFileBytes);
  const std::string base = ParentDir(path);
  const bool is_json = path.size() >= 5 && path.compare(path.size() - 5, 5, ".json") == 0;
  if (is_json) return ParseJobJson(ParseJsonInput(text, path), path, base);
  return ParseJobToml(text, path, base);
}

JobSpec LoadJobFileOrDefault(const std::string& path) {
  if (path.empty()) return JobSpec{};
  return LoadJobFile(path);
}

void ApplyOverrides(const std::vector<JobOverride>& overrides, JobSpec* job) {
  for (const JobOverride& o : overrides) {
    const Key* key = FindKey(o.key);
    assert(key != nullptr && "ApplyOverrides: not a job key");
    if (key == nullptr) continue;
    const std::string where = "command line: " + (o.flag.empty() ? key->info.flag : o.flag);
    if (o.key == "rotor") {
      if (o.text.empty()) Fail(where, "must be a non-empty path");
      job->rotor = ResolveRotorPath(o.text, "");
    } else {
      key->set(OverrideValue(*key, o.text, where), where, job);
    }
    job->origins[o.key] = where;
  }
  job->Validate();
}

void CheckJobForRotor(const JobSpec& job, const model::RotorModel& rotor,
                      const std::string& suffix) {
  if (!job.design.reduction.automatic_order) {
    CheckModesPerPlane(job.design.reduction.modes_per_plane, rotor.dofs_per_plane,
                       job.Origin("reduction.modes_per_plane") + suffix);
  }
  const int modes = job.design.deployment.verification_modes;
  if (modes >= 1) {
    const std::string rule = synthesis::VerificationModesRule(
        modes, rotor,
        job.design.reduction.automatic_order ? 1 : job.design.reduction.modes_per_plane);
    if (!rule.empty()) Fail(job.Origin("verification.model_modes") + suffix, rule);
  }
  const double pmax = rotor.spec.max_speed;
  const double lq = job.design.synthesis.lq_speed;
  // The default (1042 rad/s, the paper's) becomes p_max on a slower rotor; a given value must fit.
  if (lq > pmax && job.origins.count("synthesis.lq_speed") != 0) {
    Fail(job.Origin("synthesis.lq_speed") + suffix,
         "must lie in [0, p_max] = [0, " + Num(pmax) + "] rad/s for this rotor, got " + Num(lq));
  }
}

void CheckModesPerPlane(int r, int max_modes, const std::string& where) {
  if (r < 1 || r > max_modes) {
    Fail(where, "must be an integer in [1, " + std::to_string(max_modes) +
                    "] (1 ≤ r ≤ 2n for this rotor), got " + std::to_string(r));
  }
}

std::vector<TunableWeight> TunableWeights(const JobSpec& job) {
  const TuningBounds& b = job.tuning.bounds;
  const Weights& w = job.design.synthesis.weights;
  return {{"displacement_ref", b.displacement_ref, w.displacement_ref},
          {"velocity_ref", b.velocity_ref, w.velocity_ref},
          {"current_ref", b.current_ref, w.current_ref},
          {"sensor_noise", b.sensor_noise, w.sensor_noise}};
}

}  // namespace gyrosyn::synthesis
