// Rotor files (TOML, toml++) → RotorSpec, with validation. Every error is a
// std::invalid_argument "FILE:LINE: key 'table.key': rule, got v" (exit code 2; docs/rotors.md).
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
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
  for (const DiskSpec& d : spec.disks) m += d.mass;
  return m;
}

BearingLinearisation LineariseBearings(const RotorSpec& spec, double total_mass) {
  BearingLinearisation lin;
  const double ksf = spec.force_constant, b = spec.bias_current, g0 = spec.nominal_gap;
  const int nb = static_cast<int>(spec.bearing_elements.size());
  if (nb == 0) return lin;  // no AMBs: all zero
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

std::string Got(double v) {
  std::ostringstream os;
  os << ", got " << v;
  return os.str();
}

void CheckPositive(const RotorSpec& spec, const std::string& key, double v) {
  if (!std::isfinite(v) || v <= 0.0) Fail(spec, key, "must be a finite number > 0" + Got(v));
}

void CheckNonNegative(const RotorSpec& spec, const std::string& key, double v) {
  if (!std::isfinite(v) || v < 0.0) Fail(spec, key, "must be a finite number >= 0" + Got(v));
}

void CheckFinite(const RotorSpec& spec, const std::string& key, double v) {
  if (!std::isfinite(v)) Fail(spec, key, "must be finite" + Got(v));
}

void CheckNode(const RotorSpec& spec, const std::string& key, int node, int n) {
  if (node < 1 || node > n) {
    Fail(spec, key,
         "node must exist (valid: 1.." + std::to_string(n) + "), got " + std::to_string(node));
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
  std::set<int> disk_nodes, support_nodes;
  for (size_t k = 0; k < spec.disks.size(); ++k) {
    const DiskSpec& d = spec.disks[k];
    const std::string key = "disk[" + std::to_string(k + 1) + "]";
    CheckNode(spec, key + ".node", d.node, n);
    if (!disk_nodes.insert(d.node).second) {
      Fail(spec, key + ".node",
           "one disk per node (node " + std::to_string(d.node) + " has two), got " +
               std::to_string(d.node));
    }
    CheckPositive(spec, key + ".mass", d.mass);
    CheckNonNegative(spec, key + ".polar_inertia", d.polar_inertia);
    CheckNonNegative(spec, key + ".diametral_inertia", d.diametral_inertia);
    if (d.diametral_inertia < 0.5 * d.polar_inertia * (1.0 - 1e-12)) {
      Fail(spec, key + ".diametral_inertia",
           "must be >= polar_inertia / 2 (a rigid body of revolution has I_d = I_p/2 + ∫x² dm)" +
               Got(d.diametral_inertia));
    }
  }
  for (size_t k = 0; k < spec.supports.size(); ++k) {
    const SupportSpec& s = spec.supports[k];
    const std::string key = "support[" + std::to_string(k + 1) + "]";
    CheckNode(spec, key + ".node", s.node, n);
    if (!support_nodes.insert(s.node).second) {
      Fail(spec, key + ".node",
           "one support per node (node " + std::to_string(s.node) + " has two), got " +
               std::to_string(s.node));
    }
    CheckPositive(spec, key + ".k_h", s.k_h);
    CheckPositive(spec, key + ".k_v", s.k_v);
    CheckNonNegative(spec, key + ".c_h", s.c_h);
    CheckNonNegative(spec, key + ".c_v", s.c_v);
    CheckFinite(spec, key + ".k_hv", s.k_hv);
    CheckFinite(spec, key + ".k_vh", s.k_vh);
    CheckFinite(spec, key + ".c_hv", s.c_hv);
    CheckFinite(spec, key + ".c_vh", s.c_vh);
    const double cs = 0.5 * (s.c_hv + s.c_vh);
    if (s.c_h * s.c_v < cs * cs) {
      Fail(spec, key + ".c_hv",
           "support damping must dissipate: c_h c_v >= ((c_hv + c_vh)/2)^2" + Got(s.c_hv));
    }
  }
  CheckIndexList(spec, "sensors.elements", spec.sensor_elements, n, true);
  if (!spec.bearing_elements.empty()) {
    CheckIndexList(spec, "bearings.elements", spec.bearing_elements, n, false);
    CheckPositive(spec, "bearings.force_constant", spec.force_constant);
    CheckPositive(spec, "bearings.bias_current", spec.bias_current);
    CheckPositive(spec, "bearings.nominal_gap", spec.nominal_gap);
  }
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
  if (spec.bearing_elements.empty()) return;
  const BearingLinearisation lin = LineariseBearings(spec, TotalMass(spec));
  if (lin.steady_current_v >= spec.bias_current) {
    std::ostringstream os;
    os << "steady vertical current I_v = m g / (nb ki) = " << lin.steady_current_v
       << " A must be below the bias current b = " << spec.bias_current
       << " A (linearisation is non-physical; raise the bias or the force constant)"
       << Got(spec.bias_current);
    Fail(spec, "bearings.bias_current", os.str());
  }
}

}  // namespace internal

DiskSpec DiskFromGeometry(int node, double width, double inner_diameter, double outer_diameter,
                          double density) {
  DiskSpec d;
  d.node = node;
  d.width = width;
  d.inner_diameter = inner_diameter;
  d.outer_diameter = outer_diameter;
  const double D2 = outer_diameter * outer_diameter, d2 = inner_diameter * inner_diameter;
  d.mass = density * M_PI * (D2 - d2) * width / 4.0;
  d.polar_inertia = d.mass * (D2 + d2) / 8.0;
  d.diametral_inertia = d.polar_inertia / 2.0 + d.mass * width * width / 12.0;
  return d;
}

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
              {"name", "material", "shaft", "element", "shaft_segment", "disk", "support",
               "bearings", "sensors", "damping", "speed", "unbalance"});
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
        // Counted in 64 bits: a sum of segment counts must not wrap around before it is refused.
        int64_t nodes = spec.elements.empty() ? 1 : static_cast<int64_t>(spec.elements.size());
        for (const ShaftSegmentSpec& seg : spec.shaft_segments) nodes += seg.elements;
        if (nodes > kMaxRotorNodes) {
          Fail(t.get("elements") != nullptr ? *t.get("elements") : node, key + ".elements",
               "the rotor would have " + std::to_string(nodes) + " nodes; at most " +
                   std::to_string(kMaxRotorNodes) + " are supported");
        }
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

    ReadDisks(root, spec, n);
    ReadSupports(root, spec, n);

    // [bearings] (the AMBs) is optional: without it the rotor is a passive one (model only).
    const toml::table* bearings = nullptr;
    if (const toml::node* b = root.get("bearings")) {
      if (!b->is_table()) Fail(*b, "bearings", "expected a table [bearings]");
      bearings = b->as_table();
      CheckKeys(*bearings, "bearings",
                {"elements", "force_constant", "bias_current", "nominal_gap"});
      spec.bearing_elements = IndexList(*bearings, "bearings", "elements", n, true);
      spec.force_constant = Positive(*bearings, "bearings", "force_constant", true);
      spec.bias_current = Positive(*bearings, "bearings", "bias_current", true);
      spec.nominal_gap = Positive(*bearings, "bearings", "nominal_gap", true);
    }

    if (const toml::node* sensors = root.get("sensors")) {
      if (!sensors->is_table()) Fail(*sensors, "sensors", "expected a table [sensors]");
      CheckKeys(*sensors->as_table(), "sensors", {"elements"});
      spec.sensor_elements = IndexList(*sensors->as_table(), "sensors", "elements", n, false);
    }

    const toml::table& damping = RequireTable(root, "damping");
    CheckKeys(damping, "damping", {"modal_ratio"});
    spec.modal_damping = Number(damping, "damping", "modal_ratio", true);
    if (spec.modal_damping < 0.0 || spec.modal_damping >= 1.0) {
      std::ostringstream os;
      os << "must be in [0, 1), got " << spec.modal_damping;
      Fail(*damping.get("modal_ratio"), "damping.modal_ratio", os.str());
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
        std::ostringstream os;
        os << "must be >= 0, got " << spec.unbalance_magnitude;
        Fail(*t.get("magnitude"), "unbalance.magnitude", os.str());
      }
      if (t.get("phase")) spec.unbalance_phase = Number(t, "unbalance", "phase", true);
    }

    // Physical consistency of the AMB linearisation (docs/model.md).
    if (bearings) {
      const BearingLinearisation lin = internal::LineariseBearings(spec, internal::TotalMass(spec));
      if (lin.steady_current_v >= spec.bias_current) {
        std::ostringstream os;
        os << "steady vertical current I_v = m g / (nb ki) = " << lin.steady_current_v
           << " A must be below the bias current b = " << spec.bias_current
           << " A (linearisation is non-physical; raise the bias or the force constant), got "
           << spec.bias_current;
        Fail(*bearings->get("bias_current"), "bearings.bias_current", os.str());
      }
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
    if (!std::isfinite(v)) {
      std::ostringstream os;
      os << "must be finite, got " << v;
      Fail(*node, full, os.str());
    }
    return v;
  }

  double Positive(const toml::table& t, const std::string& prefix, const char* key,
                  bool required) const {
    const double v = Number(t, prefix, key, required);
    const toml::node* node = t.get(key);
    if (node && v <= 0.0) {
      std::ostringstream os;
      os << "must be > 0, got " << v;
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

  // [[disk]]: node, then either mass + polar_inertia + diametral_inertia or width +
  // outer_diameter (+ inner_diameter, density).
  void ReadDisks(const toml::table& root, RotorSpec& spec, int n) const {
    const toml::array* disks = OptionalArrayOfTables(root, "disk");
    if (!disks) return;
    int k = 0;
    std::map<int, int> seen;  // node → disk number
    for (const toml::node& node : *disks) {
      const std::string key = "disk[" + std::to_string(++k) + "]";
      const toml::table& t = *node.as_table();
      CheckKeys(t, key,
                {"node", "mass", "polar_inertia", "diametral_inertia", "width", "inner_diameter",
                 "outer_diameter", "density"});
      const int at = Node(t, key, n);
      if (auto [it, fresh] = seen.emplace(at, k); !fresh) {
        Fail(*t.get("node"), key + ".node",
             "one disk per node (disk[" + std::to_string(it->second) + "] is on node " +
                 std::to_string(at) + " already), got " + std::to_string(at));
      }
      const bool by_mass = t.get("mass") || t.get("polar_inertia") || t.get("diametral_inertia");
      const bool by_geometry =
          t.get("width") || t.get("inner_diameter") || t.get("outer_diameter") || t.get("density");
      if (by_mass && by_geometry) {
        Fail(t, key,
             "give either mass, polar_inertia, diametral_inertia or the geometry width, "
             "outer_diameter [, inner_diameter, density], not both, got both");
      }
      if (!by_mass && !by_geometry) {
        Fail(t, key,
             "needs mass, polar_inertia, diametral_inertia or width, outer_diameter, got none");
      }
      DiskSpec d;
      if (by_mass) {
        d.node = at;
        d.mass = Positive(t, key, "mass", true);
        d.polar_inertia = NonNegative(t, key, "polar_inertia", true);
        d.diametral_inertia = NonNegative(t, key, "diametral_inertia", true);
        if (d.diametral_inertia < 0.5 * d.polar_inertia * (1.0 - 1e-12)) {
          std::ostringstream os;
          os << "must be >= polar_inertia / 2 = " << 0.5 * d.polar_inertia
             << " (a rigid body of revolution has I_d = I_p/2 + integral of x^2 dm), got "
             << d.diametral_inertia;
          Fail(*t.get("diametral_inertia"), key + ".diametral_inertia", os.str());
        }
      } else {
        const double width = Positive(t, key, "width", true);
        const double outer = Positive(t, key, "outer_diameter", true);
        const double inner = NonNegative(t, key, "inner_diameter", false);
        if (inner >= outer) {
          std::ostringstream os;
          os << "must be below outer_diameter = " << outer << ", got " << inner;
          Fail(*t.get("inner_diameter"), key + ".inner_diameter", os.str());
        }
        const double rho = t.get("density") ? Positive(t, key, "density", true) : spec.density;
        d = DiskFromGeometry(at, width, inner, outer, rho);
      }
      spec.disks.push_back(d);
    }
  }

  // [[support]]: node, k_h, k_v (> 0), optional c_h, c_v (>= 0) and cross terms (finite).
  void ReadSupports(const toml::table& root, RotorSpec& spec, int n) const {
    const toml::array* supports = OptionalArrayOfTables(root, "support");
    if (!supports) return;
    int k = 0;
    std::map<int, int> seen;
    for (const toml::node& node : *supports) {
      const std::string key = "support[" + std::to_string(++k) + "]";
      const toml::table& t = *node.as_table();
      CheckKeys(t, key, {"node", "k_h", "k_v", "c_h", "c_v", "k_hv", "k_vh", "c_hv", "c_vh"});
      SupportSpec s;
      s.node = Node(t, key, n);
      if (auto [it, fresh] = seen.emplace(s.node, k); !fresh) {
        Fail(*t.get("node"), key + ".node",
             "one support per node (support[" + std::to_string(it->second) + "] is on node " +
                 std::to_string(s.node) + " already), got " + std::to_string(s.node));
      }
      s.k_h = Positive(t, key, "k_h", true);
      s.k_v = Positive(t, key, "k_v", true);
      s.c_h = NonNegative(t, key, "c_h", false);
      s.c_v = NonNegative(t, key, "c_v", false);
      s.k_hv = Number(t, key, "k_hv", false);
      s.k_vh = Number(t, key, "k_vh", false);
      s.c_hv = Number(t, key, "c_hv", false);
      s.c_vh = Number(t, key, "c_vh", false);
      const double cs = 0.5 * (s.c_hv + s.c_vh);
      if (s.c_h * s.c_v < cs * cs) {
        const toml::node* at = t.get("c_hv") ? t.get("c_hv") : t.get("c_vh");
        std::ostringstream os;
        os << "support damping must dissipate: c_h c_v >= ((c_hv + c_vh)/2)^2 = " << cs * cs
           << " (N s/m)^2, got c_h c_v = " << s.c_h * s.c_v;
        Fail(*at, Join(key, t.get("c_hv") ? "c_hv" : "c_vh"), os.str());
      }
      spec.supports.push_back(s);
    }
  }

  // Required 1-based node number of the chain.
  int Node(const toml::table& t, const std::string& prefix, int n) const {
    const std::string full = Join(prefix, "node");
    const toml::node* node = t.get("node");
    if (!node) Fail(t, full, "required key is missing");
    const int at = Integer(*node, full);
    if (at < 1 || at > n) {
      Fail(*node, full,
           "node must exist (valid: 1.." + std::to_string(n) + "), got " + std::to_string(at));
    }
    return at;
  }

  double NonNegative(const toml::table& t, const std::string& prefix, const char* key,
                     bool required) const {
    const double v = Number(t, prefix, key, required);
    const toml::node* node = t.get(key);
    if (node && v < 0.0) {
      std::ostringstream os;
      os << "must be >= 0, got " << v;
      Fail(*node, Join(prefix, key), os.str());
    }
    return v;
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
