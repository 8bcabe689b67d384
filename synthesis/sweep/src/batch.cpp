#include "gyrosyn/sweep/batch.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "csv_text.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/jobs/synthesis_job.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::synthesis {

namespace fs = std::filesystem;
using namespace csv_text;

namespace {

bool IsJobFile(const fs::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".toml" || ext == ".json";
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot read the file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::vector<BatchJob> ListBatchJobs(const std::vector<std::string>& inputs) {
  if (inputs.empty()) Fail("command line", "name at least one job file or folder of job files");
  std::vector<BatchJob> jobs;
  std::map<std::string, std::string> by_name;
  auto add = [&](const fs::path& file) {
    BatchJob job;
    job.name = file.stem().string();
    job.path = fs::absolute(file).lexically_normal().string();
    auto [it, inserted] = by_name.emplace(job.name, job.path);
    if (!inserted) {
      Fail(job.path, "two jobs are named '" + job.name + "' (" + it->second + " and this one): " +
                         "a job's name is its file name without extension and names its "
                         "result folder, so it must be unique in the batch");
    }
    jobs.push_back(std::move(job));
  };
  for (const std::string& input : inputs) {
    std::error_code ec;
    const fs::file_status st = fs::status(input, ec);
    if (ec || !fs::exists(st)) Fail(input, "no such job file or folder");
    if (fs::is_directory(st)) {
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(input)) {
        if (entry.is_regular_file() && IsJobFile(entry.path())) files.push_back(entry.path());
      }
      if (files.empty()) Fail(input, "the folder holds no job files (*.toml, *.json)");
      std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
        return a.filename().string() < b.filename().string();
      });
      for (const auto& f : files) add(f);
    } else {
      add(input);
    }
  }
  return jobs;
}

const std::vector<std::string>& BatchCsvColumns() {
  static const std::vector<std::string> columns = [] {
    std::vector<std::string> c = {"task", "tasks", "name"};
    for (const auto& name : SweepCsvColumns()) {
      if (name != "case" && name != "cases") c.push_back(name);
    }
    return c;
  }();
  return columns;
}

std::string FormatBatchCsv(const std::vector<BatchRow>& rows) {
  std::ostringstream out;
  const auto& columns = BatchCsvColumns();
  for (size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << "\n";
  for (const auto& r : rows) {
    out << r.task << "," << r.tasks << "," << Quote(r.name);
    for (const auto& field : RowFields(r.result)) out << "," << field;
    out << "\n";
  }
  return out.str();
}

std::vector<BatchRow> ParseBatchCsv(const std::string& text, const std::string& source) {
  const std::vector<Record> records = SplitCsv(text, source);
  if (records.empty()) Fail(source, "empty file: expected a batch CSV header row");
  const Record& header = records[0];
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.fields.size(); ++i) col[Trim(header.fields[i])] = i;
  for (const auto& name : BatchCsvColumns()) {
    if (!col.count(name)) {
      Fail(source + ":" + std::to_string(header.line),
           "missing column '" + name + "' (a gyrosyn batch CSV has every column)");
    }
  }
  // The sweep reader parses the shared columns (and ignores task, tasks, name).
  const std::vector<SweepRow> results = ParseSweepCsv(text, source);
  std::vector<BatchRow> rows;
  for (size_t k = 1; k < records.size(); ++k) {
    const Record& rec = records[k];
    const std::string at = source + ":" + std::to_string(rec.line);
    BatchRow row;
    for (const char* name : {"task", "tasks"}) {
      const std::string s = Trim(rec.fields.at(col.at(name)));
      long long v = 0;
      if (!ParseLong(s, &v) || v < 1 || v > 100000000) {
        Fail(at + ": column '" + name + "'", "must be an integer ≥ 1, got '" + s + "'");
      }
      (std::string(name) == "task" ? row.task : row.tasks) = static_cast<int>(v);
    }
    if (row.task > row.tasks) {
      Fail(at + ": column 'task'", "must not exceed the column 'tasks' (" +
                                       std::to_string(row.tasks) + "), got " +
                                       std::to_string(row.task));
    }
    row.name = rec.fields.at(col.at("name"));
    if (row.name.empty()) Fail(at + ": column 'name'", "must not be empty");
    row.result = results.at(k - 1);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string BatchJobDir(const std::string& out_dir, const BatchJob& job) {
  return (fs::path(out_dir) / job.name).string();
}

std::string BatchResultPath(const std::string& out_dir, const BatchJob& job) {
  return (fs::path(out_dir) / job.name / "result.csv").string();
}

std::string BatchTaskStatusPath(const std::string& status_dir, int task) {
  return (fs::path(status_dir) / ("task-" + std::to_string(task) + ".exit")).string();
}

BatchRow RunBatchJob(const std::vector<BatchJob>& jobs, int task, const std::string& out_dir) {
  if (task < 1 || task > static_cast<int>(jobs.size())) {
    throw std::logic_error("RunBatchJob: task out of range");
  }
  const BatchJob& job = jobs[task - 1];
  JobSpec spec = LoadJobFile(job.path);  // bad input → std::invalid_argument

  const std::string dir = BatchJobDir(out_dir, job);
  EnsureDirectory(dir);
  // Results of an earlier run of this job must not survive a failure of this one.
  for (const char* stale :
       {"result.csv", "gains.json", "gains.mat", "gains.csv", "gains.h", "verification.png"}) {
    std::error_code ec;
    fs::remove(fs::path(dir) / stale, ec);
  }
  JobSpec as_run = spec;
  if (!as_run.rotor.empty()) as_run.rotor = fs::absolute(as_run.rotor).lexically_normal().string();
  WriteFileAtomic((fs::path(dir) / "job.toml").string(), as_run.ToToml());

  BatchRow row;
  row.task = task;
  row.tasks = static_cast<int>(jobs.size());
  row.name = job.name;
  row.result = RowForJob(spec);
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  try {
    const SynthesisJobOutcome out = RunSynthesisJob(spec);
    FillFromOutcome(out, &row.result);
    row.result.seconds = seconds();
    if (out.ok()) {
      try {
        WriteSynthesisJobFiles(out, dir);  // a missing plot is only a warning
      } catch (const std::exception& e) {
        row.result.status = "failed";
        row.result.message = OneLine(std::string("writing the gains files: ") + e.what());
      }
    }
  } catch (const std::exception& e) {
    row.result.message = OneLine(e.what());
    row.result.seconds = seconds();
  }
  if (row.result.rotor.empty()) {
    try {
      row.result.rotor = model::LoadRotorSpecOrDefault(spec.rotor).name;
    } catch (const std::exception&) {
      // The message already says why the rotor could not be loaded.
    }
  }
  WriteFileAtomic(BatchResultPath(out_dir, job), FormatBatchCsv({row}));
  return row;
}

BatchCollection CollectBatchResults(const std::vector<BatchJob>& jobs, const std::string& out_dir,
                                    const std::string& status_dir) {
  BatchCollection out;
  const int tasks = static_cast<int>(jobs.size());
  for (int task = 1; task <= tasks; ++task) {
    const BatchJob& job = jobs[task - 1];
    const std::string path = BatchResultPath(out_dir, job);
    if (!std::ifstream(path)) {
      MissingTask m;
      m.task = task;
      m.name = job.name;
      std::ifstream status(status_dir.empty() ? "" : BatchTaskStatusPath(status_dir, task));
      std::string code;
      if (status >> code) {
        m.reason = "no result: the task exited with code " + code + " without writing one";
      } else {
        m.reason =
            "no result: the task was cancelled, killed (time or memory limit, node failure) or "
            "has not run";
      }
      out.missing.push_back(std::move(m));
      continue;
    }
    std::vector<BatchRow> rows = ParseBatchCsv(ReadText(path), path);
    const std::string not_ours = ": the folder holds a result of another batch (remove " +
                                 BatchJobDir(out_dir, job) + " or use another --out)";
    if (rows.size() != 1) {
      Fail(path, "expected the one row of job '" + job.name + "', got " +
                     std::to_string(rows.size()) + not_ours);
    }
    const BatchRow& r = rows[0];
    if (r.task != task || r.tasks != tasks || r.name != job.name) {
      Fail(path, "holds task " + std::to_string(r.task) + " of " + std::to_string(r.tasks) + " '" +
                     r.name + "', this batch has task " + std::to_string(task) + " of " +
                     std::to_string(tasks) + " '" + job.name + "'" + not_ours);
    }
    out.rows.push_back(r);
  }
  return out;
}

}  // namespace gyrosyn::synthesis
