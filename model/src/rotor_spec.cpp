// Rotor files (TOML, toml++) → RotorSpec, with validation. Every error is a
// std::invalid_argument "FILE:LINE: key 'table.key': rule" (SPEC §8, exit code 2).
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "gyrosyn/model/rotor.h"
#include "rotor_internal.h"

namespace gyrosyn::model {
namespace internal {

int NodeCount(const RotorSpec& spec) {
  int n = static_cast<int>(spec.elements.size());
  if (n == 0 && !spec.shaft_segments.empty()) n = 1;  // the first segment's start node
  for (const ShaftSegmentSpec& s : spec.shaft_segments) n += s.elements;
  return n;
}

double TotalMass(const RotorSpec& spec) {
  double m = 0.0;
  for (const ElementSpec& e : spec.elements) {
    m += e.mass ? *e.mass : spec.density * M_PI * e.radius * e.radius * e.length;
  }
  for (const ShaftSegmentSpec& s : spec.shaft_segments) {
    m += spec.density * M_PI * s.diameter * s.diameter / 4.0 * s.length;
  }
  return m;
}

BearingLinearisation LineariseBearings(const RotorSpec& spec, double total_mass) {
  BearingLinearisation lin;
  const double ksf = spec.force_constant, b = spec.bias_current, g0 = spec.nominal_gap;
  const int nb = static_cast<int>(spec.bearing_elements.size());
  lin.ki = 4.0 * ksf * b / (g0 * g0);
  lin.steady_current_v = nb > 0 && lin.ki > 0 ? total_mass * kGravity / (nb * lin.ki) : 0.0;
  lin.kx_h = 4.0 * ksf * (b * b) / (g0 * g0 * g0);
  const double iv = lin.steady_current_v;
  lin.kx_v = 4.0 * ksf * (b * b + iv * iv) / (g0 * g0 * g0);
  return lin;
}

namespace {

[[noreturn]] void Fail(const RotorSpec& spec, const std::string& key, const std::string& rule) {
  throw std::invalid_argument(spec.source + ": key '" + key + "': " + rule);
}

void CheckPositive(const RotorSpec& spec, const std::string& key, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream os;
    os << "must be a finite number > 0 (got " << v << ")";
    Fail(spec, key, os.str());
  }
}

void CheckIndexList(const RotorSpec& spec, const std::string& key, const std::vector<int>& list,
                    int n, bool allow_empty) {
  if (list.empty() && !allow_empty) Fail(spec, key, "must list at least one element");
  std::set<int> seen;
  for (int e : list) {
    if (e < 1 || e > n) {
      Fail(
          spec, key,
          "element " + std::to_string(e) + " does not exist (valid: 1.." + std::to_string(n) + ")");
    }
    if (!seen.insert(e).second) Fail(spec, key, "element " + std::to_string(e) + " listed twice");
  }
}

}  // namespace

void ValidateRotorSpec(const RotorSpec& spec) {
  CheckPositive(spec, "material.youngs_modulus", spec.youngs_modulus);
  CheckPositive(spec, "material.density", spec.density);
  if (spec.shear_modulus != 0.0) {
    CheckPositive(spec, "material.shear_modulus", spec.shear_modulus);
    if (spec.shear_modulus <= spec.youngs_modulus / 3.0) {
      Fail(spec, "material.shear_modulus",
           "must exceed youngs_modulus / 3 (Poisson ratio E/(2G) - 1 below 0.5)");
    }
  }
  if (spec.elements.empty() && spec.shaft_segments.empty()) {
    Fail(spec, "element", "the rotor needs at least one [[element]] or [[shaft_segment]]");
  }
  if (spec.elements.size() >= 2) CheckPositive(spec, "shaft.diameter", spec.shaft_diameter);
  for (size_t k = 0; k < spec.elements.size(); ++k) {
    const std::string key = "element[" + std::to_string(k + 1) + "]";
    CheckPositive(spec, key + ".length", spec.elements[k].length);
    CheckPositive(spec, key + ".radius", spec.elements[k].radius);
    if (spec.elements[k].mass) CheckPositive(spec, key + ".mass", *spec.elements[k].mass);
  }
  for (size_t k = 0; k < spec.shaft_segments.size(); ++k) {
    const ShaftSegmentSpec& s = spec.shaft_segments[k];
    const std::string key = "shaft_segment[" + std::to_string(k + 1) + "]";
    CheckPositive(spec, key + ".length", s.length);
    CheckPositive(spec, key + ".diameter", s.diameter);
    if (s.elements < 1) Fail(spec, key + ".elements", "must be an integer >= 1");
    if (s.theory != "euler-bernoulli" && s.theory != "timoshenko") {
      Fail(spec, key + ".theory", "must be \"euler-bernoulli\" or \"timoshenko\"");
    }
  }
  const int n = NodeCount(spec);
  CheckIndexList(spec, "bearings.elements", spec.bearing_elements, n, false);
  CheckIndexList(spec, "sensors.elements", spec.sensor_elements, n, true);
  CheckPositive(spec, "bearings.force_constant", spec.force_constant);
  CheckPositive(spec, "bearings.bias_current", spec.bias_current);
  CheckPositive(spec, "bearings.nominal_gap", spec.nominal_gap);
  if (!std::isfinite(spec.modal_damping) || spec.modal_damping < 0.0 || spec.modal_damping >= 1.0) {
    Fail(spec, "damping.modal_ratio", "must be in [0, 1)");
  }
  CheckPositive(spec, "speed.max", spec.max_speed);
  CheckPositive(spec, "speed.acceleration", spec.run_up_acceleration);
  if (spec.unbalance_element != 0) {
    if (spec.unbalance_element < 1 || spec.unbalance_element > n) {
      Fail(spec, "unbalance.element",
           "element " + std::to_string(spec.unbalance_element) + " does not exist (valid: 1.." +
               std::to_string(n) + ")");
    }
    if (!std::isfinite(spec.unbalance_magnitude) || spec.unbalance_magnitude < 0.0) {
      Fail(spec, "unbalance.magnitude", "must be a finite number >= 0");
    }
    if (!std::isfinite(spec.unbalance_phase)) Fail(spec, "unbalance.phase", "must be finite");
  }
  const BearingLinearisation lin = LineariseBearings(spec, TotalMass(spec));
  if (lin.steady_current_v >= spec.bias_current) {
    std::ostringstream os;
    os << "steady vertical current I_v = m g / (nb ki) = " << lin.steady_current_v
       << " A must be below the bias current b = " << spec.bias_current
       << " A (linearisation is non-physical; raise the bias or the force constant)";
    Fail(spec, "bearings.bias_current", os.str());
  }
}

}  // namespace internal

namespace {

// Reads one TOML document, checking every key against a schema as it goes. Errors carry the
// source line of the offending node (or of the enclosing table for missing keys).
class RotorFileReader {
 public:
  explicit RotorFileReader(std::string source) : source_(std::move(source)) {}

  RotorSpec Read(std::string_view text) {
    toml::table root;
    try {
      root = toml::parse(text, source_);
    } catch (const toml::parse_error& e) {
      std::ostringstream os;
      os << source_ << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
      throw std::invalid_argument(os.str());
    }
    RotorSpec spec;
    spec.source = source_;
    CheckKeys(root, "",
              {"name", "material", "shaft", "element", "shaft_segment", "bearings", "sensors",
               "damping", "speed", "unbalance"});
    if (const toml::node* name = root.get("name")) {
      if (!name->is_string()) Fail(*name, "name", "expected a string");
      spec.name = **name->as_string();
    }

    const toml::table& material = RequireTable(root, "material");
    CheckKeys(material, "material", {"youngs_modulus", "density", "shear_modulus"});
    spec.youngs_modulus = Positive(material, "material", "youngs_modulus", true);
    spec.density = Positive(material, "material", "density", true);
    spec.shear_modulus = Positive(material, "material", "shear_modulus", false);
    if (spec.shear_modulus != 0.0 && spec.shear_modulus <= spec.youngs_modulus / 3.0) {
      Fail(*material.get("shear_modulus"), "material.shear_modulus",
           "must exceed youngs_modulus / 3 (Poisson ratio E/(2G) - 1 below 0.5)");
    }

    const toml::array* elements = OptionalArrayOfTables(root, "element");
    if (elements) {
      int k = 0;
      for (const toml::node& node : *elements) {
        const std::string key = "element[" + std::to_string(++k) + "]";
        const toml::table& t = *node.as_table();
        CheckKeys(t, key, {"length", "radius", "mass"});
        ElementSpec e;
        e.length = Positive(t, key, "length", true);
        e.radius = Positive(t, key, "radius", true);
        if (t.get("mass")) e.mass = Positive(t, key, "mass", true);
        spec.elements.push_back(e);
      }
    }
    const toml::array* segments = OptionalArrayOfTables(root, "shaft_segment");
    if (segments) {
      int k = 0;
      for (const toml::node& node : *segments) {
        const std::string key = "shaft_segment[" + std::to_string(++k) + "]";
        const toml::table& t = *node.as_table();
        CheckKeys(t, key, {"length", "diameter", "elements", "theory"});
        ShaftSegmentSpec s;
        s.length = Positive(t, key, "length", true);
        s.diameter = Positive(t, key, "diameter", true);
        if (const toml::node* ne = t.get("elements")) {
          s.elements = Integer(*ne, key + ".elements");
          if (s.elements < 1) Fail(*ne, key + ".elements", "must be an integer >= 1");
        }
        if (const toml::node* th = t.get("theory")) {
          if (!th->is_string()) Fail(*th, key + ".theory", "expected a string");
          s.theory = **th->as_string();
          if (s.theory != "euler-bernoulli" && s.theory != "timoshenko") {
            Fail(*th, key + ".theory", "must be \"euler-bernoulli\" or \"timoshenko\"");
          }
        }
        spec.shaft_segments.push_back(s);
      }
    }
    if (spec.elements.empty() && spec.shaft_segments.empty()) {
      Fail(root, "element", "the rotor needs at least one [[element]] or [[shaft_segment]]");
    }
    if (const toml::node* shaft = root.get("shaft")) {
      if (!shaft->is_table()) Fail(*shaft, "shaft", "expected a table [shaft]");
      CheckKeys(*shaft->as_table(), "shaft", {"diameter"});
      spec.shaft_diameter = Positive(*shaft->as_table(), "shaft", "diameter", true);
    } else if (spec.elements.size() >= 2) {
      Fail(root, "shaft", "required table [shaft] (diameter of the beams between elements)");
    }
    const int n = internal::NodeCount(spec);

    const toml::table& bearings = RequireTable(root, "bearings");
    CheckKeys(bearings, "bearings", {"elements", "force_constant", "bias_current", "nominal_gap"});
    spec.bearing_elements = IndexList(bearings, "bearings", "elements", n, true);
    spec.force_constant = Positive(bearings, "bearings", "force_constant", true);
    spec.bias_current = Positive(bearings, "bearings", "bias_current", true);
    spec.nominal_gap = Positive(bearings, "bearings", "nominal_gap", true);

    if (const toml::node* sensors = root.get("sensors")) {
      if (!sensors->is_table()) Fail(*sensors, "sensors", "expected a table [sensors]");
      CheckKeys(*sensors->as_table(), "sensors", {"elements"});
      spec.sensor_elements = IndexList(*sensors->as_table(), "sensors", "elements", n, false);
    }

    const toml::table& damping = RequireTable(root, "damping");
    CheckKeys(damping, "damping", {"modal_ratio"});
    spec.modal_damping = Number(damping, "damping", "modal_ratio", true);
    if (spec.modal_damping < 0.0 || spec.modal_damping >= 1.0) {
      Fail(*damping.get("modal_ratio"), "damping.modal_ratio", "must be in [0, 1)");
    }

    const toml::table& speed = RequireTable(root, "speed");
    CheckKeys(speed, "speed", {"max", "acceleration"});
    spec.max_speed = Positive(speed, "speed", "max", true);
    if (speed.get("acceleration")) {
      spec.run_up_acceleration = Positive(speed, "speed", "acceleration", true);
    }

    if (const toml::node* unb = root.get("unbalance")) {
      if (!unb->is_table()) Fail(*unb, "unbalance", "expected a table [unbalance]");
      const toml::table& t = *unb->as_table();
      CheckKeys(t, "unbalance", {"element", "magnitude", "phase"});
      const toml::node* el = t.get("element");
      if (!el) Fail(t, "unbalance.element", "required key is missing");
      spec.unbalance_element = Integer(*el, "unbalance.element");
      if (spec.unbalance_element < 1 || spec.unbalance_element > n) {
        Fail(*el, "unbalance.element",
             "element " + std::to_string(spec.unbalance_element) + " does not exist (valid: 1.." +
                 std::to_string(n) + ")");
      }
      spec.unbalance_magnitude = Number(t, "unbalance", "magnitude", true);
      if (spec.unbalance_magnitude < 0.0) {
        Fail(*t.get("magnitude"), "unbalance.magnitude", "must be >= 0");
      }
      if (t.get("phase")) spec.unbalance_phase = Number(t, "unbalance", "phase", true);
    }

    // Physical consistency of the AMB linearisation (SPEC §2.3).
    const BearingLinearisation lin = internal::LineariseBearings(spec, internal::TotalMass(spec));
    if (lin.steady_current_v >= spec.bias_current) {
      std::ostringstream os;
      os << "steady vertical current I_v = m g / (nb ki) = " << lin.steady_current_v
         << " A must be below the bias current b = " << spec.bias_current
         << " A (linearisation is non-physical; raise the bias or the force constant)";
      Fail(*bearings.get("bias_current"), "bearings.bias_current", os.str());
    }
    return spec;
  }

 private:
  [[noreturn]] void Fail(const toml::node& at, const std::string& key,
                         const std::string& rule) const {
    std::ostringstream os;
    os << source_;
    const auto line = at.source().begin.line;
    if (line > 0) os << ":" << line;
    os << ": key '" << key << "': " << rule;
    throw std::invalid_argument(os.str());
  }

  static std::string Join(const std::string& prefix, std::string_view key) {
    return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
  }

  void CheckKeys(const toml::table& t, const std::string& prefix,
                 std::initializer_list<const char*> allowed) const {
    for (const auto& [key, node] : t) {
      bool known = false;
      for (const char* a : allowed) known = known || key.str() == a;
      if (!known) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        Fail(node, Join(prefix, key.str()), "unknown key (allowed here: " + list + ")");
      }
    }
  }

  const toml::table& RequireTable(const toml::table& root, const std::string& key) const {
    const toml::node* node = root.get(key);
    if (!node) Fail(root, key, "required table [" + key + "] is missing");
    if (!node->is_table()) Fail(*node, key, "expected a table [" + key + "]");
    return *node->as_table();
  }

  const toml::array* OptionalArrayOfTables(const toml::table& root, const std::string& key) const {
    const toml::node* node = root.get(key);
    if (!node) return nullptr;
    if (!node->is_array_of_tables()) {
      Fail(*node, key, "expected an array of tables [[" + key + "]]");
    }
    return node->as_array();
  }

  int Integer(const toml::node& node, const std::string& key) const {
    if (!node.is_integer()) Fail(node, key, "expected an integer");
    const int64_t v = **node.as_integer();
    if (v < -1000000000 || v > 1000000000) Fail(node, key, "integer out of range");
    return static_cast<int>(v);
  }

  // A finite number (integers accepted); `required` false → 0 when absent.
  double Number(const toml::table& t, const std::string& prefix, const char* key,
                bool required) const {
    const std::string full = Join(prefix, key);
    const toml::node* node = t.get(key);
    if (!node) {
      if (required) Fail(t, full, "required key is missing");
      return 0.0;
    }
    double v = 0.0;
    if (node->is_floating_point()) {
      v = **node->as_floating_point();
    } else if (node->is_integer()) {
      v = static_cast<double>(**node->as_integer());
    } else {
      Fail(*node, full, "expected a number");
    }
    if (!std::isfinite(v)) Fail(*node, full, "must be finite (got nan or inf)");
    return v;
  }

  double Positive(const toml::table& t, const std::string& prefix, const char* key,
                  bool required) const {
    const double v = Number(t, prefix, key, required);
    const toml::node* node = t.get(key);
    if (node && v <= 0.0) {
      std::ostringstream os;
      os << "must be > 0 (got " << v << ")";
      Fail(*node, Join(prefix, key), os.str());
    }
    return v;
  }

  std::vector<int> IndexList(const toml::table& t, const std::string& prefix, const char* key,
                             int n, bool required) const {
    const std::string full = Join(prefix, key);
    const toml::node* node = t.get(key);
    if (!node) {
      if (required) Fail(t, full, "required key is missing");
      return {};
    }
    if (!node->is_array()) Fail(*node, full, "expected an array of 1-based element numbers");
    std::vector<int> list;
    std::set<int> seen;
    for (const toml::node& item : *node->as_array()) {
      const int e = Integer(item, full);
      if (e < 1 || e > n) {
        Fail(item, full,
             "element " + std::to_string(e) + " does not exist (valid: 1.." + std::to_string(n) +
                 ")");
      }
      if (!seen.insert(e).second)
        Fail(item, full, "element " + std::to_string(e) + " listed twice");
      list.push_back(e);
    }
    if (list.empty()) Fail(*node, full, "must list at least one element");
    return list;
  }

  std::string source_;
};

}  // namespace

RotorSpec ParseRotorSpec(std::string_view toml_text, const std::string& source) {
  return RotorFileReader(source).Read(toml_text);
}

RotorSpec LoadRotorSpec(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::invalid_argument(path + ": cannot read rotor file (is a directory)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::invalid_argument(path + ": cannot read rotor file (" + std::strerror(errno) + ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::invalid_argument(path + ": cannot read rotor file");
  return ParseRotorSpec(text.str(), path);
}

RotorSpec LoadRotorSpecOrDefault(const std::string& path) {
  return path.empty() ? DefaultRotorSpec() : LoadRotorSpec(path);
}

}  // namespace gyrosyn::model
