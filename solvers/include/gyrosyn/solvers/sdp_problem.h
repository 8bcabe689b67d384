// Semidefinite programs in the SDPA convention (docs/formats.md):
//
//   minimise   cᵀx   over x ∈ R^m
//   subject to F_j(x) = Σ_i x_i F_ij − F_0j ⪰ 0   for every block j.
//
// (CSDP calls this form its dual; its dual is max tr(F_0 Y) s.t. tr(F_i Y) = c_i, Y ⪰ 0.)
// Blocks are dense-symmetric matrix blocks or diagonal (LP) blocks; coefficient matrices are
// stored sparse with both triangles filled (symmetric), so products need no special casing.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Sparse>

namespace gyrosyn::solvers {

struct SdpBlock {
  int dim = 0;            ///< matrix dimension (for a diagonal block: number of LP entries)
  bool diagonal = false;  ///< true: LP block (SDPA negative block size), only diagonal entries
  Eigen::SparseMatrix<double> F0;  ///< (dim×dim) symmetric constant term
  std::vector<int> vars;           ///< 0-based indices i with F_ij ≠ 0, strictly increasing
  std::vector<Eigen::SparseMatrix<double>> F;  ///< F[k] = F_{vars[k], j}, symmetric (dim×dim)
};

struct SdpProblem {
  std::string name;   ///< for messages, e.g. the file name
  Eigen::VectorXd c;  ///< (m) objective
  std::vector<SdpBlock> blocks;

  int num_vars() const { return static_cast<int>(c.size()); }
  int num_blocks() const { return static_cast<int>(blocks.size()); }
  /// Σ dims, the barrier parameter ν = Σ_j dim_j.
  int total_dim() const;
  /// F_j(x) = Σ_i x_i F_ij − F_0j as a dense matrix (diagonal blocks as dense diagonal).
  Eigen::MatrixXd BlockValue(int j, const Eigen::VectorXd& x) const;
  /// Structural checks (sizes, symmetry, indices, finiteness). Returns false and sets *error.
  bool IsValid(std::string* error) const;
};

/// Incremental builder for problems assembled in code (e.g. LMIs); entries may be added more
/// than once (they are summed). (i, r, c) are 0-based; only one triangle is needed.
class SdpBuilder {
 public:
  explicit SdpBuilder(int num_vars);
  /// Adds a block and returns its index.
  int AddBlock(int dim, bool diagonal = false);
  void SetObjective(int var, double value);
  /// Adds `value` to entry (r, c) (and its mirror) of F_var in block `block`; var = −1 is F_0.
  void Add(int block, int var, int r, int c, double value);
  SdpProblem Build(std::string name = "") const;

 private:
  struct Entry {
    int var, r, c;
    double value;
  };
  Eigen::VectorXd c_;
  std::vector<int> dims_;
  std::vector<bool> diagonal_;
  std::vector<std::vector<Entry>> entries_;
};

}  // namespace gyrosyn::solvers
