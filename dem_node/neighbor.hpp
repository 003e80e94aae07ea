#pragma once
/// Verlet neighbour list with a skin, built from a cell list in O(N) (half list: j > i),
/// stored CSR with per-pair contact history that survives rebuilds (SPEC §2: the accumulated
/// tangential displacement lives as long as the contact) and a transposed index so that
/// forces can be gathered per particle in a fixed order (bitwise independent of threads).
#include <cstdint>
#include <vector>

#include "dem_node/aligned.hpp"
#include "dem_node/contact_models.hpp"

namespace gleb {
namespace ckpt {
class Writer;
class Reader;
}  // namespace ckpt
namespace dem {

class NeighborList {
 public:
  /// Rebuilds the list for particles within r_i + r_j + skin; carries history over. skip
  /// (optional, per particle): 1 for an index that is no particle (it gets no pairs).
  void Build(const double* x, const double* y, const double* r, int n, double skin,
             const char* skip = nullptr);
  /// Particles move from index from[k] to to[k] (indices that hold no particle, or are left
  /// by one); every index keeps its order relative to the others, so the pairs keep their
  /// order and history.
  void Move(const std::vector<int>& from, const std::vector<int>& to);
  /// True when some particle moved more than skin/2 since the last build.
  bool NeedsRebuild(const double* x, const double* y, int n) const;
  /// Largest squared displacement since the last build over particles [b, e) (-1 if the list
  /// was built for another count), and the limit it is compared with: for a check split over
  /// threads (NeedsRebuild is MaxMoved2(0, n) > Limit2()).
  double MaxMoved2(const double* x, const double* y, int n, int b, int e) const;
  double Limit2() const { return 0.25 * skin_ * skin_; }
  /// The positions at the last build if it was for n particles, else null.
  const double* x0(int n) const { return static_cast<int>(x0_.size()) == n ? x0_.data() : nullptr; }
  const double* y0(int n) const { return static_cast<int>(y0_.size()) == n ? y0_.data() : nullptr; }

  int num_pairs() const { return np_; }
  /// The pair arrays' length: num_pairs() rounded up to a multiple of 16 with copies of the
  /// last pair, so that a contact loop over them all runs whole vectors only (16 lanes of
  /// indices on AVX-512; on 159 disks the leftover lanes took 7 % of the loop). The copies
  /// are in no CSR row: nothing gathers their forces, and their history is their own.
  int padded_pairs() const { return static_cast<int>(j_.size()); }
  int64_t builds() const { return builds_; }
  /// Everything but the cell list's scratch (checkpoints: dem_checkpoint.cpp).
  void Save(ckpt::Writer& w) const;
  void Load(ckpt::Reader& r);

  std::vector<int> start_;  ///< CSR start per particle (size n + 1)
  // Per pair, padded_pairs() long:
  std::vector<int> i_;  ///< first particle of each pair (the CSR row, flat)
  std::vector<int> j_;  ///< second particle of each pair, increasing per i
  Doubles hist_;        ///< tangential displacement per pair (m)
  // Pair constants, filled by the owner after Build (the padding too): r_i + r_j, overlap
  // limit, law constants.
  std::vector<double> rsum_, xlim_, k0_, rstar_, mstar_, eog_;
  std::vector<int> tstart_;  ///< transposed CSR: pairs where a particle is j
  std::vector<int> tpair_;

 private:
  void Pad();  ///< the copies of the last pair (padded_pairs)
  int np_ = 0;
  std::vector<double> x0_, y0_;
  double skin_ = 0;
  int64_t builds_ = 0;
  std::vector<int> cell_head_, cell_next_;
};

}  // namespace dem
}  // namespace gleb
