// Internal to gyrosyn::formats: typed access to the members of a JSON document with messages
// "SOURCE: key 'a.b': rule" (the readers of gains.json and plant.json).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "gyrosyn/formats/output.h"

namespace gyrosyn::synthesis::internal {

using nlohmann::json;

[[noreturn]] inline void Fail(const std::string& source, const std::string& key,
                              const std::string& rule) {
  throw std::invalid_argument(source + ": key '" + key + "': " + rule);
}

inline std::string Shape(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "×" + std::to_string(m.cols());
}

// --- JSON access with messages ------------------------------------------------------------------

inline const json& Member(const json& j, const std::string& key, const std::string& source,
                          const std::string& prefix = "") {
  const std::string full = prefix.empty() ? key : prefix + "." + key;
  if (!j.is_object()) Fail(source, prefix.empty() ? "<root>" : prefix, "must be an object");
  auto it = j.find(key);
  if (it == j.end()) Fail(source, full, "missing");
  return *it;
}

inline double Number(const json& j, const std::string& key, const std::string& source,
                     const std::string& prefix = "") {
  const json& v = Member(j, key, source, prefix);
  const std::string full = prefix.empty() ? key : prefix + "." + key;
  if (!v.is_number()) Fail(source, full, "must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) Fail(source, full, "must be finite");
  return x;
}

inline int Integer(const json& j, const std::string& key, const std::string& source,
                   const std::string& prefix = "") {
  const json& v = Member(j, key, source, prefix);
  const std::string full = prefix.empty() ? key : prefix + "." + key;
  if (!v.is_number_integer() && !v.is_number_unsigned()) Fail(source, full, "must be an integer");
  const long long x = v.get<long long>();
  if (x < 0 || x > 1000000) Fail(source, full, "out of range");
  return static_cast<int>(x);
}

inline std::string String(const json& j, const std::string& key, const std::string& source,
                          const std::string& prefix = "") {
  const json& v = Member(j, key, source, prefix);
  if (!v.is_string()) Fail(source, prefix.empty() ? key : prefix + "." + key, "must be a string");
  return v.get<std::string>();
}

inline bool Boolean(const json& j, const std::string& key, const std::string& source,
                    const std::string& prefix = "") {
  const json& v = Member(j, key, source, prefix);
  if (!v.is_boolean()) Fail(source, prefix.empty() ? key : prefix + "." + key, "must be a boolean");
  return v.get<bool>();
}

inline Eigen::MatrixXd Matrix(const json& j, const std::string& key, const std::string& source,
                              const std::string& prefix = "") {
  const std::string full = prefix.empty() ? key : prefix + "." + key;
  const json& v = Member(j, key, source, prefix);
  if (!v.is_array()) Fail(source, full, "must be a row-major nested list");
  // A 0×0 matrix is written as [] by MatrixToJson.
  if (v.empty()) return Eigen::MatrixXd();
  return MatrixFromJson(v, source + ": key '" + full + "'");
}

inline std::vector<double> Numbers(const json& j, const std::string& key, const std::string& source,
                                   const std::string& prefix = "") {
  const std::string full = prefix.empty() ? key : prefix + "." + key;
  const json& v = Member(j, key, source, prefix);
  if (!v.is_array()) Fail(source, full, "must be a list of numbers");
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      Fail(source, full, "must be a list of finite numbers");
    }
    out.push_back(x.get<double>());
  }
  return out;
}

}  // namespace gyrosyn::synthesis::internal
