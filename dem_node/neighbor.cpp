#include "dem_node/neighbor.hpp"

#include <algorithm>
#include <cmath>

namespace gleb::dem {

bool NeighborList::NeedsRebuild(const double* x, const double* y, int n) const {
  const double m = MaxMoved2(x, y, n, 0, n);
  return m < 0 || m > Limit2();
}

double NeighborList::MaxMoved2(const double* x, const double* y, int n, int b, int e) const {
  if (static_cast<int>(x0_.size()) != n) return -1;
  const double* __restrict px = x;
  const double* __restrict py = y;
  const double* __restrict x0 = x0_.data();
  const double* __restrict y0 = y0_.data();
  double worst = 0;
#pragma omp simd reduction(max : worst)  // (a maximum does not depend on the order)
  for (int i = b; i < e; ++i) {
    const double dx = px[i] - x0[i], dy = py[i] - y0[i];
    worst = std::max(worst, dx * dx + dy * dy);
  }
  return worst;
}

void NeighborList::Build(const double* x, const double* y, const double* r, int n, double skin,
                         const char* skip) {
  ++builds_;
  skin_ = skin;
  int first = 0;
  while (skip && first < n && skip[first]) ++first;
  if (first == n) first = 0;
  double rmax = 0, xmin = x[first], xmax = x[first], ymin = y[first], ymax = y[first];
  for (int i = 0; i < n; ++i) {
    if (skip && skip[i]) continue;
    rmax = std::max(rmax, r[i]);
    xmin = std::min(xmin, x[i]);
    xmax = std::max(xmax, x[i]);
    ymin = std::min(ymin, y[i]);
    ymax = std::max(ymax, y[i]);
  }
  const double cs = 2 * rmax + skin;
  const int nx = std::max(1, static_cast<int>((xmax - xmin) / cs) + 1);
  const int ny = std::max(1, static_cast<int>((ymax - ymin) / cs) + 1);
  cell_head_.assign(static_cast<size_t>(nx) * ny, -1);
  cell_next_.assign(n, -1);
  std::vector<int> cell(n);
  // Insert in decreasing index so each cell's chain runs in increasing index (determinism).
  for (int i = n - 1; i >= 0; --i) {
    if (skip && skip[i]) continue;
    const int cx = std::min(nx - 1, static_cast<int>((x[i] - xmin) / cs));
    const int cy = std::min(ny - 1, static_cast<int>((y[i] - ymin) / cs));
    cell[i] = cy * nx + cx;
    cell_next_[i] = cell_head_[cell[i]];
    cell_head_[cell[i]] = i;
  }
  std::vector<int> start(n + 1, 0), jj;
  Doubles hist;
  jj.reserve(j_.size() + 16);
  hist.reserve(j_.size() + 16);
  std::vector<int> cand;
  for (int i = 0; i < n; ++i) {
    start[i] = static_cast<int>(jj.size());
    if (skip && skip[i]) continue;
    const int cx = cell[i] % nx, cy = cell[i] / nx;
    cand.clear();
    for (int oy = -1; oy <= 1; ++oy)
      for (int ox = -1; ox <= 1; ++ox) {
        const int ax = cx + ox, ay = cy + oy;
        if (ax < 0 || ay < 0 || ax >= nx || ay >= ny) continue;
        for (int j = cell_head_[ay * nx + ax]; j >= 0; j = cell_next_[j]) {
          if (j <= i) continue;
          const double dx = x[i] - x[j], dy = y[i] - y[j], c = r[i] + r[j] + skin;
          if (dx * dx + dy * dy < c * c) cand.push_back(j);
        }
      }
    std::sort(cand.begin(), cand.end());
    // Carry history over from the old list (both sorted by j).
    int k = (i < static_cast<int>(start_.size()) - 1) ? start_[i] : 0;
    const int kend = (i < static_cast<int>(start_.size()) - 1) ? start_[i + 1] : 0;
    for (int j : cand) {
      while (k < kend && j_[k] < j) ++k;
      jj.push_back(j);
      hist.push_back(k < kend && j_[k] == j ? hist_[k] : 0.0);
    }
  }
  start[n] = static_cast<int>(jj.size());
  start_.swap(start);
  j_.swap(jj);
  hist_.swap(hist);
  np_ = static_cast<int>(j_.size());
  i_.resize(j_.size());
  for (int i = 0; i < n; ++i) std::fill(i_.begin() + start_[i], i_.begin() + start_[i + 1], i);
  // Transposed index.
  tstart_.assign(n + 1, 0);
  for (int k = 0; k < np_; ++k) ++tstart_[j_[k] + 1];
  for (int i = 0; i < n; ++i) tstart_[i + 1] += tstart_[i];
  tpair_.assign(np_, 0);
  std::vector<int> fill(tstart_.begin(), tstart_.end() - 1);
  for (int i = 0; i < n; ++i)
    for (int k = start_[i]; k < start_[i + 1]; ++k) tpair_[fill[j_[k]]++] = k;
  x0_.assign(x, x + n);
  y0_.assign(y, y + n);
  Pad();
}

void NeighborList::Pad() {
  const int padded = (np_ + 15) / 16 * 16;
  i_.resize(padded), j_.resize(padded), hist_.resize(padded);
  for (int k = np_; k < padded; ++k) i_[k] = i_[np_ - 1], j_[k] = j_[np_ - 1], hist_[k] = 0;
}

void NeighborList::Move(const std::vector<int>& from, const std::vector<int>& to) {
  if (start_.empty()) return;  // no list yet
  const int n = static_cast<int>(start_.size()) - 1;
  // Pairs keep their order: the moved particles' pairs get the new index, the CSR starts
  // are rebuilt from the per-index counts.
  for (size_t k = 0; k < from.size(); ++k) {
    const int a = from[k], b = to[k];
    for (int p = start_[a]; p < start_[a + 1]; ++p) i_[p] = b;
    for (int q = tstart_[a]; q < tstart_[a + 1]; ++q) j_[tpair_[q]] = b;
  }
  for (std::vector<int>* v : {&start_, &tstart_}) {
    std::vector<int>& c = *v;
    for (int i = n; i > 0; --i) c[i] -= c[i - 1];  // index i's count at c[i + 1]
    MoveEntries(c.data() + 1, from, to);
    for (int i = 0; i < n; ++i) c[i + 1] += c[i];
  }
  if (static_cast<int>(x0_.size()) == n) {
    MoveEntries(x0_.data(), from, to);
    MoveEntries(y0_.data(), from, to);
  }
  Pad();
}

}  // namespace gleb::dem
