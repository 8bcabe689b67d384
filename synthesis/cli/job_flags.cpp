#include "job_flags.h"

#include <cassert>
#include <stdexcept>

namespace gyrosyn::cli {
namespace {

const synthesis::JobKeyInfo& KeyInfo(const std::string& key) {
  for (const auto& info : synthesis::JobKeys()) {
    if (info.key == key) return info;
  }
  throw std::logic_error("JobFlags: '" + key + "' is not a job key");
}

}  // namespace

JobFlags& JobFlags::AddJobFile(CLI::App& sub) {
  sub.add_option("--job", job_file_,
                 "Job file (TOML, or JSON with the same keys; docs/formats.md); flags override it");
  return *this;
}

JobFlags& JobFlags::Add(CLI::App& sub, const std::string& key, const std::string& flag,
                        const std::string& help) {
  const synthesis::JobKeyInfo& info = KeyInfo(key);
  auto f = std::make_unique<Flag>();
  f->key = key;
  f->flag = flag.empty() ? info.flag : flag;
  assert(!f->flag.empty() && "JobFlags: the key has no flag; name one");
  const std::string text = help.empty() ? info.help : help;
  f->boolean = key == "synthesis.certify";
  if (f->boolean) {
    f->option = sub.add_flag(f->flag, f->value, text);
  } else {
    f->option = sub.add_option(f->flag, f->text, text);
  }
  flags_.push_back(std::move(f));
  return *this;
}

JobFlags& JobFlags::AddKeys(CLI::App& sub, const std::vector<std::string>& keys) {
  for (const auto& key : keys) Add(sub, key);
  return *this;
}

synthesis::JobSpec JobFlags::Load() const {
  synthesis::JobSpec job = synthesis::LoadJobFileOrDefault(job_file_);
  std::vector<synthesis::JobOverride> overrides;
  for (const auto& f : flags_) {
    if (f->option->count() == 0) continue;
    overrides.push_back({f->key, f->boolean ? (f->value ? "true" : "false") : f->text, f->flag});
  }
  synthesis::ApplyOverrides(overrides, &job);
  return job;
}

bool JobFlags::Given(const std::string& key) const {
  for (const auto& f : flags_) {
    if (f->key == key) return f->option->count() > 0;
  }
  return false;
}

void AddOutputDir(CLI::App& sub, std::string* dir, const std::string& what) {
  sub.add_option("--out", *dir, "Output folder for " + what)->capture_default_str();
}

}  // namespace gyrosyn::cli
