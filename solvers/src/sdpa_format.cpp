// SDPA sparse format reader and writer.
//
// Reader rules (every violation throws std::invalid_argument "<name>:<line>: <rule>"):
//  - lines starting with '"' or '*' before the first data line are comments; blank lines are
//    skipped anywhere;
//  - line 1: m (first token; the rest of the line is ignored, e.g. "21 =mdim"),
//    line 2: nblocks (same), line 3: exactly nblocks non-zero block sizes, line 4: exactly m
//    objective values; on lines 3 and 4 the characters `{ } , ( ) =` are separators and text
//    after the numbers (e.g. "= bLOCKsTRUCT") is ignored;
//  - entry lines: exactly five fields "matno blkno i j value", matno ∈ [0, m] (0 = F0), blkno ∈
//    [1, nblocks], i, j ∈ [1, |dim|] (1-based; either triangle, mirrored), i == j in diagonal
//    blocks, value finite;
//  - DUPLICATES ARE REJECTED: an entry (matno, blkno, i, j) given twice — also as (j, i), which
//    would otherwise double an off-diagonal value — is an error naming both lines;
//  - sizes: m ≤ 10^7, nblocks ≤ 10^6, |block size| ≤ 10^5, Σ|block size| ≤ 10^7, and the sparse
//    matrices to be allocated (Σ (dim + 1) over F0 and every (matno, block) pair present) must
//    stay below 10^8 indices. Containers only grow with tokens actually read, so a header that
//    claims huge counts cannot allocate anything before the data proves them.
// The F0 entries are stored as given: F(x) = Σ x_i F_i − F0 in both SDPA and SdpProblem.
#include "gyrosyn/solvers/sdpa_format.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace gyrosyn::solvers {
namespace {

constexpr long long kMaxVars = 10'000'000;
constexpr long long kMaxBlocks = 1'000'000;
constexpr long long kMaxBlockDim = 100'000;
constexpr long long kMaxTotalDim = 10'000'000;
constexpr long long kMaxSparseIndices = 100'000'000;
constexpr std::streamoff kMaxFileBytes = std::streamoff(4) << 30;

class Lines {
 public:
  Lines(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  /// Next line (without '\n' and a trailing '\r'); false at the end of the text.
  bool Next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string::npos) end = text_.size();
    std::string_view view(text_.data() + pos_, end - pos_);
    if (!view.empty() && view.back() == '\r') view.remove_suffix(1);
    pos_ = end + 1;
    ++number_;
    *line = view;
    return true;
  }
  int number() const { return number_; }

  [[noreturn]] void Fail(const std::string& rule) const { FailAt(std::max(number_, 1), rule); }
  [[noreturn]] void FailAt(int line, const std::string& rule) const {
    throw std::invalid_argument(name_ + ":" + std::to_string(line) + ": " + rule);
  }

 private:
  const std::string& text_;
  const std::string& name_;
  size_t pos_ = 0;
  int number_ = 0;
};

bool IsSpace(char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\v' || ch == '\f'; }
bool IsPunctuation(char ch) {
  return ch == '{' || ch == '}' || ch == ',' || ch == '(' || ch == ')' || ch == '=';
}

/// Splits on whitespace (and on the SDPA punctuation if `punctuation`).
std::vector<std::string_view> Tokens(std::string_view line, bool punctuation) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (IsSpace(line[i]) || (punctuation && IsPunctuation(line[i])))) ++i;
    const size_t start = i;
    while (i < line.size() && !IsSpace(line[i]) && !(punctuation && IsPunctuation(line[i]))) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

bool IsBlank(std::string_view line) { return std::all_of(line.begin(), line.end(), IsSpace); }

std::string Quote(std::string_view token) {
  constexpr size_t kShown = 40;
  std::string shown;
  for (char ch : token.substr(0, kShown)) {
    shown += (ch >= 32 && ch < 127) ? ch : '?';
  }
  if (token.size() > kShown) shown += "...";
  return "'" + shown + "'";
}

bool ParseInteger(std::string_view token, long long* value) {
  if (token.empty() || token.size() > 30) return false;
  const std::string copy(token);
  errno = 0;
  char* end = nullptr;
  const long long parsed = std::strtoll(copy.c_str(), &end, 10);
  if (errno == ERANGE || end != copy.c_str() + copy.size()) return false;
  *value = parsed;
  return true;
}

bool ParseReal(std::string_view token, double* value) {
  if (token.empty() || token.size() > 400) return false;
  const std::string copy(token);
  char* end = nullptr;
  const double parsed = std::strtod(copy.c_str(), &end);
  if (end != copy.c_str() + copy.size()) return false;
  *value = parsed;
  return true;
}

/// Next non-blank line of the header, or a "truncated" error naming what was expected.
std::string_view HeaderLine(Lines& lines, const char* what) {
  std::string_view line;
  while (lines.Next(&line)) {
    if (!IsBlank(line)) return line;
  }
  lines.Fail(std::string("unexpected end of file: expected ") + what);
}

long long HeaderCount(Lines& lines, const char* what, long long max) {
  const std::string_view line = HeaderLine(lines, what);
  const auto tokens = Tokens(line, /*punctuation=*/true);
  long long value = 0;
  if (tokens.empty() || !ParseInteger(tokens[0], &value)) {
    lines.Fail(std::string("expected ") + what + " (an integer), got " +
               Quote(tokens.empty() ? line : tokens[0]));
  }
  if (value < 1) lines.Fail(std::string(what) + " = " + std::to_string(value) + " must be >= 1");
  if (value > max) {
    lines.Fail(std::string(what) + " = " + std::to_string(value) + " exceeds the limit " +
               std::to_string(max));
  }
  return value;
}

struct RawEntry {
  int block;  // 0-based
  int mat;    // 0 = F0, k = F_k (1-based variable)
  int r, c;   // 0-based, r ≤ c
  int line;
  double value;
};

}  // namespace

SdpProblem ParseSdpa(const std::string& text, const std::string& name) {
  Lines lines(text, name);
  std::string_view line;

  // Comments: only before the first data line.
  std::string_view first;
  for (;;) {
    if (!lines.Next(&first)) lines.Fail("unexpected end of file: expected m (number of variables)");
    if (IsBlank(first)) continue;
    if (first.front() == '"' || first.front() == '*') continue;
    break;
  }
  long long m = 0;
  {
    const auto tokens = Tokens(first, /*punctuation=*/true);
    if (tokens.empty() || !ParseInteger(tokens[0], &m)) {
      lines.Fail("expected m (number of variables, an integer), got " +
                 Quote(tokens.empty() ? first : tokens[0]));
    }
    if (m < 1) lines.Fail("m = " + std::to_string(m) + " must be >= 1");
    if (m > kMaxVars) {
      lines.Fail("m = " + std::to_string(m) + " exceeds the limit " + std::to_string(kMaxVars));
    }
  }
  const long long nblocks = HeaderCount(lines, "nblocks (number of blocks)", kMaxBlocks);

  // Block structure.
  std::vector<int> dims;
  std::vector<bool> diagonal;
  {
    const std::string_view block_line = HeaderLine(lines, "the block structure");
    const auto tokens = Tokens(block_line, /*punctuation=*/true);
    long long total = 0;
    size_t k = 0;
    for (; k < tokens.size(); ++k) {
      long long size = 0;
      if (!ParseInteger(tokens[k], &size)) break;  // trailing text, e.g. "= bLOCKsTRUCT"
      if (static_cast<long long>(dims.size()) == nblocks) {
        lines.Fail("block structure lists more than nblocks = " + std::to_string(nblocks) +
                   " sizes");
      }
      if (size == 0) lines.Fail("block " + std::to_string(dims.size() + 1) + " has size 0");
      if (std::llabs(size) > kMaxBlockDim) {
        lines.Fail("block " + std::to_string(dims.size() + 1) + " size " + std::to_string(size) +
                   " exceeds the limit " + std::to_string(kMaxBlockDim));
      }
      total += std::llabs(size);
      if (total > kMaxTotalDim) {
        lines.Fail("total block dimension exceeds the limit " + std::to_string(kMaxTotalDim));
      }
      dims.push_back(static_cast<int>(std::llabs(size)));
      diagonal.push_back(size < 0);
    }
    if (k < tokens.size()) {
      // Only text may follow the sizes, not malformed numbers.
      double ignored = 0.0;
      if (ParseReal(tokens[k], &ignored) ||
          std::isdigit(static_cast<unsigned char>(tokens[k][0])) || tokens[k][0] == '-' ||
          tokens[k][0] == '+') {
        lines.Fail("block size " + Quote(tokens[k]) + " is not an integer");
      }
    }
    if (static_cast<long long>(dims.size()) != nblocks) {
      lines.Fail("block structure lists " + std::to_string(dims.size()) +
                 " sizes, expected nblocks = " + std::to_string(nblocks));
    }
  }

  // Objective.
  std::vector<double> c;
  {
    const std::string_view c_line = HeaderLine(lines, "the objective vector c");
    const auto tokens = Tokens(c_line, /*punctuation=*/true);
    size_t k = 0;
    for (; k < tokens.size(); ++k) {
      double value = 0.0;
      if (!ParseReal(tokens[k], &value)) break;
      if (!std::isfinite(value)) {
        lines.Fail("objective value c(" + std::to_string(c.size() + 1) + ") = " + Quote(tokens[k]) +
                   " is not finite");
      }
      if (static_cast<long long>(c.size()) == m) {
        lines.Fail("objective line has more than m = " + std::to_string(m) + " values");
      }
      c.push_back(value);
    }
    if (k < tokens.size()) {
      const char ch = tokens[k][0];
      if (std::isdigit(static_cast<unsigned char>(ch)) || ch == '-' || ch == '+' || ch == '.') {
        lines.Fail("objective value " + Quote(tokens[k]) + " is not a number");
      }
    }
    if (static_cast<long long>(c.size()) != m) {
      lines.Fail("objective line has " + std::to_string(c.size()) +
                 " values, expected m = " + std::to_string(m));
    }
  }

  // Entries.
  std::vector<RawEntry> entries;
  while (lines.Next(&line)) {
    if (IsBlank(line)) continue;
    const auto tokens = Tokens(line, /*punctuation=*/false);
    if (tokens.size() != 5) {
      lines.Fail("expected 5 fields \"matno blkno i j value\", got " +
                 std::to_string(tokens.size()) + (tokens.size() < 5 ? " (truncated line?)" : ""));
    }
    long long mat = 0, blk = 0, i = 0, j = 0;
    if (!ParseInteger(tokens[0], &mat)) {
      lines.Fail("matrix number " + Quote(tokens[0]) + " is not an integer");
    }
    if (mat < 0 || mat > m) {
      lines.Fail("matrix number " + std::to_string(mat) +
                 " out of range [0, m = " + std::to_string(m) + "]");
    }
    if (!ParseInteger(tokens[1], &blk)) {
      lines.Fail("block number " + Quote(tokens[1]) + " is not an integer");
    }
    if (blk < 1 || blk > nblocks) {
      lines.Fail("block number " + std::to_string(blk) +
                 " out of range [1, nblocks = " + std::to_string(nblocks) + "]");
    }
    const int dim = dims[blk - 1];
    if (!ParseInteger(tokens[2], &i))
      lines.Fail("row index " + Quote(tokens[2]) + " is not an integer");
    if (!ParseInteger(tokens[3], &j)) {
      lines.Fail("column index " + Quote(tokens[3]) + " is not an integer");
    }
    if (i < 1 || i > dim || j < 1 || j > dim) {
      lines.Fail("index (" + std::to_string(i) + ", " + std::to_string(j) +
                 ") out of range for block " + std::to_string(blk) + " of size " +
                 std::to_string(dim));
    }
    if (diagonal[blk - 1] && i != j) {
      lines.Fail("off-diagonal entry (" + std::to_string(i) + ", " + std::to_string(j) +
                 ") in diagonal block " + std::to_string(blk));
    }
    double value = 0.0;
    if (!ParseReal(tokens[4], &value)) lines.Fail("value " + Quote(tokens[4]) + " is not a number");
    if (!std::isfinite(value)) lines.Fail("value " + Quote(tokens[4]) + " is not finite");
    entries.push_back({static_cast<int>(blk - 1), static_cast<int>(mat),
                       static_cast<int>(std::min(i, j) - 1), static_cast<int>(std::max(i, j) - 1),
                       lines.number(), value});
  }

  // Sort by (block, matrix, r, c, line); reject duplicates; bound the allocation.
  std::sort(entries.begin(), entries.end(), [](const RawEntry& a, const RawEntry& b) {
    if (a.block != b.block) return a.block < b.block;
    if (a.mat != b.mat) return a.mat < b.mat;
    if (a.r != b.r) return a.r < b.r;
    if (a.c != b.c) return a.c < b.c;
    return a.line < b.line;
  });
  long long sparse_indices = 0;
  for (int dim : dims) sparse_indices += dim + 1;  // F0 of every block
  for (size_t k = 0; k < entries.size(); ++k) {
    const RawEntry& e = entries[k];
    if (k == 0) continue;
    const RawEntry& p = entries[k - 1];
    if (p.block == e.block && p.mat == e.mat && p.r == e.r && p.c == e.c) {
      lines.FailAt(e.line, "duplicate entry (" + std::to_string(e.r + 1) + ", " +
                               std::to_string(e.c + 1) + ") of matrix " + std::to_string(e.mat) +
                               " in block " + std::to_string(e.block + 1) +
                               " (first given on line " + std::to_string(p.line) +
                               "; duplicates are not summed)");
    }
  }
  for (size_t k = 0; k < entries.size(); ++k) {
    const RawEntry& e = entries[k];
    const bool new_matrix =
        k == 0 || entries[k - 1].block != e.block || entries[k - 1].mat != e.mat;
    if (new_matrix && e.mat > 0) {
      sparse_indices += dims[e.block] + 1;
      if (sparse_indices > kMaxSparseIndices) {
        lines.FailAt(e.line, "the coefficient matrices would need more than " +
                                 std::to_string(kMaxSparseIndices) +
                                 " sparse indices (too many large blocks)");
      }
    }
  }

  SdpProblem problem;
  problem.name = name;
  problem.c = Eigen::Map<const Eigen::VectorXd>(c.data(), static_cast<Eigen::Index>(c.size()));
  problem.blocks.resize(dims.size());
  for (size_t j = 0; j < dims.size(); ++j) {
    problem.blocks[j].dim = dims[j];
    problem.blocks[j].diagonal = diagonal[j];
    problem.blocks[j].F0.resize(dims[j], dims[j]);
  }
  std::vector<Eigen::Triplet<double>> triplets;
  size_t k = 0;
  while (k < entries.size()) {
    size_t end = k;
    triplets.clear();
    while (end < entries.size() && entries[end].block == entries[k].block &&
           entries[end].mat == entries[k].mat) {
      const RawEntry& e = entries[end];
      if (e.value != 0.0) {
        triplets.emplace_back(e.r, e.c, e.value);
        if (e.r != e.c) triplets.emplace_back(e.c, e.r, e.value);
      }
      ++end;
    }
    SdpBlock& block = problem.blocks[entries[k].block];
    if (!triplets.empty()) {
      Eigen::SparseMatrix<double> a(block.dim, block.dim);
      a.setFromTriplets(triplets.begin(), triplets.end());
      a.makeCompressed();
      if (entries[k].mat == 0) {
        block.F0 = std::move(a);
      } else {
        block.vars.push_back(entries[k].mat - 1);
        block.F.push_back(std::move(a));
      }
    }
    k = end;
  }
  return problem;
}

SdpProblem ReadSdpaFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot open the SDPA file");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw std::invalid_argument(path + ": cannot read the SDPA file");
  if (size > kMaxFileBytes) {
    throw std::invalid_argument(path + ": file of " + std::to_string(size) +
                                " bytes exceeds the 4 GiB limit");
  }
  in.seekg(0, std::ios::beg);
  std::string text(static_cast<size_t>(size), '\0');
  if (size > 0 && !in.read(text.data(), size)) {
    throw std::invalid_argument(path + ": cannot read the SDPA file");
  }
  return ParseSdpa(text, path);
}

namespace {
void AppendReal(std::string* out, double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  *out += buffer;
}

// Upper-triangle entries of `a` as "<mat> <blk> <i> <j> <value>" lines, by (i, j).
void AppendMatrix(std::string* out, const Eigen::SparseMatrix<double>& a, int mat, int block) {
  // Column-major storage: iterate rows of the upper triangle via the transpose (row-major).
  const Eigen::SparseMatrix<double, Eigen::RowMajor> rows = a;
  for (int r = 0; r < rows.outerSize(); ++r) {
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(rows, r); it; ++it) {
      if (it.col() < r || it.value() == 0.0) continue;
      *out += std::to_string(mat) + ' ' + std::to_string(block + 1) + ' ' + std::to_string(r + 1) +
              ' ' + std::to_string(it.col() + 1) + ' ';
      AppendReal(out, it.value());
      *out += '\n';
    }
  }
}
}  // namespace

std::string WriteSdpaString(const SdpProblem& problem) {
  std::string why;
  if (!problem.IsValid(&why)) {
    throw std::invalid_argument("WriteSdpa: problem '" + problem.name + "' is invalid: " + why);
  }
  std::string out = "\"";
  for (char ch : problem.name) out += (ch == '\n' || ch == '\r') ? ' ' : ch;
  out += "\n";
  out += std::to_string(problem.num_vars()) + " =mdim\n";
  out += std::to_string(problem.num_blocks()) + " =nblocks\n";
  for (int j = 0; j < problem.num_blocks(); ++j) {
    if (j > 0) out += ' ';
    const SdpBlock& block = problem.blocks[j];
    out += std::to_string(block.diagonal ? -block.dim : block.dim);
  }
  out += "\n";
  for (int i = 0; i < problem.num_vars(); ++i) {
    if (i > 0) out += ' ';
    AppendReal(&out, problem.c(i));
  }
  out += "\n";
  // Matrix-major order (F0, F1, ..., Fm), blocks ascending within each matrix.
  std::vector<std::vector<std::pair<int, int>>> by_var(static_cast<size_t>(problem.num_vars()));
  for (int j = 0; j < problem.num_blocks(); ++j) {
    const SdpBlock& block = problem.blocks[j];
    AppendMatrix(&out, block.F0, 0, j);
    for (size_t k = 0; k < block.vars.size(); ++k) {
      by_var[block.vars[k]].emplace_back(j, static_cast<int>(k));
    }
  }
  for (int i = 0; i < problem.num_vars(); ++i) {
    for (const auto& [j, k] : by_var[i]) AppendMatrix(&out, problem.blocks[j].F[k], i + 1, j);
  }
  return out;
}

void WriteSdpa(const SdpProblem& problem, std::ostream& out) {
  const std::string text = WriteSdpaString(problem);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

}  // namespace gyrosyn::solvers
