#include "gyrosyn/sweep/sweep.h"
#include "gyrosyn/model/blas_threads.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "csv_text.h"
#include "gyrosyn/jobs/synthesis_job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/lq.h"

namespace gyrosyn::synthesis {
namespace csv_text {

[[noreturn]] void Fail(const std::string& where, const std::string& rule) {
  throw std::invalid_argument(where + ": " + rule);
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

bool ParseLong(const std::string& s, long long* value) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end != s.c_str() + s.size()) return false;
  *value = v;
  return true;
}

bool ParseDouble(const std::string& s, double* value) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return false;
  *value = v;
  return true;
}

std::string G17(double x) {
  if (std::isnan(x)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

/// Shortest "%.{15,16,17}g" that reads back as the same double (canonical, exact).
std::string Exact(double x) {
  if (std::isnan(x)) return "";
  char buf[64];
  for (int digits = 15; digits < 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    if (std::strtod(buf, nullptr) == x) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string Fixed3(double x) {
  if (std::isnan(x)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", x);
  return buf;
}

std::string Short(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string Int(int v) { return v < 0 ? "" : std::to_string(v); }
std::string Bool(int v) { return v < 0 ? "" : v ? "true" : "false"; }

std::string Quote(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

/// One line per row: line breaks in messages become "; ".
std::string OneLine(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\r') continue;
    if (s[i] == '\n') {
      if (i + 1 < s.size()) out += "; ";
      continue;
    }
    out += s[i];
  }
  return out;
}

// --- CSV records ---------------------------------------------------------------------------------

std::vector<Record> SplitCsv(std::string_view text, const std::string& source) {
  std::vector<Record> records;
  size_t i = 0;
  int line = 1;
  while (i < text.size()) {
    Record rec;
    rec.line = line;
    std::string field;
    bool end_of_record = false;
    while (!end_of_record) {
      field.clear();
      if (i < text.size() && text[i] == '"') {
        ++i;
        bool closed = false;
        while (i < text.size()) {
          const char c = text[i++];
          if (c == '"') {
            if (i < text.size() && text[i] == '"') {
              field += '"';
              ++i;
            } else {
              closed = true;
              break;
            }
          } else {
            if (c == '\n') ++line;
            field += c;
          }
        }
        if (!closed) Fail(source + ":" + std::to_string(rec.line), "unterminated quoted field");
        if (i < text.size() && text[i] != ',' && text[i] != '\n' && text[i] != '\r') {
          Fail(source + ":" + std::to_string(line), "text after a closing quote");
        }
      } else {
        while (i < text.size() && text[i] != ',' && text[i] != '\n') field += text[i++];
        if (!field.empty() && field.back() == '\r') field.pop_back();
      }
      if (i < text.size() && text[i] == '\r') ++i;
      rec.fields.push_back(field);
      if (i >= text.size()) {
        end_of_record = true;
      } else if (text[i] == ',') {
        ++i;
      } else {  // '\n'
        ++i;
        ++line;
        end_of_record = true;
      }
    }
    const bool blank = rec.fields.size() == 1 && rec.fields[0].empty();
    if (!blank) records.push_back(std::move(rec));
  }
  return records;
}

}  // namespace csv_text

using namespace csv_text;

namespace {

std::vector<std::string> SplitList(const std::string& text, const std::string& where) {
  std::vector<std::string> items;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) items.push_back(Trim(item));
  if (!text.empty() && text.back() == ',') items.emplace_back();
  if (items.empty()) Fail(where, "must be a non-empty comma-separated list");
  for (const auto& s : items) {
    if (s.empty()) Fail(where, "empty item in the comma-separated list '" + text + "'");
  }
  return items;
}

template <typename T>
void CheckNoDuplicates(const std::vector<T>& values, const std::string& where,
                       const std::function<std::string(const T&)>& name) {
  for (size_t i = 0; i < values.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (values[i] == values[j]) Fail(where, "duplicate value " + name(values[i]));
    }
  }
}

const std::vector<std::string> kMethodNames = {"modal", "balanced", "coprime"};
const std::vector<std::string> kLyapunovNames = {"affine", "constant", "paper"};

std::string OneOf(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("'" + names[i] + "'");
  }
  return out;
}

std::string CaseLabel(int order, const std::string& method, int grid, const std::string& lyapunov) {
  return "r=" + std::to_string(order) + " " + method + " grid " + std::to_string(grid) + " " +
         lyapunov;
}

}  // namespace

// --- axes and cases ------------------------------------------------------------------------------

void SweepAxes::Validate() const {
  if (orders.empty()) Fail("--orders", "must not be empty");
  if (methods.empty()) Fail("--methods", "must not be empty");
  if (grids.empty()) Fail("--grids", "must not be empty");
  if (lyapunov.empty()) Fail("--lyapunov", "must not be empty");
  for (int r : orders) {
    if (r < 1) Fail("--orders", "must be integers ≥ 1, got " + std::to_string(r));
  }
  for (int g : grids) {
    if (g < 2) Fail("--grids", "must be integers ≥ 2, got " + std::to_string(g));
  }
  CheckNoDuplicates<int>(orders, "--orders", [](const int& v) { return std::to_string(v); });
  CheckNoDuplicates<int>(grids, "--grids", [](const int& v) { return std::to_string(v); });
  CheckNoDuplicates<model::ReductionMethod>(
      methods, "--methods", [](const model::ReductionMethod& m) { return model::ToString(m); });
  CheckNoDuplicates<LyapunovStructure>(lyapunov, "--lyapunov",
                                       [](const LyapunovStructure& s) { return ToString(s); });
}

std::string SweepCase::Label() const {
  return CaseLabel(order, model::ToString(method), grid, ToString(lyapunov));
}

JobSpec SweepCase::ApplyTo(const JobSpec& base) const {
  JobSpec job = base;
  job.design.reduction.modes_per_plane = order;  // a sweep's --orders replace "auto"
  job.design.reduction.automatic_order = false;
  job.design.reduction.method = method;
  job.design.synthesis.grid_points = grid;
  job.design.synthesis.lyapunov = lyapunov;
  job.origins["reduction.modes_per_plane"] = "command line: --orders";
  job.origins["reduction.method"] = "command line: --methods";
  job.origins["synthesis.grid_points"] = "command line: --grids";
  job.origins["synthesis.lyapunov"] = "command line: --lyapunov";
  return job;
}

std::vector<SweepCase> EnumerateSweepCases(const SweepAxes& axes) {
  axes.Validate();
  std::vector<SweepCase> cases;
  cases.reserve(axes.size());
  for (int r : axes.orders) {
    for (auto m : axes.methods) {
      for (int g : axes.grids) {
        for (auto s : axes.lyapunov) {
          SweepCase c;
          c.index = static_cast<int>(cases.size());
          c.order = r;
          c.method = m;
          c.grid = g;
          c.lyapunov = s;
          cases.push_back(c);
        }
      }
    }
  }
  return cases;
}

SweepShard ParseSweepShard(const std::string& text, const std::string& where) {
  const std::string rule = "must be i/k with integers 1 ≤ i ≤ k (1-based), got '" + text + "'";
  const auto slash = text.find('/');
  if (slash == std::string::npos) Fail(where, rule);
  long long i = 0, k = 0;
  if (!ParseLong(text.substr(0, slash), &i) || !ParseLong(text.substr(slash + 1), &k)) {
    Fail(where, rule);
  }
  if (k < 1 || i < 1 || i > k || k > 1000000) Fail(where, rule);
  SweepShard shard;
  shard.index = static_cast<int>(i);
  shard.count = static_cast<int>(k);
  return shard;
}

std::vector<SweepCase> SelectShard(const std::vector<SweepCase>& cases, const SweepShard& shard) {
  std::vector<SweepCase> out;
  for (const auto& c : cases) {
    if (shard.Contains(c.index)) out.push_back(c);
  }
  return out;
}

std::vector<int> ParseIntList(const std::string& text, const std::string& where) {
  std::vector<int> values;
  for (const auto& item : SplitList(text, where)) {
    long long v = 0;
    if (!ParseLong(item, &v) || v < -1000000 || v > 1000000) {
      Fail(where, "must be a comma-separated list of integers, got '" + item + "'");
    }
    values.push_back(static_cast<int>(v));
  }
  return values;
}

std::vector<model::ReductionMethod> ParseMethodList(const std::string& text,
                                                    const std::string& where) {
  std::vector<model::ReductionMethod> values;
  for (const auto& item : SplitList(text, where)) {
    if (std::find(kMethodNames.begin(), kMethodNames.end(), item) == kMethodNames.end()) {
      Fail(where, "must be a list of " + OneOf(kMethodNames) + ", got '" + item + "'");
    }
    values.push_back(model::ParseReductionMethod(item));
  }
  return values;
}

std::vector<LyapunovStructure> ParseLyapunovList(const std::string& text,
                                                 const std::string& where) {
  std::vector<LyapunovStructure> values;
  for (const auto& item : SplitList(text, where)) {
    if (std::find(kLyapunovNames.begin(), kLyapunovNames.end(), item) == kLyapunovNames.end()) {
      Fail(where, "must be a list of " + OneOf(kLyapunovNames) + ", got '" + item + "'");
    }
    values.push_back(ParseLyapunovStructure(item));
  }
  return values;
}

// --- rows and CSV --------------------------------------------------------------------------------

std::string SweepRow::Label() const { return CaseLabel(order, method, grid, lyapunov); }

std::string SweepRow::Key() const {
  return std::to_string(order) + "|" + method + "|" + std::to_string(grid) + "|" + lyapunov;
}

const std::vector<std::string>& SweepCsvColumns() {
  static const std::vector<std::string> columns = {
      "case",        "cases",         "order",          "method",      "grid",
      "lyapunov",    "states",        "status",         "gamma",       "gamma_lower_bound",
      "gap_percent", "lmi_min_eig",   "reduced_stable", "full_stable", "full_max_real",
      "solver",      "solver_status", "iterations",     "gamma_mode",  "rate",
      "rotor",       "seconds",       "message"};
  return columns;
}

namespace csv_text {

std::vector<std::string> RowFields(const SweepRow& r) {
  return {std::to_string(r.order),
          Quote(r.method),
          std::to_string(r.grid),
          Quote(r.lyapunov),
          Int(r.states),
          Quote(r.status),
          G17(r.gamma),
          G17(r.gamma_lower_bound),
          Exact(r.gap_percent),
          Exact(r.lmi_min_eig),
          Bool(r.reduced_stable),
          Bool(r.full_stable),
          Exact(r.full_max_real),
          Quote(r.solver),
          Quote(r.solver_status),
          Int(r.iterations),
          Quote(r.gamma_mode),
          Exact(r.rate),
          Quote(r.rotor),
          Fixed3(r.seconds),
          Quote(OneLine(r.message))};
}

}  // namespace csv_text

std::string FormatSweepCsv(const std::vector<SweepRow>& rows) {
  std::ostringstream out;
  const auto& columns = SweepCsvColumns();
  for (size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << "\n";
  for (const auto& r : rows) {
    out << r.case_index << "," << r.cases;
    for (const auto& field : RowFields(r)) out << "," << field;
    out << "\n";
  }
  return out.str();
}

std::vector<SweepRow> ParseSweepCsv(std::string_view text, const std::string& source,
                                    bool require_all) {
  const std::vector<Record> records = SplitCsv(text, source);
  if (records.empty()) Fail(source, "empty file: expected a sweep CSV header row");
  const Record& header = records[0];
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.fields.size(); ++i) {
    const std::string name = Trim(header.fields[i]);
    if (col.count(name)) {
      Fail(source + ":" + std::to_string(header.line), "duplicate column '" + name + "'");
    }
    col[name] = i;
  }
  std::vector<std::string> required = {"order", "method", "grid", "lyapunov", "status", "gamma"};
  if (require_all) required = SweepCsvColumns();
  for (const auto& name : required) {
    if (!col.count(name)) {
      Fail(source + ":" + std::to_string(header.line),
           "missing column '" + name + "'" +
               (require_all ? " (merging needs every column of a gyrosyn sweep CSV)" : ""));
    }
  }

  std::vector<SweepRow> rows;
  for (size_t k = 1; k < records.size(); ++k) {
    const Record& rec = records[k];
    const std::string at = source + ":" + std::to_string(rec.line);
    if (rec.fields.size() != header.fields.size()) {
      Fail(at, "expected " + std::to_string(header.fields.size()) +
                   " fields (as in the header), got " + std::to_string(rec.fields.size()));
    }
    auto where = [&](const std::string& name) { return at + ": column '" + name + "'"; };
    auto has = [&](const std::string& name) { return col.count(name) > 0; };
    auto text_of = [&](const std::string& name) -> std::string {
      return has(name) ? rec.fields[col.at(name)] : std::string();
    };
    auto integer = [&](const std::string& name, int fallback, bool allow_empty) -> int {
      const std::string s = Trim(text_of(name));
      if (!has(name) || (allow_empty && s.empty())) return fallback;
      long long v = 0;
      if (!ParseLong(s, &v) || v < 0 || v > 100000000) {
        Fail(where(name), "must be an integer ≥ 0, got '" + s + "'");
      }
      return static_cast<int>(v);
    };
    auto number = [&](const std::string& name) -> double {
      const std::string s = Trim(text_of(name));
      if (s.empty()) return SweepRow::kNaN;
      double v = 0.0;
      if (!ParseDouble(s, &v)) Fail(where(name), "not a number: '" + s + "'");
      return v;
    };
    auto boolean = [&](const std::string& name) -> int {
      std::string s = Trim(text_of(name));
      std::transform(s.begin(), s.end(), s.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      if (s.empty()) return -1;
      if (s == "true" || s == "1") return 1;
      if (s == "false" || s == "0") return 0;
      Fail(where(name), "must be true, false or empty, got '" + s + "'");
    };
    auto one_of = [&](const std::string& name, const std::vector<std::string>& names) {
      const std::string s = Trim(text_of(name));
      if (std::find(names.begin(), names.end(), s) == names.end()) {
        Fail(where(name), "must be one of " + OneOf(names) + ", got '" + s + "'");
      }
      return s;
    };

    SweepRow r;
    r.case_index = integer("case", static_cast<int>(k - 1), false);
    r.cases = integer("cases", 0, false);
    r.order = integer("order", 0, false);
    if (r.order < 1) Fail(where("order"), "must be an integer ≥ 1, got 0");
    r.method = one_of("method", kMethodNames);
    r.grid = integer("grid", 0, false);
    if (r.grid < 2) Fail(where("grid"), "must be an integer ≥ 2, got " + std::to_string(r.grid));
    r.lyapunov = one_of("lyapunov", kLyapunovNames);
    r.states = integer("states", -1, true);
    r.status = one_of("status", {"ok", "failed"});
    r.gamma = number("gamma");
    if (r.ok() && !std::isfinite(r.gamma)) {
      Fail(where("gamma"),
           "must be a finite number in a row with status ok, got '" + Trim(text_of("gamma")) + "'");
    }
    r.gamma_lower_bound = number("gamma_lower_bound");
    r.gap_percent = number("gap_percent");
    r.lmi_min_eig = number("lmi_min_eig");
    r.reduced_stable = boolean("reduced_stable");
    r.full_stable = boolean("full_stable");
    r.full_max_real = number("full_max_real");
    r.solver = text_of("solver");
    r.solver_status = text_of("solver_status");
    r.iterations = integer("iterations", -1, true);
    r.gamma_mode = text_of("gamma_mode");
    r.rate = number("rate");
    r.rotor = text_of("rotor");
    r.seconds = number("seconds");
    r.message = text_of("message");
    if (has("cases") && (r.case_index >= r.cases)) {
      Fail(where("case"), "must be below the column 'cases' (" + std::to_string(r.cases) +
                              "), got " + std::to_string(r.case_index));
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<SweepRow> ReadSweepCsvFile(const std::string& path, bool require_all) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot read the sweep CSV file");
  std::ostringstream s;
  s << in.rdbuf();
  return ParseSweepCsv(s.str(), path, require_all);
}

// --- merge ---------------------------------------------------------------------------------------

std::vector<SweepRow> MergeSweepParts(const std::vector<std::vector<SweepRow>>& parts,
                                      const std::vector<std::string>& sources) {
  if (parts.size() != sources.size()) {
    throw std::logic_error("MergeSweepParts: one source name per part");
  }
  const SweepRow* first = nullptr;
  std::string first_source;
  std::map<int, std::pair<const SweepRow*, std::string>> by_case;
  std::string rotor;
  for (size_t p = 0; p < parts.size(); ++p) {
    for (const SweepRow& r : parts[p]) {
      if (!first) {
        first = &r;
        first_source = sources[p];
      }
      auto differ = [&](const std::string& what, const std::string& a, const std::string& b) {
        if (a != b) {
          Fail("--merge", "incompatible parts: " + first_source + " has " + what + " " + a +
                              " but " + sources[p] + " (" + r.Label() + ") has " + b +
                              ": they are not shards of one sweep");
        }
      };
      differ("cases", std::to_string(first->cases), std::to_string(r.cases));
      differ("solver", "'" + first->solver + "'", "'" + r.solver + "'");
      differ("gamma_mode", "'" + first->gamma_mode + "'", "'" + r.gamma_mode + "'");
      differ("rate", Exact(first->rate), Exact(r.rate));
      if (rotor.empty()) rotor = r.rotor;  // failed rows of older CSVs may lack the rotor
      if (!r.rotor.empty()) differ("rotor", "'" + rotor + "'", "'" + r.rotor + "'");
      auto [it, inserted] = by_case.emplace(r.case_index, std::make_pair(&r, sources[p]));
      if (!inserted) {
        Fail("--merge", "case " + std::to_string(r.case_index) + " (" + r.Label() +
                            ") appears in both " + it->second.second + " and " + sources[p] +
                            ": overlapping shards");
      }
    }
  }
  if (!first) Fail("--merge", "the parts hold no rows");

  std::vector<SweepRow> merged;
  merged.reserve(by_case.size());
  std::vector<int> missing;
  for (int c = 0; c < first->cases; ++c) {
    auto it = by_case.find(c);
    if (it == by_case.end()) {
      missing.push_back(c);
    } else {
      merged.push_back(*it->second.first);
    }
  }
  if (!missing.empty()) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) {
      list += (i ? ", " : "") + std::to_string(missing[i]);
    }
    if (missing.size() > 10) list += ", …";
    Fail("--merge", std::to_string(missing.size()) + " of " + std::to_string(first->cases) +
                        " cases missing (case " + list + "): merge every shard of the sweep");
  }

  // The rows must be one cartesian product in case order (orders × methods × grids × structures),
  // so shards of two different sweeps with the same case count are caught too.
  auto unique_in_order = [&](auto get) {
    std::vector<decltype(get(merged[0]))> values;
    for (const auto& r : merged) {
      if (std::find(values.begin(), values.end(), get(r)) == values.end()) values.push_back(get(r));
    }
    return values;
  };
  const auto orders = unique_in_order([](const SweepRow& r) { return r.order; });
  const auto methods = unique_in_order([](const SweepRow& r) { return r.method; });
  const auto grids = unique_in_order([](const SweepRow& r) { return r.grid; });
  const auto lyap = unique_in_order([](const SweepRow& r) { return r.lyapunov; });
  const size_t product = orders.size() * methods.size() * grids.size() * lyap.size();
  if (product != merged.size()) {
    Fail("--merge", "incompatible parts: the " + std::to_string(merged.size()) +
                        " merged rows are not one product of orders, methods, grids and "
                        "structures: they are not shards of one sweep");
  }
  for (size_t c = 0; c < merged.size(); ++c) {
    size_t rest = c;
    const size_t is = rest % lyap.size();
    rest /= lyap.size();
    const size_t ig = rest % grids.size();
    rest /= grids.size();
    const size_t im = rest % methods.size();
    const size_t io = rest / methods.size();
    const SweepRow& r = merged[c];
    if (r.order != orders[io] || r.method != methods[im] || r.grid != grids[ig] ||
        r.lyapunov != lyap[is]) {
      Fail("--merge", "incompatible parts: case " + std::to_string(c) + " is " + r.Label() +
                          ", but the product of the merged orders, methods, grids and "
                          "structures puts " +
                          CaseLabel(orders[io], methods[im], grids[ig], lyap[is]) +
                          " there: they are not shards of one sweep");
    }
  }
  return merged;
}

// --- shard folders -------------------------------------------------------------------------------

std::string SweepPartPath(const std::string& dir, int shard) {
  return dir + "/part-" + std::to_string(shard) + ".csv";
}

std::string SweepPartStatusPath(const std::string& dir, int shard) {
  return dir + "/part-" + std::to_string(shard) + ".exit";
}

int SweepCollection::missing_cases() const {
  int n = 0;
  for (const auto& m : missing) n += static_cast<int>(m.cases.size());
  return n;
}

SweepCollection CollectSweepParts(const std::vector<SweepCase>& cases, int shard_count,
                                  const std::string& dir, const JobSpec& base,
                                  const std::string& rotor_name) {
  if (shard_count < 1) throw std::logic_error("CollectSweepParts: shard_count ≥ 1");
  const int total = static_cast<int>(cases.size());
  std::vector<const SweepRow*> found(cases.size(), nullptr);
  std::vector<std::vector<SweepRow>> parts(shard_count);
  std::vector<bool> have_part(shard_count, false);
  for (int shard = 1; shard <= shard_count; ++shard) {
    const std::string path = SweepPartPath(dir, shard);
    if (!std::ifstream(path)) continue;
    have_part[shard - 1] = true;
    parts[shard - 1] = ReadSweepCsvFile(path, /*require_all=*/true);
    const SweepShard in{shard, shard_count};
    for (const SweepRow& r : parts[shard - 1]) {
      const std::string where =
          path + ": case " + std::to_string(r.case_index) + " (" + r.Label() + ")";
      const std::string not_ours = ": the folder holds a part of another sweep (remove " + dir +
                                   " or use another --slurm-dir)";
      if (r.cases != total) {
        Fail(where, "the part is of a sweep of " + std::to_string(r.cases) +
                        " cases, this one has " + std::to_string(total) + not_ours);
      }
      const SweepCase& c = cases.at(r.case_index);
      if (r.order != c.order || r.method != model::ToString(c.method) || r.grid != c.grid ||
          r.lyapunov != ToString(c.lyapunov)) {
        Fail(where, "this sweep has " + c.Label() + " at that case index" + not_ours);
      }
      if (!in.Contains(r.case_index)) {
        Fail(where, "the case is not in shard " + in.ToString() + not_ours);
      }
      auto differ = [&](const std::string& what, const std::string& want, const std::string& got) {
        if (want != got) {
          Fail(where, what + " '" + got + "', this sweep has '" + want + "'" + not_ours);
        }
      };
      differ("solver", base.design.synthesis.solver, r.solver);
      differ("gamma_mode", ToString(base.design.synthesis.gamma_mode), r.gamma_mode);
      differ("rate", Exact(base.design.synthesis.rate), Exact(r.rate));
      if (!r.rotor.empty()) differ("rotor", rotor_name, r.rotor);
      if (found[r.case_index]) Fail(where, "the case appears twice in the part");
      found[r.case_index] = &r;
    }
  }

  SweepCollection out;
  for (const SweepCase& c : cases) {
    if (found[c.index]) out.rows.push_back(*found[c.index]);
  }
  for (int shard = 1; shard <= shard_count; ++shard) {
    MissingShard m;
    m.shard = shard;
    for (const SweepCase& c : cases) {
      if (SweepShard{shard, shard_count}.Contains(c.index) && !found[c.index]) m.cases.push_back(c);
    }
    if (m.cases.empty()) continue;
    if (have_part[shard - 1]) {
      m.reason = "its part " + SweepPartPath(dir, shard) + " lacks these cases";
    } else {
      std::ifstream status(SweepPartStatusPath(dir, shard));
      std::string code;
      if (status >> code) {
        m.reason = "no part file: the task exited with code " + code + " without writing it";
      } else {
        m.reason =
            "no part file: the task was cancelled, killed (time or memory limit, node failure) "
            "or has not run";
      }
    }
    out.missing.push_back(std::move(m));
  }
  return out;
}

// --- baseline ------------------------------------------------------------------------------------

BaselineComparison CompareSweepWithBaseline(const std::vector<SweepRow>& current,
                                            const std::vector<SweepRow>& baseline, double tolerance,
                                            const std::string& baseline_source,
                                            const std::vector<std::string>& ignore_missing) {
  std::map<std::string, const SweepRow*> base_by_key, current_by_key;
  for (const auto& r : baseline) {
    if (!base_by_key.emplace(r.Key(), &r).second) {
      Fail(baseline_source, "row " + r.Label() + " appears twice");
    }
  }
  for (const auto& r : current) current_by_key.emplace(r.Key(), &r);
  const std::set<std::string> ignore(ignore_missing.begin(), ignore_missing.end());

  BaselineComparison cmp;
  auto stable = [](int v) { return v < 0 ? "unknown" : v ? "stable" : "unstable"; };
  for (const auto& b : baseline) {
    auto it = current_by_key.find(b.Key());
    if (it == current_by_key.end()) {
      if (!ignore.count(b.Key())) {
        cmp.changes.push_back(b.Label() + ": in the baseline, missing in this sweep");
      }
      continue;
    }
    const SweepRow& c = *it->second;
    ++cmp.compared;
    if (b.status != c.status) {
      cmp.changes.push_back(b.Label() + ": status " + b.status + " → " + c.status +
                            (c.message.empty() ? "" : " (" + OneLine(c.message) + ")"));
      continue;
    }
    if (b.ok() && c.ok()) {
      const double scale = std::abs(b.gamma);
      const double diff = std::abs(c.gamma - b.gamma);
      const double rel = scale > 0.0 ? diff / scale : diff;
      if (!(rel <= tolerance)) {
        char buf[160];
        std::snprintf(buf, sizeof buf, " (relative change %.3g > tolerance %.3g)", rel, tolerance);
        cmp.changes.push_back(b.Label() + ": γ " + Short(b.gamma) + " → " + Short(c.gamma) + buf);
      }
      if (b.full_stable >= 0 && c.full_stable >= 0 && b.full_stable != c.full_stable) {
        cmp.changes.push_back(b.Label() + ": full-model closed loop " + stable(b.full_stable) +
                              " → " + stable(c.full_stable));
      }
    }
  }
  for (const auto& c : current) {
    if (!base_by_key.count(c.Key())) {
      cmp.changes.push_back(c.Label() + ": in this sweep, missing in the baseline");
    }
  }
  return cmp;
}

// --- running -------------------------------------------------------------------------------------

namespace csv_text {

SweepRow RowForJob(const JobSpec& job) {
  SweepRow r;
  r.order = job.design.reduction.modes_per_plane;
  r.method = model::ToString(job.design.reduction.method);
  r.grid = job.design.synthesis.grid_points;
  r.lyapunov = ToString(job.design.synthesis.lyapunov);
  r.status = "failed";
  r.solver = job.design.synthesis.solver;
  r.gamma_mode = ToString(job.design.synthesis.gamma_mode);
  r.rate = job.design.synthesis.rate;
  return r;
}

void FillFromOutcome(const SynthesisJobOutcome& out, SweepRow* r) {
  r->rotor = out.rotor_spec.name;
  if (out.plant.states() > 0) r->states = out.plant.states();
  const auto& s = out.synthesis.solver;
  if (!s.backend.empty()) {
    r->solver_status = solvers::ToString(s.status);
    r->iterations = s.iterations;
  }
  if (!out.ok()) {
    r->message = OneLine(out.status.message().empty() ? "failed" : out.status.message());
    return;
  }
  r->status = "ok";
  r->gamma = out.table.gamma;
  r->gamma_lower_bound = out.table.gamma_lower_bound;
  r->gap_percent = 100.0 * RelativeGap(out.table.gamma, out.table.gamma_lower_bound);
  r->iterations = out.table.solver.total_iterations;
  const VerificationReport& v = out.verification;
  r->lmi_min_eig = v.lmi_min_eig;
  r->reduced_stable = v.reduced_stable ? 1 : 0;
  if (v.full_checked) {
    r->full_stable = v.full_stable ? 1 : 0;
    r->full_max_real = v.full_max_real;
  }
}

}  // namespace csv_text

std::vector<SweepRow> RunSweep(const JobSpec& base, const std::vector<SweepCase>& cases,
                               int total_cases, const SweepOptions& options) {
  std::vector<SweepRow> rows(cases.size());
  int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min<int>(threads, static_cast<int>(cases.size())));
  std::atomic<size_t> next{0};
  std::mutex done_mutex;
  int finished = 0;
  const int total = static_cast<int>(cases.size());
  // The rotor column of a case that failed before its rotor was loaded (e.g. 'paper' on a
  // balanced plant), so that every row of one sweep names the same rotor.
  std::string rotor_name;
  try {
    rotor_name = model::LoadRotorSpecOrDefault(base.rotor).name;
  } catch (const std::exception&) {
    // A rotor that cannot be loaded fails every case with its own message.
  }

  auto worker = [&]() {
    for (size_t k = next++; k < cases.size(); k = next++) {
      const SweepCase& c = cases[k];
      const JobSpec job = c.ApplyTo(base);
      SweepRow row = RowForJob(job);
      row.case_index = c.index;
      row.cases = total_cases;
      const auto start = std::chrono::steady_clock::now();
      if (options.cancel && options.cancel->load()) {
        row.message = "cancelled";
      } else {
        try {
          SynthesisJobOptions jo;
          jo.cancel = options.cancel;
          jo.deployment_checks = false;  // a sweep compares γ and verdicts (docs/sweeps.md)
          const SynthesisJobOutcome out = RunSynthesisJob(job, jo);
          FillFromOutcome(out, &row);
        } catch (const std::exception& e) {
          row.message = OneLine(e.what());
        } catch (...) {
          row.message = "unknown exception";
        }
      }
      row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (row.rotor.empty()) row.rotor = rotor_name;
      rows[k] = std::move(row);
      std::lock_guard<std::mutex> lock(done_mutex);
      ++finished;
      if (options.on_case_done) {
        try {
          options.on_case_done(rows[k], finished, total);
        } catch (...) {
          // A progress printer must not take the sweep down.
        }
      }
    }
  };
  if (threads == 1) {
    worker();
  } else {
    model::UseSingleThreadedBlas();
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  return rows;
}

// --- plot ----------------------------------------------------------------------------------------

std::string SweepGnuplotScript(const std::vector<SweepRow>& rows, const std::string& title) {
  // One series per (method, grid, structure), points sorted by order.
  std::vector<std::string> series;
  std::map<std::string, std::vector<const SweepRow*>> points;
  std::set<int> grids;
  std::set<std::string> structures;
  for (const auto& r : rows) {
    grids.insert(r.grid);
    structures.insert(r.lyapunov);
  }
  for (const auto& r : rows) {
    if (!r.ok()) continue;
    std::string name = r.method;
    if (grids.size() > 1) name += " grid " + std::to_string(r.grid);
    if (structures.size() > 1 || r.lyapunov != "affine") name += " " + r.lyapunov;
    if (!points.count(name)) series.push_back(name);
    points[name].push_back(&r);
  }
  std::ostringstream gp;
  auto escape = [](std::string s) {
    std::string out;
    for (char c : s) {
      if (c == '\'')
        out += "''";
      else if (c == '_')
        out += "\\_";
      else
        out += c;
    }
    return out;
  };
  gp << "set title '" << escape(title) << "'\n"
     << "set xlabel 'modes per plane r'\nset ylabel 'γ (solid) and pointwise-LQR lower bound "
        "(dashed)'\n"
     << "set key outside right\nset grid\nset xtics 1\n";
  int rmin = 1 << 30, rmax = 0;
  for (const auto& r : rows) {
    rmin = std::min(rmin, r.order);
    rmax = std::max(rmax, r.order);
  }
  if (rmax > 0) gp << "set xrange [" << rmin - 0.3 << ":" << rmax + 0.3 << "]\n";
  if (series.empty()) {
    gp << "set label 'no successful case' at graph 0.4, 0.5\nplot [0:1] [0:1] NaN notitle\n";
    return gp.str();
  }
  for (size_t s = 0; s < series.size(); ++s) {
    auto pts = points[series[s]];
    std::stable_sort(pts.begin(), pts.end(),
                     [](const SweepRow* a, const SweepRow* b) { return a->order < b->order; });
    gp << "$s" << s << " << EOD\n";
    for (const SweepRow* p : pts) {
      gp << p->order << " " << G17(p->gamma) << " "
         << (std::isnan(p->gamma_lower_bound) ? "NaN" : G17(p->gamma_lower_bound)) << "\n";
    }
    gp << "EOD\n";
  }
  // Cases whose full-model closed loop is unstable (spillover) get a black cross.
  std::ostringstream unstable;
  for (const auto& r : rows) {
    if (r.ok() && r.full_stable == 0) unstable << r.order << " " << G17(r.gamma) << "\n";
  }
  const bool any_unstable = !unstable.str().empty();
  if (any_unstable) gp << "$unstable << EOD\n" << unstable.str() << "EOD\n";
  gp << "plot ";
  for (size_t s = 0; s < series.size(); ++s) {
    const int color = static_cast<int>(s % 8) + 1;
    gp << (s ? ", \\\n     " : "") << "$s" << s << " using 1:2 with linespoints lw 2 pt 7 lc "
       << color << " title '" << escape(series[s]) << "', $s" << s
       << " using 1:3 with linespoints lw 1 dt 2 pt 6 lc " << color << " title '"
       << escape(series[s]) << " bound'";
  }
  if (any_unstable) {
    gp << ", \\\n     $unstable using 1:2 with points pt 2 ps 2.5 lw 2 lc rgb 'black' title "
          "'full model unstable'";
  }
  gp << "\n";
  return gp.str();
}

}  // namespace gyrosyn::synthesis
