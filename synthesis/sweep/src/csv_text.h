// Text helpers shared by the sweep and batch CSVs (private to gyrosyn::sweep): number formats,
// CSV quoting and splitting, and the row of one synthesis job.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "gyrosyn/jobs/job.h"
#include "gyrosyn/jobs/synthesis_job.h"
#include "gyrosyn/sweep/sweep.h"

namespace gyrosyn::synthesis::csv_text {

[[noreturn]] void Fail(const std::string& where, const std::string& rule);
std::string Trim(const std::string& s);
bool ParseLong(const std::string& s, long long* value);
bool ParseDouble(const std::string& s, double* value);

/// "%.17g"; NaN → "".
std::string G17(double x);
/// Shortest "%.{15,16,17}g" that reads back as the same double; NaN → "".
std::string Exact(double x);
/// "%.3f"; NaN → "".
std::string Fixed3(double x);
/// "%.10g" (messages).
std::string Short(double x);
/// −1 → "".
std::string Int(int v);
/// 1 → "true", 0 → "false", −1 → "".
std::string Bool(int v);
/// CSV-quoted when it holds , " or a line break.
std::string Quote(const std::string& s);
/// Line breaks become "; ".
std::string OneLine(const std::string& s);

/// One CSV record and the 1-based line it starts on.
struct Record {
  int line = 0;
  std::vector<std::string> fields;
};
/// RFC 4180 records (quoted fields, "" escapes, CRLF or LF); blank lines skipped. Bad quoting
/// throws std::invalid_argument "SOURCE:LINE: …".
std::vector<Record> SplitCsv(std::string_view text, const std::string& source);

/// The fields of a row after its leading identification columns (case,cases in a sweep CSV;
/// task,tasks,name in a batch CSV): order … message, formatted as in SweepCsvColumns().
std::vector<std::string> RowFields(const SweepRow& r);

/// A failed row for `job` (order, method, grid, structure, solver, γ mode and rate from the job).
SweepRow RowForJob(const JobSpec& job);
/// Fills status, γ, bounds, checks and solver figures from an outcome.
void FillFromOutcome(const SynthesisJobOutcome& out, SweepRow* r);

}  // namespace gyrosyn::synthesis::csv_text
